// ExoskeletonHardware's cycle I/O: StartCycle(), Spin(), Read(), Write() and the waits
// between them (the real-time path: noexcept, no allocation).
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

bool ExoskeletonHardware::BusFramesIn(const Bus& bus) const noexcept {
  for (const Bus::TpdoCounts& t : bus.tpdos_at_cycle) {
    if (bus.master->TpdoStatus(t.node, 1).received == t.tpdo1) return false;
    if (t.has_tpdo2 && bus.master->TpdoStatus(t.node, 2).received == t.tpdo2) return false;
  }
  // A streaming sensor's reading belongs to the cycle too: without it the next SYNC could go out
  // before the reading of this one came, and land it in the wrong cycle (a lock-step run would
  // then depend on the wall-clock timing of the bring-up).
  for (const auto& [cuff, count] : bus.readings_at_cycle) {
    if (sensors_[static_cast<std::size_t>(cuff)]->cycle.decode.readings == count) return false;
  }
  return true;
}

void ExoskeletonHardware::NoteBusCycle(Bus& bus) {
  bus.tpdos_at_cycle.clear();
  bus.tpdos_at_cycle.reserve(joints_.size());
  for (const auto& j : joints_) {
    if (buses_[static_cast<std::size_t>(j->layout.bus)].get() == &bus) {
      const std::uint8_t node = j->layout.entry->node;
      bus.tpdos_at_cycle.push_back(
          {node, bus.master->TpdoStatus(node, 1).received,
           j->layout.has_tpdo2 ? bus.master->TpdoStatus(node, 2).received : 0,
           j->layout.has_tpdo2});
    }
  }
  bus.readings_at_cycle.clear();
  bus.readings_at_cycle.reserve(bus.sensors.size());
  for (const int cuff : bus.sensors) {
    const std::uint64_t n = sensors_[static_cast<std::size_t>(cuff)]->cycle.decode.readings;
    if (n > 0) bus.readings_at_cycle.emplace_back(cuff, n);
  }
}

void ExoskeletonHardware::CollectCycle(RuntimeClock& clock, std::int64_t start) noexcept {
  // Lock-step: until every frame is in or the frame timeout; real time: one period.
  const std::int64_t period = std::int64_t{options_.bringup.cycle_period_us} * 1000;
  const std::int64_t limit = options_.lock_step ? options_.frame_timeout_ns : period;
  while (!CycleComplete() && clock.Now() - start < limit) {
    clock.Wait(*this, 200'000);
    Spin(clock.Now());
  }
  while (!options_.lock_step && clock.Now() - start < period) {
    clock.Wait(*this, 200'000);
    Spin(clock.Now());
  }
}

void ExoskeletonHardware::StartCycle(std::int64_t now_ns) noexcept {
  for (auto& j : joints_) {
    const hil::canopen::Master& m = *buses_[static_cast<std::size_t>(j->layout.bus)]->master;
    j->cycle.tpdo1_seen = m.TpdoStatus(j->layout.entry->node, 1).received;
    j->cycle.tpdo2_seen = m.TpdoStatus(j->layout.entry->node, 2).received;
  }
  for (auto& s : sensors_) s->cycle.readings_seen = s->cycle.decode.readings;
  for (auto& b : buses_) b->master->SendSync(now_ns);
  // In lock-step the previous cycle's RPDOs are still queued (Write()): they go out with this
  // SYNC in one batch, RPDOs first.
  FlushAll();
  sync_ns_ = now_ns;
  ++cycle_;
}

void ExoskeletonHardware::FlushAll() noexcept {
  for (auto& b : buses_) (void)b->sink->Flush();
}

void ExoskeletonHardware::Spin(std::int64_t now_ns) noexcept {
  for (auto& b : buses_) {
    // One ReceiveBatch() (recvmmsg on SocketCAN) takes what is queued; a full batch means more
    // may wait.
    std::size_t n = 0;
    do {
      n = b->channel->ReceiveBatch(rx_);
      for (std::size_t i = 0; i < n; ++i) {
        const hil::ReceivedFrame& rf = rx_[i];
        if (bus_log_) bus_log_->Record(rf.stamp_ns, b->channel->Name(), rf.frame);
        if (rf.own) continue;  // our own frame back, for the bus log only
        b->worst_state = std::max(b->worst_state, b->channel->State());
        b->master->HandleFrame(rf.frame, now_ns);
        for (const int c : b->sensors) {
          Sensor& s = *sensors_[static_cast<std::size_t>(c)];
          hil::rft::FtReading r;
          if (s.layout.profile->Decode(rf.frame, s.cycle.decode, r) ==
              hil::rft::DecodeStatus::kReading) {
            s.cycle.reading = r;
          }
        }
      }
    } while (n == rx_.size());
    b->master->Poll(now_ns);
  }
  FlushAll();  // what the masters' timers sent (heartbeat, SDO)
}

bool ExoskeletonHardware::CycleComplete() const noexcept {
  for (const auto& j : joints_) {
    const hil::canopen::Master& m = *buses_[static_cast<std::size_t>(j->layout.bus)]->master;
    if (m.TpdoStatus(j->layout.entry->node, 1).received == j->cycle.tpdo1_seen) return false;
    if (j->layout.has_tpdo2 &&
        m.TpdoStatus(j->layout.entry->node, 2).received == j->cycle.tpdo2_seen)
      return false;
  }
  for (const auto& s : sensors_) {
    if (s->cycle.decode.readings == s->cycle.readings_seen) return false;
  }
  return true;
}

void ExoskeletonHardware::Read(HardwareState& out) noexcept {
  out.cycle = cycle_;
  out.sync_ns = sync_ns_;
  bool complete = true;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    Joint& j = *joints_[i];
    const hil::canopen::Master& m = *buses_[static_cast<std::size_t>(j.layout.bus)]->master;
    DriveState& d = j.cycle.state;
    d.tpdo1_fresh = m.TpdoStatus(j.layout.entry->node, 1).received != j.cycle.tpdo1_seen;
    d.tpdo2_fresh =
        !j.layout.has_tpdo2 || m.TpdoStatus(j.layout.entry->node, 2).received != j.cycle.tpdo2_seen;
    if (d.tpdo1_fresh) {
      d.statusword = j.layout.image->Get<std::uint16_t>(kStatusword, 0).value_or(0);
      d.position_rad =
          j.layout.entry->CountsToRad(j.layout.image->Get<std::int32_t>(kPosition, 0).value_or(0));
      d.torque_nm = j.layout.entry->PerMilleToJointNm(
          j.layout.image->Get<std::int16_t>(kTorqueActual, 0).value_or(0));
      d.tpdo1_missed_in_row = 0;
    } else {
      ++d.tpdo1_missed;
      ++d.tpdo1_missed_in_row;
      complete = false;
    }
    if (j.layout.has_tpdo2 && d.tpdo2_fresh) {
      // Counts/s scale as counts: rad/s = value x 2 pi / (counts_per_rev x gear).
      d.velocity_rad_s =
          static_cast<double>(j.layout.image->Get<std::int32_t>(kVelocity, 0).value_or(0)) * 2.0 *
          3.14159265358979323846 / (j.layout.entry->counts_per_rev * j.layout.entry->gear_ratio);
    } else if (j.layout.has_tpdo2) {
      ++d.tpdo2_missed;
      complete = false;
    }
    const hil::canopen::MasterNodeStatus& ns = m.Node(j.layout.entry->node);
    d.heartbeat_lost = ns.heartbeat_lost;
    d.nmt = ns.state;
    if (j.cycle.boots_seen == UINT64_MAX) j.cycle.boots_seen = ns.boot_count;
    d.new_boots = static_cast<std::uint32_t>(ns.boot_count - j.cycle.boots_seen);
    j.cycle.boots_seen = ns.boot_count;
    d.new_emcy = static_cast<std::uint32_t>(ns.emcy_count - j.cycle.emcy_seen);
    j.cycle.emcy_seen = ns.emcy_count;
    d.emcy_count = ns.emcy_count;
    d.last_emcy = ns.last_emcy;
    const std::size_t n_new = std::min<std::size_t>(d.new_emcy, ns.emcy_history.size());
    for (std::size_t k = 0; k < n_new; ++k) d.emcy[k] = ns.emcy_history[n_new - 1 - k];
    out.drives[i] = d;
  }
  for (std::size_t c = 0; c < sensors_.size(); ++c) {
    Sensor& s = *sensors_[c];
    SensorState& st = s.cycle.state;
    st.fresh = s.cycle.decode.readings != s.cycle.readings_seen;
    if (st.fresh) {
      for (int a = 0; a < 6; ++a)
        st.wrench(a) = s.cycle.reading.wrench[static_cast<std::size_t>(a)];
      st.overload_mask = s.cycle.reading.overload_mask;
      st.missed_in_row = 0;
    } else {
      ++st.missed;
      ++st.missed_in_row;
      complete = false;
    }
    st.dropped = s.cycle.decode.dropped_orphan + s.cycle.decode.dropped_unpaired +
                 s.cycle.decode.dropped_malformed;
    out.sensors[c] = st;
  }
  out.num_buses = static_cast<int>(buses_.size());
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    const hil::ChannelStats cs = buses_[b]->channel->Stats();
    const hil::BusState now_state = buses_[b]->channel->State();
    out.buses[b].state = std::max(buses_[b]->worst_state, now_state);
    buses_[b]->worst_state = now_state;
    out.buses[b].tx_failed = cs.tx_dropped_full + cs.tx_dropped_busoff + cs.tx_errors;
    out.buses[b].rx_dropped = cs.rx_dropped;
  }
  out.complete = complete;
}

double ExoskeletonHardware::PerMille(int joint, double torque_nm) const noexcept {
  return torque_nm * joints_[static_cast<std::size_t>(joint)]->layout.per_mille_per_nm;
}

int ExoskeletonHardware::MaxPerMille(int joint) const noexcept {
  return joints_[static_cast<std::size_t>(joint)]->layout.max_per_mille;
}

void ExoskeletonHardware::Write(const HardwareCommand& command) noexcept {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    Joint& j = *joints_[i];
    const double tau = command.torque_nm(static_cast<int>(i));
    double pm = 0.0;
    if (std::isfinite(tau)) {
      pm = std::round(tau * j.layout.per_mille_per_nm);
    } else {
      ++write_stats_.non_finite;
    }
    const double limit =
        std::min<double>(j.layout.max_per_mille, std::numeric_limits<std::int16_t>::max());
    if (pm > limit || pm < -limit) {
      pm = std::clamp(pm, -limit, limit);
      ++write_stats_.clamped[i];
    }
    (void)j.layout.image->Set<std::uint16_t>(kControlword, 0, command.controlword[i]);
    (void)j.layout.image->Set<std::int16_t>(kTargetTorque, 0, static_cast<std::int16_t>(pm));
    last_torque_(static_cast<int>(i)) = pm / j.layout.per_mille_per_nm;
  }
  for (auto& b : buses_) b->master->SendRpdos();
  // Real time: the RPDOs go out now, as early as the cycle allows. Lock-step: with the next
  // SYNC, in one batch (StartCycle()), which is the same moment.
  if (!options_.lock_step) FlushAll();
}

void ExoskeletonHardware::WaitForFrames(std::int64_t timeout_ns) noexcept {
  const auto t = std::chrono::nanoseconds(std::max<std::int64_t>(timeout_ns, 0));
  if (poller_) {
    poller_->Wait(t);
  } else if (!buses_.empty()) {
    buses_.front()->channel->Wait(t);
  }
}

}  // namespace exo::controller
