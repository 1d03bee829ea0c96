#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/sim/devices/sim_bus.hpp"

namespace exo::sim::devices {

/// One bus: its channel, the sink its devices send through (batched per cycle, counting the
/// load), the frames taken from the channel and not yet acted on, the SYNC barrier state.
struct SimBus::Bus final : hil::canopen::FlushListener {
  /// Queues for the channel; what goes out is counted at the flush (OnFlushed).
  class Sink final : public hil::canopen::FrameSink {
   public:
    explicit Sink(Bus& bus) noexcept : bus_(bus) {}
    hil::SendStatus Send(const hil::CanFrame& frame) noexcept override {
      if (bus_.muted) {
        ++bus_.frames_muted;
        return hil::SendStatus::kOk;  // the device cannot tell: its frame is lost on the wire
      }
      return bus_.batch.Send(frame);
    }

   private:
    Bus& bus_;
  };

  /// Most frames taken from the channel in one ReceiveBatch().
  static constexpr std::size_t kRxBatch = 64;

  Bus(hil::BusEntry e, std::unique_ptr<hil::CanChannel> ch)
      : entry(std::move(e)), channel(std::move(ch)), sink(*this), batch(*channel, this) {}

  void OnFlushed(std::span<const hil::CanFrame> frames,
                 std::span<const hil::SendStatus> status) noexcept override {
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if (status[i] == hil::SendStatus::kOk) {
        meter.Add(frames[i]);
      } else {
        ++tx_failed;
      }
    }
  }

  hil::BusEntry entry;
  std::unique_ptr<hil::CanChannel> channel;
  Sink sink;
  hil::canopen::BatchingSink batch;
  BusLoadMeter meter;
  std::vector<std::size_t> drives;    // indices into drives_
  std::vector<std::size_t> sensors;   // indices into sensors_
  std::vector<std::size_t> hardware;  // drives_ played by hardware (Mixed HIL), not in `drives`
  double sync_time_s = 0.0;           // simulated time at this bus's last SYNC
  std::uint64_t syncs = 0;
  std::uint64_t syncs_dropped = 0;  // SYNCs a sync_loss fault kept from the devices
  std::uint64_t tx_failed = 0;
  std::uint64_t frames_muted = 0;
  bool muted = false;  // bus_off injected: no device frame reaches the bus
  bool held = false;
  hil::CanFrame held_frame;
  // Taken from the channel (and logged), not yet acted on: rx[rx_next .. rx_count).
  std::array<hil::ReceivedFrame, kRxBatch> rx{};
  std::size_t rx_next = 0;
  std::size_t rx_count = 0;
  bool drained = false;  // this Service() found the channel empty
  [[nodiscard]] bool member() const noexcept { return !drives.empty() || !sensors.empty(); }
};

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

SimBus::SimBus(const hil::BusMap& map, const std::filesystem::path& eds_dir, SimWorld& world,
               std::vector<std::unique_ptr<hil::CanChannel>> channels, const SimBusParams& params)
    : params_(params), world_(&world) {
  if (channels.size() != map.buses.size()) {
    throw std::runtime_error("SimBus: " + std::to_string(channels.size()) +
                             " channel(s) given for the bus map's " +
                             std::to_string(map.buses.size()) + " bus(es)");
  }
  const double dt = world.params().world.sub_step_s;
  const double period_s = static_cast<double>(params.cycle_period_ns) * 1e-9;
  const double n = std::round(period_s / dt);
  if (params.cycle_period_ns <= 0 || n < 1.0 || std::abs(n * dt - period_s) > 1e-9) {
    throw std::runtime_error("cycle period " + std::to_string(params.cycle_period_ns) +
                             " ns is not a whole number of physics sub-steps of " +
                             std::to_string(dt) + " s");
  }
  sub_steps_per_cycle_ = static_cast<int>(n);

  for (std::size_t i = 0; i < map.buses.size(); ++i) {
    if (!channels[i]) throw std::runtime_error("SimBus: no channel for bus " + map.buses[i].name);
    buses_.push_back(std::make_unique<Bus>(map.buses[i], std::move(channels[i])));
  }
  const auto bus_index = [&](const std::string& name, const std::string& what) {
    for (std::size_t i = 0; i < map.buses.size(); ++i) {
      if (map.buses[i].name == name) return i;
    }
    throw std::runtime_error(what + ": bus '" + name + "' is not in the bus map");
  };

  drives_.reserve(map.drives.size());
  for (const hil::DriveEntry& d : map.drives) {
    const std::string what = "drive " + d.joint + " (node " + std::to_string(d.node) + ")";
    DriveSlot slot(params.i2t);
    slot.entry = d;
    slot.bus = bus_index(d.bus, what);
    int joint = -1;
    try {
      joint = world.exo().JointIndex(d.joint);
    } catch (const std::exception& e) {
      throw std::runtime_error(what + ": the exoskeleton has no joint '" + d.joint + "' (" +
                               e.what() + ")");
    }
    slot.joint = joint;
    for (const std::string& h : params.hardware_drives) {
      slot.hardware = slot.hardware || h == d.joint || h == std::to_string(d.node);
    }
    // A joint played by hardware is prescribed where the real drive puts it; its brake is the
    // real motor's, not the simulator's.
    JointDriveModel& drive = world.drive(joint);
    slot.plant = std::make_unique<SimDrivePlant>(
        DriveScaling::FromEntry(d), drive,
        params.holding_brakes && !slot.hardware ? drive.params().torque_limit_nm : 0.0);
    if (slot.hardware) {
      // Where the drive's TPDOs carry 0x6064 and 0x606C (CiA 301 pre-defined COB-IDs).
      for (std::size_t pdo = 0; pdo < d.pdos.tpdo.size(); ++pdo) {
        if (!d.pdos.tpdo[pdo]) continue;
        std::size_t bit = 0;
        for (const std::uint32_t m : d.pdos.tpdo[pdo]->mapping) {
          const std::uint32_t index = m >> 16;
          const std::uint32_t bits = m & 0xFFU;
          const DriveSlot::Mapped at{static_cast<std::uint32_t>(0x180U + 0x100U * pdo + d.node),
                                     bit / 8};
          if (bits == 32 && bit % 8 == 0 && index == 0x6064) slot.position = at;
          if (bits == 32 && bit % 8 == 0 && index == 0x606C) slot.velocity = at;
          bit += bits;
        }
      }
      if (slot.position.cob_id == 0) {
        throw std::runtime_error(what +
                                 " is played by hardware, but the bus map's TPDOs carry no "
                                 "0x6064 position (32 bit) to follow");
      }
    }
    const std::filesystem::path eds = eds_dir / d.eds;
    try {
      slot.gate = std::make_unique<DriveOutputGate>(buses_[slot.bus]->sink, d.node);
      slot.drive =
          std::make_unique<hil::cia402::Cia402Drive>(eds, d.node, *slot.gate, params.drive);
      slot.torque_actual = slot.drive->od().Ref<std::int16_t>(0x6077, 0);
      slot.max_torque = slot.drive->od().Ref<std::uint16_t>(0x6072, 0);
    } catch (const std::exception& e) {
      throw std::runtime_error(what + ": " + e.what());
    }
    hil::canopen::ObjectDictionary& od = slot.drive->od();
    if (od.Set<std::uint32_t>(0x6076, 0, d.rated_torque_mnm) != hil::canopen::SdoAbortCode::kNone) {
      throw std::runtime_error(what + ": rated torque " + std::to_string(d.rated_torque_mnm) +
                               " mN m does not fit 0x6076 of " + eds.string());
    }
    od.StoreAsPowerOnValue(0x6076, 0);
    slot.drive->SetPlant(slot.plant.get());
    (slot.hardware ? buses_[slot.bus]->hardware : buses_[slot.bus]->drives)
        .push_back(drives_.size());
    drives_.push_back(std::move(slot));
  }

  sensors_.reserve(map.sensors.size());
  for (std::size_t i = 0; i < map.sensors.size(); ++i) {
    const hil::SensorEntry& s = map.sensors[i];
    const std::string what = "sensor " + s.name;
    SensorSlot slot;
    slot.bus = bus_index(s.bus, what);
    const std::string frame = "ft_" + Lower(s.name);
    try {
      slot.frame_link = world.exo().LinkIndex(frame);
    } catch (const std::exception& e) {
      std::string message = what;
      message += ": the exoskeleton has no sensor frame '";
      message += frame;
      message += "' (";
      message += e.what();
      message += ')';
      throw std::runtime_error(message);
    }
    slot.strap = world.StrapIndex(s.name);
    FtSensorParams p = params.sensor;
    p.seed = params.sensor.seed + i;
    slot.sensor = std::make_unique<SimFtSensor>(s, p, buses_[slot.bus]->sink);
    buses_[slot.bus]->sensors.push_back(sensors_.size());
    sensors_.push_back(std::move(slot));
  }
  function_at_sync_.assign(drives_.size(), hil::cia402::DriveFunction::kOff);
  for (const std::string& h : params.hardware_drives) {
    if (std::none_of(map.drives.begin(), map.drives.end(), [&](const hil::DriveEntry& d) {
          return h == d.joint || h == std::to_string(d.node);
        })) {
      throw std::runtime_error("hardware drive '" + h +
                               "': no drive with that joint name or node id in the bus map");
    }
  }
  if (params.master_loss_periods < 0) {
    throw std::runtime_error("master_loss_periods " + std::to_string(params.master_loss_periods) +
                             ": expected >= 0 (0 = the physics always waits for SYNC)");
  }
}

SimBus::~SimBus() = default;

const std::string& SimBus::bus_name(std::size_t bus) const noexcept {
  return buses_[bus]->entry.name;
}
std::uint32_t SimBus::bitrate(std::size_t bus) const noexcept { return buses_[bus]->entry.bitrate; }
hil::CanChannel& SimBus::channel(std::size_t bus) noexcept { return *buses_[bus]->channel; }
BusLoadMeter& SimBus::load(std::size_t bus) noexcept { return buses_[bus]->meter; }
std::uint64_t SimBus::syncs(std::size_t bus) const noexcept { return buses_[bus]->syncs; }
bool SimBus::Held(std::size_t bus) const noexcept { return buses_[bus]->held; }

std::int64_t SimBus::DrivePeriodNs(std::size_t i) const noexcept {
  const hil::canopen::ObjectDictionary& od = drives_[i].drive->od();
  const auto value = od.Get<std::uint8_t>(0x60C2, 1);
  const auto index = od.Get<std::int8_t>(0x60C2, 2);
  if (!value || !index || *index < -9 || *index > 0) return 0;
  std::int64_t scale = 1'000'000'000;
  // NOLINTNEXTLINE(bugprone-signed-char-misuse): 0x60C2:2 is a signed exponent (CiA 402 INTEGER8).
  for (int e = *index; e < 0; ++e) scale /= 10;
  return std::int64_t{*value} * scale;
}

void SimBus::Start(std::int64_t now_ns) noexcept {
  for (DriveSlot& d : drives_) {
    if (!d.hardware) d.drive->Start(now_ns);  // a real drive boots by itself
  }
  for (SensorSlot& s : sensors_) s.sensor->Reset();
  UpdateSensors();
  UpdatePowerStages();
  FlushTx();
}

void SimBus::Service(std::int64_t now_ns) noexcept {
  // Frames are taken from a channel a batch at a time (one recvmmsg on SocketCAN drains it) and
  // acted on in bus order; a bus held at the SYNC barrier keeps the rest of its batch for later.
  // A batch shorter than kRxBatch drained the channel: no second call in this Service() (what
  // arrives meanwhile wakes the next wait).
  for (auto& b : buses_) b->drained = false;
  bool progress = true;
  while (progress) {
    progress = false;
    for (std::size_t b = 0; b < buses_.size(); ++b) {
      Bus& bus = *buses_[b];
      while (!bus.held) {
        if (bus.rx_next == bus.rx_count) {
          if (bus.drained) break;
          bus.rx_next = 0;
          bus.rx_count = bus.channel->ReceiveBatch(bus.rx);
          bus.drained = bus.rx_count < bus.rx.size();
          if (bus.rx_count == 0) break;
          if (bus_log_ != nullptr) {
            for (std::size_t i = 0; i < bus.rx_count; ++i) {
              bus_log_->Record(bus.rx[i].stamp_ns, bus.channel->Name(), bus.rx[i].frame);
            }
          }
        }
        const hil::ReceivedFrame& rf = bus.rx[bus.rx_next++];
        if (rf.own) continue;  // our own frame back (for the bus log): not for the devices
        progress = true;
        if (FromTheMaster(rf.frame)) last_master_frame_ns_ = now_ns;
        ++stats_.frames_received;
        bus.meter.Add(rf.frame);
        Dispatch(b, rf.frame, now_ns);
      }
    }
  }
  Poll(now_ns);
}

bool SimBus::FromTheMaster(const hil::CanFrame& f) const noexcept {
  const std::uint32_t function = f.id & 0x780U;
  // SDO requests and answers: a service tool's (exo-validate reads the drives after a master
  // death) or a hardware drive's; they pace no cycle.
  if (f.extended || function == 0x580U || function == 0x600U) return false;
  // A hardware drive's own frames (EMCY, TPDOs, heartbeat) are not the master's either.
  const std::uint32_t node = f.id & 0x7FU;
  const bool device_frame = function == 0x080U || function == 0x180U || function == 0x280U ||
                            function == 0x380U || function == 0x480U || function == 0x700U;
  if (node != 0 && device_frame) {
    for (const DriveSlot& d : drives_) {
      if (d.hardware && d.entry.node == node) return false;
    }
  }
  return true;
}

void SimBus::DrainToLog() noexcept {
  if (bus_log_ == nullptr) return;
  for (auto& b : buses_) {
    Bus& bus = *b;
    // What is left of a batch held at the SYNC barrier was recorded when it was taken.
    std::size_t n = 0;
    do {
      n = bus.channel->ReceiveBatch(bus.rx);
      for (std::size_t i = 0; i < n; ++i) {
        bus_log_->Record(bus.rx[i].stamp_ns, bus.channel->Name(), bus.rx[i].frame);
      }
    } while (n == bus.rx.size());
    bus.rx_next = bus.rx_count = 0;
  }
}

void SimBus::FlushTx() noexcept {
  for (auto& b : buses_) (void)b->batch.Flush();
}

void SimBus::Poll(std::int64_t now_ns) noexcept {
  for (ScheduledFault& f : faults_) {
    if (!f.active || f.spec.kind != FaultKind::kBusOff || f.window.end_sync == UINT64_MAX) continue;
    const auto cycles = static_cast<std::int64_t>(f.window.end_sync - f.window.first_sync);
    if (now_ns - f.began_ns < cycles * params_.cycle_period_ns) continue;
    f.active = false;
    f.done = true;
    ++stats_.faults_ended;
    BeginFault(f, false);
  }
  for (DriveSlot& d : drives_) {
    if (!d.hardware) d.drive->Poll(now_ns);
  }
  SuperviseSync(now_ns);
  UpdatePowerStages();
  std::uint64_t failed = 0;
  std::uint64_t muted = 0;
  for (const auto& b : buses_) muted += b->frames_muted;
  for (const DriveSlot& d : drives_) muted += d.gate->muted;
  FlushTx();
  for (const auto& b : buses_) failed += b->tx_failed;
  stats_.tx_failed = failed;
  stats_.frames_muted = muted;
}

void SimBus::Dispatch(std::size_t b, const hil::CanFrame& f, std::int64_t now_ns) noexcept {
  Bus& bus = *buses_[b];
  if (f.error) {
    ++stats_.error_frames_rx;  // a controller report, not a frame for the devices
    return;
  }
  const bool sync = !f.extended && !f.remote && !f.error && !f.fd && f.id == params_.sync_cob_id;
  if (sync && bus.member()) {
    if (DropSync(b)) return;
    if (bus.syncs > stats_.cycles) {
      // This bus is a cycle ahead: wait for the others (see the file comment).
      bus.held = true;
      bus.held_frame = f;
      ++stats_.held_syncs;
      return;
    }
    OnSync(b, f, now_ns);
    return;
  }
  for (const std::size_t i : bus.drives) {
    DriveSlot& d = drives_[i];
    if (d.rpdo_loss > 0 && IsRpdoOf(f, d.entry.node)) {
      ++stats_.rpdos_dropped;  // rpdo_loss: lost before the drive
      continue;
    }
    d.drive->HandleFrame(f, now_ns);
  }
  for (const std::size_t i : bus.sensors) sensors_[i].sensor->HandleFrame(f);
  for (const std::size_t i : bus.hardware) ReadHardwareDrive(drives_[i], f, bus.sync_time_s);
}

void SimBus::OnSync(std::size_t b, const hil::CanFrame& f, std::int64_t now_ns) noexcept {
  Bus& bus = *buses_[b];
  ++bus.syncs;
  bus.sync_time_s = world_->time_s();  // what a real drive on this bus samples now
  if (!faults_.empty()) ApplyFaults(b, bus.syncs, now_ns);
  for (const std::size_t i : bus.drives) drives_[i].drive->HandleFrame(f, now_ns);
  CheckOverCurrent(b);
  for (const std::size_t i : bus.sensors) sensors_[i].sensor->OnSync();
  TryAdvance(now_ns);
}

void SimBus::CheckOverCurrent(std::size_t b) noexcept {
  const double period_s = static_cast<double>(params_.cycle_period_ns) * 1e-9;
  for (const std::size_t i : buses_[b]->drives) {
    DriveSlot& d = drives_[i];
    const hil::canopen::ObjectDictionary& od = d.drive->od();
    if (!d.i2t.Update(od.Get(d.torque_actual), od.Get(d.max_torque), period_s)) continue;
    const hil::cia402::State s = d.drive->state();
    if (s == hil::cia402::State::kFault || s == hil::cia402::State::kFaultReactionActive) continue;
    ++stats_.overcurrent_faults;
    d.drive->Fault(kOverCurrentCode);
  }
}

void SimBus::SetFaults(const std::vector<FaultSpec>& faults) {
  std::vector<ScheduledFault> out;
  const double period_s = static_cast<double>(params_.cycle_period_ns) * 1e-9;
  for (const FaultSpec& spec : faults) {
    ScheduledFault f;
    f.spec = spec;
    f.window = WindowOf(spec, period_s);
    bool found = false;
    // rpdo_loss:BUS: every emulated drive of the bus loses its RPDOs (a master that sends SYNC
    // but no RPDOs): one fault per drive.
    if (spec.kind == FaultKind::kRpdoLoss) {
      for (std::size_t b = 0; b < buses_.size() && !found; ++b) {
        if (buses_[b]->entry.name != spec.target && buses_[b]->channel->Name() != spec.target) {
          continue;
        }
        found = true;
        for (std::size_t i = 0; i < drives_.size(); ++i) {
          if (drives_[i].bus != b || drives_[i].hardware) continue;
          f.device = i;
          f.bus = b;
          out.push_back(f);
        }
      }
      if (found) continue;
    }
    switch (TargetKindOf(spec.kind)) {
      case FaultTargetKind::kDrive:
        for (std::size_t i = 0; i < drives_.size() && !found; ++i) {
          const hil::DriveEntry& e = drives_[i].entry;
          if (e.joint == spec.target || std::to_string(e.node) == spec.target) {
            if (drives_[i].hardware) {
              throw std::invalid_argument("fault '" + spec.text + "': drive '" + spec.target +
                                          "' is played by hardware: exo-sim cannot inject "
                                          "into it");
            }
            f.device = i;
            f.bus = drives_[i].bus;
            found = true;
          }
        }
        break;
      case FaultTargetKind::kSensor:
        for (std::size_t i = 0; i < sensors_.size() && !found; ++i) {
          if (Lower(sensors_[i].sensor->entry().name) == Lower(spec.target)) {
            f.device = i;
            f.bus = sensors_[i].bus;
            found = true;
          }
        }
        if (found && spec.kind == FaultKind::kSensorSwap) {
          f.other = sensors_.size();
          for (std::size_t i = 0; i < sensors_.size(); ++i) {
            if (Lower(sensors_[i].sensor->entry().name) == Lower(spec.other)) f.other = i;
          }
          if (f.other == sensors_.size() || f.other == f.device || sensors_[f.other].bus != f.bus) {
            throw std::invalid_argument("fault '" + spec.text + "': other sensor '" + spec.other +
                                        "': expected another sensor of the bus map on the "
                                        "target's bus");
          }
        }
        break;
      case FaultTargetKind::kBus:
        for (std::size_t i = 0; i < buses_.size() && !found; ++i) {
          if (buses_[i]->entry.name == spec.target || buses_[i]->channel->Name() == spec.target) {
            f.device = i;
            f.bus = i;
            found = true;
          }
        }
        if (found && !emitter_ && spec.kind != FaultKind::kSyncLoss) {
          throw std::invalid_argument("fault '" + spec.text +
                                      "': bus faults need an error-frame emitter");
        }
        break;
    }
    if (found && spec.kind == FaultKind::kJerk && !world_->has_arm()) {
      throw std::invalid_argument("fault '" + spec.text +
                                  "': jerk is the person's torque: it needs the arm "
                                  "(human.enabled: true)");
    }
    if (!found) {
      const char* what = TargetKindOf(spec.kind) == FaultTargetKind::kDrive
                             ? "no drive with that joint name or node id"
                         : TargetKindOf(spec.kind) == FaultTargetKind::kSensor
                             ? "no sensor of that name"
                             : "no bus of that name";
      throw std::invalid_argument("fault '" + spec.text + "': target '" + spec.target +
                                  "': " + what + " in the bus map");
    }
    out.push_back(std::move(f));
  }
  faults_ = std::move(out);
  // A sensor_swap at START 0 is a wiring error: the sensors answer on each other's ids from
  // power-on (the bring-up's identity read sees it), not from the first SYNC.
  for (ScheduledFault& f : faults_) {
    if (f.spec.kind == FaultKind::kSensorSwap && f.spec.start_s == 0.0 && !f.active) {
      f.active = true;
      ++stats_.faults_begun;
      BeginFault(f, true);
    }
  }
}

void SimBus::ApplyFaults(std::size_t b, std::uint64_t sync, std::int64_t now_ns) noexcept {
  // tpdo_delay: the delay lines count this bus's SYNCs (and release what is due, before the
  // drives answer this SYNC and before a delay that ends now lets the held frames go).
  for (const std::size_t i : buses_[b]->drives) drives_[i].gate->OnSync(sync);
  for (ScheduledFault& f : faults_) {
    if (f.bus != b || f.done || f.spec.kind == FaultKind::kSyncLoss) continue;
    if (!f.active && sync >= f.window.first_sync && sync < f.window.end_sync) {
      f.active = true;
      f.began_ns = now_ns;
      ++stats_.faults_begun;
      BeginFault(f, true);
    }
    // A master whose controller is bus-off sends no SYNC: bus_off ends on the clock (Poll()).
    if (f.active && f.spec.kind != FaultKind::kBusOff && sync >= f.window.end_sync) {
      f.active = false;
      f.done = true;
      ++stats_.faults_ended;
      BeginFault(f, false);
    }
    // drive_reboot is an event: over once the drive has booted.
    if (f.active && f.spec.kind == FaultKind::kDriveReboot) {
      f.active = false;
      f.done = true;
      ++stats_.faults_ended;
    }
  }
  // A delay that ended at this SYNC: its held frames go out now (OnSync releases all).
  for (const std::size_t i : buses_[b]->drives) {
    DriveOutputGate& g = *drives_[i].gate;
    if (g.tpdo_delay <= 0 && g.held() > 0) g.OnSync(sync);
  }
}

void SimBus::BeginFault(ScheduledFault& f, bool begin) noexcept {
  constexpr auto kWarning =
      static_cast<std::uint8_t>(hil::can_err::kCtrlRxWarning | hil::can_err::kCtrlTxWarning);
  constexpr auto kPassive =
      static_cast<std::uint8_t>(hil::can_err::kCtrlRxPassive | hil::can_err::kCtrlTxPassive);
  const int step = begin ? 1 : -1;
  const auto sensor_fault = [&](SensorFault kind) {
    sensors_[f.device].sensor->SetFault(begin ? kind : SensorFault::kNone);
  };
  const auto error_frame = [&](std::uint32_t cls, std::uint8_t ctrl) {
    hil::CanFrame e;
    e.error = true;
    e.id = cls;
    e.len = 8;
    e.data[1] = ctrl;
    if (!emitter_ || !emitter_(f.bus, e)) ++stats_.error_frames_failed;
  };
  switch (f.spec.kind) {
    case FaultKind::kDriveEmcy: {
      hil::cia402::Cia402Drive& d = *drives_[f.device].drive;
      if (begin) {
        d.Fault(f.spec.code, f.window.end_sync != UINT64_MAX);
      } else {
        d.ClearFaultCondition();
      }
      break;
    }
    case FaultKind::kDriveSilent: drives_[f.device].gate->silent += step; break;
    case FaultKind::kDriveNoTpdo: drives_[f.device].gate->no_tpdo += step; break;
    case FaultKind::kDriveNoHeartbeat: drives_[f.device].gate->no_heartbeat += step; break;
    case FaultKind::kSensorSilent: sensor_fault(SensorFault::kSilent); break;
    case FaultKind::kSensorStuck: sensor_fault(SensorFault::kStuck); break;
    case FaultKind::kSensorSaturated: sensor_fault(SensorFault::kSaturated); break;
    case FaultKind::kSensorGarbage: sensor_fault(SensorFault::kGarbage); break;
    case FaultKind::kBusWarning:
      error_frame(hil::can_err::kCtrl, begin ? kWarning : hil::can_err::kCtrlActive);
      break;
    case FaultKind::kBusPassive:
      error_frame(hil::can_err::kCtrl, begin ? kPassive : hil::can_err::kCtrlActive);
      break;
    case FaultKind::kBusOff:
      error_frame(begin ? hil::can_err::kBusOff : hil::can_err::kRestarted, 0);
      buses_[f.bus]->muted = begin;
      break;
    case FaultKind::kSyncLoss: break;  // DropSync() acts on every SYNC
    case FaultKind::kRpdoLoss: drives_[f.device].rpdo_loss += step; break;
    case FaultKind::kTpdoDelay:
      // Nested delays: the latest one that began rules while it lasts.
      drives_[f.device].gate->tpdo_delay = begin ? static_cast<int>(f.spec.value) : 0;
      break;
    case FaultKind::kTpdoDuplicate: drives_[f.device].gate->tpdo_duplicate += step; break;
    case FaultKind::kTpdoLength:
      drives_[f.device].gate->tpdo_length = begin ? static_cast<int>(f.spec.value) : -1;
      break;
    case FaultKind::kDriveReboot: {
      if (!begin) break;
      // A reset of the drive's processor: what NMT reset node does (SlaveNode: boot-up
      // 0x700 + n #00, the dictionary at its power-on values, pre-operational; the state
      // machine back to Not ready / Switch on disabled, the power stage off).
      DriveSlot& d = drives_[f.device];
      ++stats_.drive_reboots;
      d.drive->HandleFrame(hil::CanFrame::Classic(0x000, {0x81, d.entry.node}), f.began_ns);
      d.plant->SetPowered(false);
      break;
    }
    case FaultKind::kHardStop:
      world_->SetExtraTorque(false, drives_[f.device].joint, begin ? f.spec.value : 0.0);
      break;
    case FaultKind::kJerk:
      // The person's joint at the same chain position (EL2: elbow_flexion; docs/simulator.md).
      world_->SetExtraTorque(true, drives_[f.device].joint, begin ? f.spec.value : 0.0);
      break;
    case FaultKind::kSensorDrift:
      sensors_[f.device].sensor->SetDrift(begin ? f.spec.value : 0.0, world_->time_s());
      break;
    case FaultKind::kSensorSwap: {
      SimFtSensor& a = *sensors_[f.device].sensor;
      SimFtSensor& o = *sensors_[f.other].sensor;
      a.SetWireProfile(begin ? &o.profile() : nullptr);
      o.SetWireProfile(begin ? &a.profile() : nullptr);
      break;
    }
  }
}

bool SimBus::DropSync(std::size_t b) noexcept {
  Bus& bus = *buses_[b];
  const std::uint64_t wire = bus.syncs + bus.syncs_dropped + 1;  // this SYNC on the wire
  bool drop = false;
  for (ScheduledFault& f : faults_) {
    if (f.bus != b || f.done || f.spec.kind != FaultKind::kSyncLoss) continue;
    if (wire >= f.window.end_sync) {
      if (f.active) {
        f.active = false;
        f.done = true;
        ++stats_.faults_ended;
      }
      continue;
    }
    if (wire < f.window.first_sync) continue;
    if (!f.active) {
      f.active = true;
      ++stats_.faults_begun;
    }
    drop = true;
  }
  if (drop) {
    ++bus.syncs_dropped;
    ++stats_.syncs_dropped;
  }
  sync_dropped_ = drop;
  return drop;
}

void SimBus::SuperviseSync(std::int64_t now_ns) noexcept {
  if (params_.master_loss_periods <= 0 || last_cycle_ns_ < 0) return;
  const std::int64_t period = params_.cycle_period_ns;
  if (!sync_lost_) {
    const std::int64_t window = std::int64_t{params_.master_loss_periods} * period;
    // A lock-step master waiting for a late frame sends no SYNC either, but its heartbeat (or
    // any other frame) shows it is there; a sync_loss fault is a master loss whatever else comes.
    if (now_ns - last_cycle_ns_ <= window) return;
    if (!sync_dropped_ && now_ns - last_master_frame_ns_ <= window) return;
    sync_lost_ = true;
    ++stats_.master_losses;
    next_free_cycle_ns_ = last_cycle_ns_ + period;  // when the SYNC after the last was due
    for (std::size_t i = 0; i < drives_.size(); ++i) {
      if (drives_[i].drive->machine().Function() != function_at_sync_[i]) {
        ++stats_.early_reactions;  // it acts from the last SYNC on in the catch-up
        break;
      }
    }
  }
  // The catch-up at detection, then one cycle per period as the clock passes.
  while (next_free_cycle_ns_ <= now_ns) {
    RunCycleWithoutSync(now_ns);
    next_free_cycle_ns_ += period;
  }
}

void SimBus::RunCycleWithoutSync(std::int64_t now_ns) noexcept {
  for (DriveSlot& d : drives_) {
    if (!d.hardware) d.drive->RunWithoutSync(now_ns);
  }
  ++cycles_since_sync_;
  ++stats_.cycles_without_sync;
  if (observer_ != nullptr) {
    observer_->OnCycle({stats_.cycles, world_->time_s(), cycles_since_sync_});
  }
  UpdatePowerStages();
  StepPhysics();
}

void SimBus::TryAdvance(std::int64_t now_ns) noexcept {
  for (const auto& bus : buses_) {
    if (bus->member() && bus->syncs <= stats_.cycles) return;  // SYNC k still missing there
  }
  // A SYNC closed this cycle: the master is there (again).
  last_cycle_ns_ = now_ns;
  sync_lost_ = false;
  cycles_since_sync_ = 0;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    function_at_sync_[i] = drives_[i].drive->machine().Function();
  }
  if (observer_ != nullptr) {
    observer_->OnCycle({stats_.cycles + 1, world_->time_s(), 0});
  }
  UpdatePowerStages();
  // The answers to this SYNC go out before the physics runs, so the master computes while the
  // simulator steps (the one-cycle delay of synchronous PDOs).
  FlushTx();
  StepPhysics();
  ++stats_.cycles;
  // With the bus log on, the kernel has handed our answers back by now (the channels receive
  // their own frames): one more receive in this Service() takes them (and whatever the master
  // sent meanwhile), instead of a second wake-up and clock read for them.
  if (bus_log_ != nullptr) {
    for (auto& b : buses_) b->drained = false;
  }
  // Release the buses that are a cycle ahead; each holds one SYNC at most.
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    Bus& bus = *buses_[b];
    if (!bus.held) continue;
    bus.held = false;
    OnSync(b, bus.held_frame, now_ns);
  }
}

void SimBus::ReadHardwareDrive(DriveSlot& d, const hil::CanFrame& f, double sync_time_s) noexcept {
  if (f.extended || f.remote || f.error) return;
  const auto value = [&](const DriveSlot::Mapped& m, double& out) {
    if (m.cob_id == 0 || f.id != m.cob_id || f.len < m.byte + 4) return false;
    const auto counts =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(f.data[m.byte]) |
                                  (static_cast<std::uint32_t>(f.data[m.byte + 1]) << 8) |
                                  (static_cast<std::uint32_t>(f.data[m.byte + 2]) << 16) |
                                  (static_cast<std::uint32_t>(f.data[m.byte + 3]) << 24));
    out = static_cast<double>(counts) / d.plant->scaling().counts_per_rad;
    return true;
  };
  const bool position = value(d.position, d.sample.position_rad);
  const bool velocity = value(d.velocity, d.sample.velocity_rad_s);
  if (!position && !velocity) return;
  ++d.sample.tpdos;
  if (position) {
    d.sample.have_position = true;
    d.sample.sample_time_s = sync_time_s;
  }
}

void SimBus::PrescribeHardwareJoints() noexcept {
  bool any = false;
  const double t = world_->time_s();
  for (const DriveSlot& d : drives_) {
    if (!d.hardware || !d.sample.have_position) continue;
    const HardwareDriveSample& s = d.sample;
    world_->PrescribeExoJoint(d.joint, s.position_rad + s.velocity_rad_s * (t - s.sample_time_s),
                              s.velocity_rad_s);
    any = true;
  }
  if (any) world_->Refresh();
}

void SimBus::StepPhysics() noexcept {
  for (int k = 0; k < sub_steps_per_cycle_; ++k) {
    PrescribeHardwareJoints();
    world_->Step(1);
    // Again after the step: within it the joint's own dynamics moved it (a quick-stopping
    // neighbour's brake torque moved WR3 by 1.1 mrad), but a joint played by hardware is where
    // the real drive puts it, at the end of every sub-step as at its start.
    PrescribeHardwareJoints();
    ++stats_.sub_steps;
    UpdateSensors();
  }
}

void SimBus::UpdateSensors() noexcept {
  const double t = world_->time_s();
  for (SensorSlot& s : sensors_) {
    Wrench w{};
    if (s.strap >= 0) {
      const StrapState& st = world_->strap(s.strap).state();
      w = WrenchInSensorFrame(world_->exo_kinematics().UrdfFrame(s.frame_link), st.point, st.force,
                              st.torque);
    }
    s.sensor->Update(t, w);
  }
}

void SimBus::UpdatePowerStages() noexcept {
  for (DriveSlot& d : drives_) {
    if (d.drive->machine().Function() == hil::cia402::DriveFunction::kOff) {
      d.plant->SetPowered(false);
    }
  }
}

}  // namespace exo::sim::devices
