#include "exo/controller/runtime/exoskeleton_hardware.hpp"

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

namespace exo::controller {

namespace {

constexpr std::uint16_t kStatusword = 0x6041;
constexpr std::uint16_t kPosition = 0x6064;
constexpr std::uint16_t kVelocity = 0x606C;
constexpr std::uint16_t kTorqueActual = 0x6077;
constexpr std::uint16_t kControlword = 0x6040;
constexpr std::uint16_t kTargetTorque = 0x6071;
constexpr std::uint16_t kMaxTorque = 0x6072;
constexpr std::uint16_t kCwQuickStop = 0x0002;
constexpr std::uint16_t kCwDisableVoltage = 0x0000;

bool PowerStageOn(std::uint16_t statusword) {
  const auto s = hil::cia402::StateFromStatusword(statusword);
  return !s || *s == hil::cia402::State::kOperationEnabled ||
         *s == hil::cia402::State::kQuickStopActive ||
         *s == hil::cia402::State::kFaultReactionActive;
}

std::string StateText(std::uint16_t statusword) {
  const auto s = hil::cia402::StateFromStatusword(statusword);
  return std::string(s ? hil::cia402::ToString(*s) : "unknown state") + " (statusword " +
         hil::HexText(statusword, 4) + ")";
}

}  // namespace

// One bus: its channel, the master and the bring-up of its drives.
struct ExoskeletonHardware::Bus {
  std::string name;   // bus-map name
  std::string iface;  // interface opened
  std::unique_ptr<hil::CanChannel> channel;
  // Everything the master sends, batched: one SendBatch() per flush (FlushAll()).
  std::unique_ptr<hil::canopen::BatchingSink> sink;
  std::unique_ptr<hil::canopen::Master> master;
  std::unique_ptr<hil::DriveBringup> bringup;
  std::vector<int> sensors;  // cuff indices on this bus
  hil::BringupPhase last_phase = hil::BringupPhase::kWaitBoot;
  std::int64_t last_cycle_ns = 0;  // the bring-up's last cycle (lock-step gate)
  // The worst state the channel was in since the last Read(): a bus-off followed by a restart
  // between two reads (a lock-step cycle waits up to its frame timeout) must still reach the
  // supervisor, which tests/faults proves with a 0.2 s bus-off.
  hil::BusState worst_state = hil::BusState::kErrorActive;
  std::vector<std::pair<std::uint8_t, std::uint64_t>> tpdo1_at_cycle;  // node, count at it
};

// One drive, in chain order.
// One drive, by joint: its layout, fixed by Configure(), apart from what changes every cycle.
struct ExoskeletonHardware::Joint {
  struct Layout {
    const hil::DriveEntry* entry = nullptr;
    int bus = 0;
    hil::canopen::ObjectDictionary* image = nullptr;  // the master's mirror of the drive
    bool has_tpdo2 = false;
    int max_per_mille = 1000;       // 0x6072 [per mille of rated torque]
    double per_mille_per_nm = 0.0;  // 1000 / (rated [N m] x gear)
  };
  struct Cycle {
    std::uint64_t tpdo1_seen = 0, tpdo2_seen = 0;  // TpdoStatus().received at StartCycle()
    std::uint64_t emcy_seen = 0;
    DriveState state;
  };
  Layout layout;
  Cycle cycle;
};

// One F/T sensor, by cuff.
// (its layout, fixed by Configure(), apart from what changes every cycle)
struct ExoskeletonHardware::Sensor {
  struct Layout {
    const hil::SensorEntry* entry = nullptr;
    int bus = 0;
    std::unique_ptr<hil::rft::FtSensorProfile> profile;
  };
  struct Cycle {
    hil::rft::FtDecodeState decode;
    hil::rft::FtReading reading;
    std::uint64_t readings_seen = 0;  // decode.readings at StartCycle()
    SensorState state;
  };
  Layout layout;
  Cycle cycle;
};

std::int64_t MonotonicClock::Now() noexcept { return hil::tool::MonotonicNs(); }
void MonotonicClock::Wait(ExoskeletonHardware& hw, std::int64_t timeout_ns) noexcept {
  hw.WaitForFrames(timeout_ns);
}
bool MonotonicClock::StopRequested() noexcept { return hil::tool::StopRequested(); }

ExoskeletonHardware::ExoskeletonHardware(HardwareOptions options, ChannelFactory factory)
    : options_(std::move(options)), factory_(std::move(factory)) {}

ExoskeletonHardware::~ExoskeletonHardware() = default;

void ExoskeletonHardware::Configure() {
  if (configured_) throw std::logic_error("ExoskeletonHardware::Configure() called twice");
  map_ = hil::LoadBusMap(options_.bus_map);
  const std::string source = options_.bus_map.string();
  if (map_.buses.size() > static_cast<std::size_t>(kMaxBuses)) {
    throw std::invalid_argument(source + ": buses: " + std::to_string(map_.buses.size()) +
                                " buses, the controller drives at most " +
                                std::to_string(kMaxBuses));
  }
  if (!options_.interfaces.empty() && options_.interfaces.size() != map_.buses.size()) {
    throw std::invalid_argument("--can: " + std::to_string(options_.interfaces.size()) +
                                " interface(s) for the " + std::to_string(map_.buses.size()) +
                                " bus(es) of " + source);
  }
  // Joints by name in chain order, cuffs by sensor name.
  for (const hil::DriveEntry& d : map_.drives) {
    const auto* it = std::find(hil::kDefaultJoints.begin(), hil::kDefaultJoints.end(), d.joint);
    if (it == hil::kDefaultJoints.end()) {
      throw std::invalid_argument(source + ": drives: joint '" + d.joint + "' (node " +
                                  std::to_string(d.node) +
                                  ") is not one of SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3");
    }
    const auto j = static_cast<std::size_t>(it - hil::kDefaultJoints.begin());
    joints_[j] = std::make_unique<Joint>();
    joints_[j]->layout.entry = &d;
  }
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    if (!joints_[j]) {
      throw std::invalid_argument(source + ": drives: no drive for joint " +
                                  std::string(hil::kDefaultJoints[j]) +
                                  " (the controller needs all nine)");
    }
  }
  for (const hil::SensorEntry& s : map_.sensors) {
    const auto* it = std::find(kCuffNames.begin(), kCuffNames.end(), s.name);
    if (it == kCuffNames.end()) {
      throw std::invalid_argument(source + ": sensors: sensor '" + s.name +
                                  "' is not one of UA FA HA");
    }
    if (s.profile != "robotous-rft") {
      throw std::invalid_argument(source + ": sensors: " + s.name + ": profile '" + s.profile +
                                  "' is not supported (robotous-rft)");
    }
    const auto c = static_cast<std::size_t>(it - kCuffNames.begin());
    sensors_[c] = std::make_unique<Sensor>();
    sensors_[c]->layout.entry = &s;
    sensors_[c]->layout.profile = std::make_unique<hil::rft::RobotousRft>(s.rft);
  }
  for (std::size_t c = 0; c < sensors_.size(); ++c) {
    if (!sensors_[c]) {
      throw std::invalid_argument(source + ": sensors: no sensor for cuff " +
                                  std::string(kCuffNames[c]));
    }
  }

  // One channel, master and bring-up per bus that carries a device.
  hil::canopen::MasterOptions mo;
  mo.node_id = options_.bringup.master_node_id;
  mo.heartbeat_period_ns = std::int64_t{options_.bringup.master_heartbeat_ms} * 1'000'000;
  mo.sdo_timeout_ns = options_.sdo_timeout_ns;
  bool all_socketcan = true;
  for (std::size_t b = 0; b < map_.buses.size(); ++b) {
    const hil::BusEntry& entry = map_.buses[b];
    auto bus = std::make_unique<Bus>();
    bus->name = entry.name;
    bus->iface = options_.interfaces.empty() ? entry.name : options_.interfaces[b];
    hil::SocketCanOptions so;
    so.receive_own = !options_.bus_log.empty();  // the bus log holds our own frames too
    bus->channel = factory_ ? factory_(entry, bus->iface)
                            : std::make_unique<hil::SocketCanChannel>(bus->iface, so);
    if (dynamic_cast<hil::SocketCanChannel*>(bus->channel.get()) == nullptr) all_socketcan = false;
    bus->sink = std::make_unique<hil::canopen::BatchingSink>(*bus->channel);
    bus->master = std::make_unique<hil::canopen::Master>(*bus->sink, mo);
    const bool has_drive =
        std::any_of(map_.drives.begin(), map_.drives.end(),
                    [&](const hil::DriveEntry& d) { return d.bus == entry.name; });
    if (has_drive) {
      bus->bringup = std::make_unique<hil::DriveBringup>(
          *bus->master, map_, entry.name, options_.bus_map.parent_path(), options_.bringup);
    }
    buses_.push_back(std::move(bus));
  }
  for (auto& j : joints_) {
    for (std::size_t b = 0; b < buses_.size(); ++b) {
      if (buses_[b]->name == j->layout.entry->bus) j->layout.bus = static_cast<int>(b);
    }
    Bus& bus = *buses_[static_cast<std::size_t>(j->layout.bus)];
    j->layout.image = bus.bringup->Image(j->layout.entry->node);
    j->layout.has_tpdo2 = j->layout.entry->pdos.tpdo[1].has_value();
    j->layout.max_per_mille = j->layout.image->Get<std::uint16_t>(kMaxTorque, 0).value_or(1000);
    j->layout.per_mille_per_nm = 1e6 / (static_cast<double>(j->layout.entry->rated_torque_mnm) *
                                        j->layout.entry->gear_ratio);
    j->cycle.state.node = j->layout.entry->node;
    j->cycle.state.bus = static_cast<std::uint8_t>(j->layout.bus);
  }
  for (std::size_t c = 0; c < sensors_.size(); ++c) {
    Sensor& s = *sensors_[c];
    for (std::size_t b = 0; b < buses_.size(); ++b) {
      if (buses_[b]->name == s.layout.entry->bus) {
        s.layout.bus = static_cast<int>(b);
        buses_[b]->sensors.push_back(static_cast<int>(c));
      }
    }
  }
  if (!options_.bus_log.empty()) {
    bus_log_ = std::make_unique<hil::CandumpRecorder>(options_.bus_log);
  }
  if (all_socketcan && buses_.size() > 1) {
    poller_ = std::make_unique<hil::SocketCanPoller>();
    for (auto& b : buses_) poller_->Add(*dynamic_cast<hil::SocketCanChannel*>(b->channel.get()));
  }
  configured_ = true;
}

bool ExoskeletonHardware::BusFramesIn(const Bus& bus) const noexcept {
  for (const auto& [node, count] : bus.tpdo1_at_cycle) {
    if (bus.master->TpdoStatus(node, 1).received == count) return false;
  }
  return true;
}

void ExoskeletonHardware::NoteBusCycle(Bus& bus) {
  bus.tpdo1_at_cycle.clear();
  bus.tpdo1_at_cycle.reserve(joints_.size());
  for (const auto& j : joints_) {
    if (buses_[static_cast<std::size_t>(j->layout.bus)].get() == &bus) {
      bus.tpdo1_at_cycle.emplace_back(j->layout.entry->node,
                                      bus.master->TpdoStatus(j->layout.entry->node, 1).received);
    }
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

void ExoskeletonHardware::Fail(std::uint8_t node, std::string reason) {
  if (failure_.empty()) {
    failure_ = std::move(reason);
    failed_node_ = node;
  }
}

bool ExoskeletonHardware::Activate(RuntimeClock& clock,
                                   const std::function<void(std::string_view)>& progress,
                                   const HoldTorque& hold_torque) {
  if (!configured_) throw std::logic_error("ExoskeletonHardware::Activate() before Configure()");
  const auto tell = [&](const std::string& text) {
    if (progress) progress(text);
  };
  // 0. Sensors: start command 0x0B now. Every cycle the drives spend enabled at zero torque is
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
          const double lim = j.layout.max_per_mille;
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
      if (d.tpdo1_fresh && (d.statusword & 0x6F) != 0x27) {
        Fail(d.node,
             "node " + std::to_string(d.node) + " (" +
                 std::string(hil::kDefaultJoints[static_cast<std::size_t>(j)]) +
                 "): left Operation enabled while the sensors started: " + StateText(d.statusword));
      }
    }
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

const hil::canopen::MasterStats& ExoskeletonHardware::MasterStatsOf(int bus) const noexcept {
  return buses_[static_cast<std::size_t>(bus)]->master->Stats();
}

const hil::DriveEntry& ExoskeletonHardware::DriveOf(int joint) const noexcept {
  return *joints_[static_cast<std::size_t>(joint)]->layout.entry;
}

bool ExoskeletonHardware::AllEnabled() const noexcept {
  return std::all_of(joints_.begin(), joints_.end(),
                     [](const auto& j) { return (j->cycle.state.statusword & 0x6F) == 0x27; });
}

void ExoskeletonHardware::SafeCycles(RuntimeClock& clock, int max_cycles,
                                     const std::function<bool()>& done) noexcept {
  for (int k = 0; k < max_cycles; ++k) {
    const std::int64_t start = clock.Now();
    StartCycle(start);
    CollectCycle(clock, start);
    HardwareState st;
    Read(st);
    if (done()) return;
  }
}

DeactivateResult ExoskeletonHardware::Deactivate(RuntimeClock& clock) noexcept {
  DeactivateResult r;
  if (!configured_) {
    r.confirmed = true;
    return r;
  }
  const std::uint64_t start_cycle = cycle_;
  try {
    // Before the bring-up finished the drives never left the bring-up's hands: its safe state
    // (disable voltage, zero torque) is what the mirrors get.
    for (auto& b : buses_) {
      if (b->bringup) b->bringup->CommandSafeState();
    }
    const bool was_active = active_;
    active_ = false;
    HardwareCommand cmd;
    if (was_active) {
      // Quick stop with zero torque: the drives brake (0x605A) rather than let the arm fall.
      cmd.controlword.fill(kCwQuickStop);
      Write(cmd);
      SafeCycles(clock, options_.quick_stop_cycles, [&] {
        Write(cmd);
        return std::none_of(joints_.begin(), joints_.end(), [](const auto& j) {
          return (j->cycle.state.statusword & 0x6F) == 0x27;  // Operation enabled
        });
      });
    }
    cmd.controlword.fill(kCwDisableVoltage);
    Write(cmd);
    SafeCycles(clock, options_.disable_cycles, [&] {
      Write(cmd);
      return std::none_of(joints_.begin(), joints_.end(),
                          [](const auto& j) { return PowerStageOn(j->cycle.state.statusword); });
    });
    for (auto& s : sensors_) {
      (void)buses_[static_cast<std::size_t>(s->layout.bus)]->sink->Send(
          s->layout.profile->StopCommand());
    }
    for (auto& j : joints_) {
      (void)buses_[static_cast<std::size_t>(j->layout.bus)]->master->SendNmt(
          hil::canopen::NmtCommand::kEnterPreOperational, j->layout.entry->node);
    }
    FlushAll();
    if (bus_log_) {
      // Our last frames come back from the kernel after the last Spin(): into the log too.
      for (auto& b : buses_) {
        std::size_t n = 0;
        do {
          n = b->channel->ReceiveBatch(rx_);
          for (std::size_t i = 0; i < n; ++i) {
            bus_log_->Record(rx_[i].stamp_ns, b->channel->Name(), rx_[i].frame);
          }
        } while (n == rx_.size());
      }
      (void)bus_log_->Flush();
    }
    r.cycles = static_cast<int>(cycle_ - start_cycle);
    r.confirmed = true;
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      const Joint& j = *joints_[i];
      // A drive never heard from (no boot-up) cannot have been enabled by this master.
      const bool heard =
          buses_[static_cast<std::size_t>(j.layout.bus)]->master->Node(j.layout.entry->node).heard;
      if (heard && j.cycle.state.statusword != 0 && PowerStageOn(j.cycle.state.statusword)) {
        r.confirmed = false;
        if (!r.detail.empty()) r.detail += "; ";
        r.detail += "node " + std::to_string(j.layout.entry->node) + " (" + j.layout.entry->joint +
                    ") still " + StateText(j.cycle.state.statusword);
      }
    }
  } catch (...) {
    r.confirmed = false;
    r.detail = "shutdown interrupted by an exception";
  }
  return r;
}

}  // namespace exo::controller
