// ExoskeletonHardware::Activate(): the bring-up of every bus, the sensors' start and the
// first cycles.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/hex_text.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exoskeleton_hardware_parts.hpp"

namespace exo::controller {

using namespace hardware_detail;  // NOLINT(google-build-using-namespace): this file's own details

void ExoskeletonHardware::Fail(std::uint8_t node, std::string reason) {
  if (failure_.empty()) {
    failure_ = std::move(reason);
    failed_node_ = node;
  }
}

void ExoskeletonHardware::FailOnStartupEmcy(std::size_t joint, std::uint64_t count,
                                            const std::array<hil::canopen::EmcyMessage, 8>& newest,
                                            bool newest_first) {
  const Joint& j = *joints_[joint];
  const std::size_t n = std::min<std::uint64_t>(count, newest.size());
  for (std::size_t k = 0; k < n; ++k) {
    const hil::canopen::EmcyMessage& e = newest[newest_first ? k : n - 1 - k];
    if (e.code == 0) continue;  // error reset / no error: what a fault reset sends
    Fail(j.layout.entry->node,
         "node " + std::to_string(j.layout.entry->node) + " (" + j.layout.entry->joint +
             "): EMCY " + hil::HexText(e.code, 4) + " (error register " +
             hil::HexText(e.error_register, 2) +
             ") during the bring-up: a drive that reports an error is not handed to the control "
             "law");
    return;
  }
}

std::array<std::uint64_t, kCuffs> ExoskeletonHardware::SendIdentityReads() {
  std::array<std::uint64_t, kCuffs> before{};
  for (std::size_t c = 0; c < sensors_.size(); ++c) {
    Sensor& s = *sensors_[c];
    before[c] = s.cycle.decode.identities;
    Bus& bus = *buses_[static_cast<std::size_t>(s.layout.bus)];
    (void)bus.sink->Send(s.layout.profile->IdentityCommand());
  }
  for (auto& b : buses_) (void)b->sink->Flush();
  return before;
}

void ExoskeletonHardware::CheckSensorIdentities(RuntimeClock& clock,
                                                const std::array<std::uint64_t, kCuffs>& before,
                                                std::int64_t deadline_ns) {
  const auto answered = [&](std::size_t c) {
    return sensors_[c]->cycle.decode.identities > before[c];
  };
  const std::int64_t until = deadline_ns;
  while (clock.Now() < until && !clock.StopRequested()) {
    bool all = true;
    for (std::size_t c = 0; c < sensors_.size(); ++c) all = all && answered(c);
    if (all) break;
    clock.Wait(*this, 200'000);
    Spin(clock.Now());
  }
  for (std::size_t c = 0; c < sensors_.size(); ++c) {
    const Sensor& s = *sensors_[c];
    const hil::SensorEntry& e = *s.layout.entry;
    const std::string where = "sensor " + e.name + " (ids " +
                              hil::HexText(s.layout.profile->CommandId(), 3) + "/" +
                              hil::HexText(s.layout.profile->ResponseIds()[0], 3) + "/" +
                              hil::HexText(s.layout.profile->ResponseIds()[1], 3) + ")";
    if (!answered(c)) {
      Fail(0, where + ": no answer to the identity read (serial number) within " +
                  std::to_string(options_.sdo_timeout_ns / 1'000'000) +
                  " ms: sensor absent, unpowered or not this profile");
      return;
    }
    const std::string serial(s.cycle.decode.identity.data(), s.cycle.decode.identity_length);
    if (!e.serial.empty() && serial != e.serial) {
      std::string owner;
      for (const auto& o : sensors_) {
        if (o->layout.entry->serial == serial)
          owner = " (the bus map's " + o->layout.entry->name + ")";
      }
      std::string reason = where;
      reason += ": answers with serial number '";
      reason += serial;
      reason += "'";
      reason += owner;
      reason += ", the bus map expects '";
      reason += e.serial;
      reason += "': a swapped sensor cable or a sensor on the wrong ids";
      Fail(0, std::move(reason));
      return;
    }
    for (std::size_t k = 0; k < c; ++k) {
      const auto& o = sensors_[k]->cycle.decode;
      if (std::string(o.identity.data(), o.identity_length) == serial) {
        std::string reason = where;
        reason += ": the same serial number '";
        reason += serial;
        reason += "' as sensor ";
        reason += sensors_[k]->layout.entry->name;
        reason += ": two ids answered by one sensor?";
        Fail(0, std::move(reason));
        return;
      }
    }
  }
}

bool ExoskeletonHardware::Activate(RuntimeClock& clock,
                                   const std::function<void(std::string_view)>& progress,
                                   const HoldTorque& hold_torque) {
  if (!configured_) throw std::logic_error("ExoskeletonHardware::Activate() before Configure()");
  const auto tell = [&](const std::string& text) {
    if (progress) progress(text);
  };
  // 0a. Sensors: who is on which ids. Each answers the identity read (RFT 0x02, its serial
  // number) on its response ids; the bus map says which serial belongs there. A swapped cable
  // (UA's sensor answering on FA's ids) gives plausible readings in the wrong frames, which no
  // later check tells from interaction forces. The answers are judged once the drives are
  // configured and started (NMT), before the CiA 402 walk enables any (below): the drives' own
  // refusals (boot-up, identity, configuration) come first.
  const std::array<std::uint64_t, kCuffs> identities_before = SendIdentityReads();
  const std::int64_t identity_deadline = clock.Now() + options_.sdo_timeout_ns;
  bool identities_checked = false;
  // 0b. Sensors: start command 0x0B now. Every cycle the drives spend enabled at zero torque is
  // a cycle the exoskeleton hangs on the person unsupported, so the sensors' first readings
  // should come with the SYNCs of the walk, not after it.
  for (auto& s : sensors_) {
    Bus& bus = *buses_[static_cast<std::size_t>(s->layout.bus)];
    (void)bus.sink->Send(s->layout.profile->StartCommand());
    if (bus.sink->Flush() != 0) {
      Fail(0, "sensor " + s->layout.entry->name + ": start command 0x0B on " +
                  hil::HexText(s->layout.profile->CommandId(), 3) + " could not be sent on " +
                  bus.iface);
    }
  }
  // 1. Drives: every bus's bring-up in parallel.
  bool all_done = !failure_.empty();
  while (!all_done) {
    if (clock.StopRequested()) {
      Fail(0, "interrupted by a signal during the bring-up");
      break;
    }
    clock.Wait(*this, 200'000);
    const std::int64_t now = clock.Now();
    Spin(now);
    all_done = true;
    bool failed = false;
    // A bus done configuring (NMT start sent, the walk not begun): the sensors' identities.
    if (!identities_checked && std::any_of(buses_.begin(), buses_.end(), [](const auto& b) {
          if (!b->bringup) return false;
          const hil::BringupPhase q = b->bringup->Phase();
          return q == hil::BringupPhase::kStarting || q == hil::BringupPhase::kEnabling ||
                 q == hil::BringupPhase::kDone;
        })) {
      identities_checked = true;
      CheckSensorIdentities(clock, identities_before, identity_deadline);
      if (!failure_.empty()) break;
    }
    for (auto& bus : buses_) {
      if (!bus->bringup) continue;
      const hil::BringupPhase p = bus->bringup->Step(now);
      if (p == hil::BringupPhase::kEnabling && hold_torque) {
        // Step() wrote the walk's controlword and zero torque into the mirrors; replace the
        // torque (a drive applies it only once enabled).
        JointVector q = JointVector::Zero();
        for (std::size_t i = 0; i < joints_.size(); ++i) {
          q(static_cast<int>(i)) = joints_[i]->layout.entry->CountsToRad(
              joints_[i]->layout.image->Get<std::int32_t>(kPosition, 0).value_or(0));
        }
        JointVector tau = JointVector::Zero();
        hold_torque(q, tau);
        for (std::size_t i = 0; i < joints_.size(); ++i) {
          Joint& j = *joints_[i];
          if (buses_[static_cast<std::size_t>(j.layout.bus)].get() != bus.get()) continue;
          // 0x6072 is u16, the target torque int16: the hold is capped as Write() caps.
          const double lim =
              std::min<double>(j.layout.max_per_mille, std::numeric_limits<std::int16_t>::max());
          const double pm = std::clamp(
              std::round(tau(static_cast<int>(i)) * j.layout.per_mille_per_nm), -lim, lim);
          (void)j.layout.image->Set<std::int16_t>(
              kTargetTorque, 0, std::isfinite(pm) ? static_cast<std::int16_t>(pm) : 0);
          last_torque_(static_cast<int>(i)) =
              std::isfinite(pm) ? pm / j.layout.per_mille_per_nm : 0.0;
        }
      }
      // DriveBringup paces the walk's cycles by the period even in lock-step (a cycle is due
      // one period after the last at the latest). A simulator slower than real time would then
      // get SYNCs faster than it answers, and each SYNC advances its physics with zero torque:
      // in lock-step a cycle also waits for every drive's TPDO1 of the previous one (or the
      // frame timeout).
      if (bus->bringup->CycleDue(now, options_.lock_step) &&
          (!options_.lock_step || BusFramesIn(*bus) ||
           now - bus->last_cycle_ns >= options_.frame_timeout_ns)) {
        bus->master->SendRpdos();
        bus->master->SendSync(now);
        bus->bringup->CycleSent(now);
        bus->last_cycle_ns = now;
        NoteBusCycle(*bus);
      }
      if (p != bus->last_phase) {
        bus->last_phase = p;
        tell(bus->iface + ": " + std::string(hil::ToString(p)));
      }
      if (p == hil::BringupPhase::kFailed) {
        Fail(bus->bringup->FailedNode(), bus->bringup->FailureReason());
        failed = true;
      }
      if (p != hil::BringupPhase::kDone) all_done = false;
    }
    FlushAll();  // the bring-up's SDO requests, NMT commands and cycles go out before the wait
    if (failed) break;
  }
  // Lock-step: the walk's last cycle is complete (every TPDO and every streaming sensor's
  // reading in, BusFramesIn()) before the run's first SYNC, as every later cycle is, so no frame
  // of it lands in the run's first cycle whatever the wall-clock timing of the bring-up.
  if (failure_.empty() && options_.lock_step) {
    const std::int64_t start = clock.Now();
    const auto complete = [&] {
      return std::all_of(buses_.begin(), buses_.end(),
                         [&](const auto& b) { return !b->bringup || BusFramesIn(*b); });
    };
    while (!complete() && clock.Now() - start < options_.frame_timeout_ns) {
      clock.Wait(*this, 200'000);
      Spin(clock.Now());
    }
  }
  if (!failure_.empty()) {
    Deactivate(clock);
    return false;
  }

  // 2. Sensors: they were started before the drives (below), so that the SYNCs of the CiA 402
  // walk already carry their readings; wait (zero torque, drives enabled) only for those that
  // have not answered yet.
  HardwareCommand hold;
  hold.controlword.fill(0x000F);
  hold.torque_nm = last_torque_;  // keep what the walk ended with
  active_ = true;
  cycle_ = 0;
  int cycles = 0;
  const auto sensors_streaming = [&] {
    return std::all_of(sensors_.begin(), sensors_.end(),
                       [](const auto& s) { return s->cycle.decode.readings > 0; });
  };
  while (failure_.empty() && !sensors_streaming()) {
    if (clock.StopRequested()) {
      Fail(0, "interrupted by a signal while starting the sensors");
      break;
    }
    if (cycles >= options_.sensor_start_cycles) {
      for (const auto& s : sensors_) {
        if (s->cycle.decode.readings == 0) {
          Fail(0, "sensor " + s->layout.entry->name + " (command id " +
                      hil::HexText(s->layout.profile->CommandId(), 3) + ", responses " +
                      hil::HexText(s->layout.profile->ResponseIds()[0], 3) + "/" +
                      hil::HexText(s->layout.profile->ResponseIds()[1], 3) + " on " +
                      buses_[static_cast<std::size_t>(s->layout.bus)]->iface +
                      "): no reading within " + std::to_string(options_.sensor_start_cycles) +
                      " cycles after the drives were enabled (start command 0x0B sent before "
                      "the bring-up)");
          break;
        }
      }
      break;
    }
    Write(hold);
    const std::int64_t start = clock.Now();
    StartCycle(start);
    ++cycles;
    CollectCycle(clock, start);
    HardwareState st;
    Read(st);
    for (int j = 0; j < kJoints; ++j) {
      const DriveState& d = st.drives[static_cast<std::size_t>(j)];
      FailOnStartupEmcy(static_cast<std::size_t>(j), d.new_emcy, d.emcy, false);
      if (d.tpdo1_fresh && (d.statusword & 0x6F) != 0x27) {
        Fail(d.node,
             "node " + std::to_string(d.node) + " (" +
                 std::string(kJointNames[static_cast<std::size_t>(j)]) +
                 "): left Operation enabled while the sensors started: " + StateText(d.statusword));
      }
    }
  }
  // 3. EMCYs of the bring-up not yet read (all of them when the sensors streamed before the
  // drives were enabled): the same rule as in step 2, whichever way the start went, and none is
  // left for the first cycle's Read() (where the supervisor would trip on it).
  for (std::size_t i = 0; i < joints_.size() && failure_.empty(); ++i) {
    Joint& j = *joints_[i];
    const hil::canopen::MasterNodeStatus& ns =
        buses_[static_cast<std::size_t>(j.layout.bus)]->master->Node(j.layout.entry->node);
    FailOnStartupEmcy(i, ns.emcy_count - j.cycle.emcy_seen, ns.emcy_history, true);
    j.cycle.emcy_seen = ns.emcy_count;
  }
  if (!failure_.empty()) {
    Deactivate(clock);
    return false;
  }
  tell("sensors streaming after " + std::to_string(cycles) + " cycle(s)");
  // Counting starts now: the run's first cycle is cycle 1.
  cycle_ = 0;
  for (auto& j : joints_) {
    j->cycle.state.tpdo1_missed = j->cycle.state.tpdo2_missed = 0;
    j->cycle.state.tpdo1_missed_in_row = 0;
  }
  for (auto& s : sensors_) {
    s->cycle.state.missed = 0;
    s->cycle.state.missed_in_row = 0;
  }
  return true;
}

bool ExoskeletonHardware::AllEnabled() const noexcept {
  return std::all_of(joints_.begin(), joints_.end(),
                     [](const auto& j) { return (j->cycle.state.statusword & 0x6F) == 0x27; });
}

}  // namespace exo::controller
