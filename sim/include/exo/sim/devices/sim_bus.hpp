#pragma once
/// @file
/// SimBus: every emulated device of a bus map on its CAN channel(s), and the simulator's clock.
///
/// Devices: one hil::cia402::Cia402Drive per bus-map drive (object dictionary from its EDS,
/// 0x6076 = the bus map's rated torque kept as a power-on value, as exo-drive-emu does), each
/// with a SimDrivePlant over the exoskeleton joint of the same name; one SimFtSensor per
/// bus-map sensor, reading the strap of the same name (UA, FA, HA) in the exoskeleton frame
/// `ft_<name>` (lower case). Frames received on a bus go to the devices of that bus only; what
/// the devices send goes out on their bus.
///
/// Time (the design brief's "Time"): SYNC is the clock. The simulator never paces itself; it
/// follows the master's SYNC, whether the master sends it from a timer (real-time pacing) or as
/// soon as its cycle is done (lock-step pacing).
///  - On SYNC k of a bus, every drive of that bus latches the RPDO received since SYNC k-1, runs
///    its state machine, samples its plant (the joint state at simulated time (k-1) T) and sends
///    its TPDOs; every sensor of that bus with output on sends the sample it holds.
///  - When SYNC k has arrived on every bus that carries a device, the CycleObserver (ground
///    truth) sees the state at (k-1) T, and the physics advances one cycle period T in
///    sub-steps (T / sub_step of them, an integer), the sensors sampling after each sub-step.
///  - A bus whose SYNC k+1 arrives before every other bus had SYNC k waits: that SYNC, and
///    every frame after it on that bus, stays queued (the channel holds them) until the physics
///    has stepped, so no drive samples a state older than its SYNC says (counted in
///    SimBusStats::held_syncs).
/// Simulated time is therefore cycles x T, however fast or slow the SYNCs come, as long as the
/// master sends SYNC.
///
/// Master loss (SimBusParams::master_loss_periods = N > 0; docs/simulator.md "Master loss"):
/// when no SYNC has closed a cycle for longer than N cycle periods of the clock given to
/// Service()/Poll() and no frame of the master has come for as long (a lock-step master waiting
/// for a late frame still sends its heartbeat; SDO traffic, a service tool's, and a hardware
/// drive's own frames are not the master's), or a sync_loss fault
/// drops the SYNCs, the simulator stops waiting for the master and runs on its own clock, as
/// the real arm goes on moving when the master dies. The SYNC after the last one is taken as
/// due at t_last + T; at detection the cycles due since then are run at once (the catch-up),
/// then one cycle per period T of the clock as it passes (real time). A cycle without SYNC:
/// every drive runs Cia402Drive::RunWithoutSync() (its plant follows the drive's current
/// function: the last latched torque while still Operation enabled, the quick-stop brake, or
/// nothing once disabled; the drive samples the joint for its own standstill check), the
/// observer sees the state (CycleInfo::cycles_since_sync > 0), the physics steps one period.
/// Nothing is sent for it: no TPDO and no sensor reading go out without SYNC (heartbeats, EMCY
/// and SDO answers still do, from Poll()). The first SYNC acted on ends the loss; simulated
/// time then includes the cycles run without SYNC. The catch-up is exact while no drive
/// changed its function during the N periods (its drive reactions come later than N T, e.g. a
/// heartbeat timeout longer than N T); otherwise the new function acts from the last SYNC on
/// (counted in SimBusStats::early_reactions).
///
/// Faults (SetFaults(); fault_injection.hpp, docs/simulator.md "Fault injection"): each fault
/// begins at SYNC k0 of its target's bus and ends at SYNC k1, both applied when that SYNC
/// arrives and before the devices answer it. Drive output faults drop the drive's frames at
/// its own sink (counted in SimBusStats::frames_muted); the drive itself keeps listening and
/// running. rpdo_loss drops the drive's RPDOs in Dispatch(), before the drive sees them
/// (SimBusStats::rpdos_dropped); tpdo_delay / tpdo_duplicate / tpdo_length act at the drive's
/// output gate, whose delay line counts this bus's SYNCs (ApplyFaults()); drive_reboot feeds the
/// drive an NMT reset node (its boot-up, power-on dictionary); hard_stop and jerk set an extra
/// joint torque in the SimWorld (SimWorld::SetExtraTorque, exoskeleton and arm joint of the
/// same chain position); sensor_drift and sensor_swap change the SimFtSensor (SetDrift,
/// SetWireProfile: both sensors of the pair). Bus faults put one error frame on the bus at k0
/// and one at k1 through the
/// ErrorFrameEmitter (a CanChannel does not send error frames: exo-sim uses a raw socket, tests
/// VirtualBus::InjectError); during bus_off every device of the bus is mute. Error frames the
/// bus receives are counted and never given to the devices. bus_off is the one fault that ends
/// on the clock (DURATION after its onset, of the `now_ns` given to Service()/Poll()): a master
/// whose controller is bus-off cannot send the SYNC it would otherwise wait for, as a real
/// controller restarts after its restart-ms.
///
/// Mixed HIL (SimBusParams::hardware_drives; docs/simulator.md "Mixed HIL"): a drive marked
/// hardware is not emulated (no dictionary on the bus, no frame sent for it); a real drive
/// answers for it on the same bus. SimBus reads that drive's TPDOs (0x6064 position, 0x606C
/// velocity, wherever the bus map maps them) and makes the simulated joint follow them: before
/// every physics sub-step the joint is set to the last measured position extrapolated with the
/// measured velocity from the time of the SYNC it answered, q = q_m + qd_m (t - t_m), qd = qd_m.
/// The joint is a motion source: the simulated arm and straps move with it and load it, but
/// those loads do not reach the real motor (no dynamometer), and the joint's simulated motor
/// torque stays 0.
///
/// Over-current (SimBusParams::i2t, I2tMonitor): after every drive has answered SYNC k, its
/// 0x6077 and 0x6072 feed its I²t monitor; a trip calls Cia402Drive::Fault(0x2310) (EMCY after
/// the TPDOs of SYNC k, Fault in the TPDO of SYNC k + 1) unless the drive is already faulted.
///
/// I/O (docs/simulator.md "Closed-loop throughput"): frames are taken from each channel a batch
/// at a time (ReceiveBatch) and what the devices emit is sent a batch at a time (FlushTx): on
/// SocketCAN a lock-step cycle costs one recvmmsg and one sendmmsg per bus, not a system call
/// per frame. The order of frames on each bus is the order the devices emitted them.
///
/// Configuration (the constructor) throws std::runtime_error naming the bus map entry and what
/// is wrong. Service(), Poll() and the accessors are noexcept and allocate nothing. Single
/// threaded: one thread calls Start(), Service() and Poll() with one monotonic clock [ns].

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/can_channel.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/cia402/drive.hpp"
#include "exo/sim/devices/bus_load.hpp"
#include "exo/sim/devices/fault_injection.hpp"
#include "exo/sim/devices/sim_drive_plant.hpp"
#include "exo/sim/devices/sim_ft_sensor.hpp"
#include "exo/sim/ft_sensor_model.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim::devices {

/// Constant parameters of a SimBus.
struct SimBusParams {
  /// Cycle period T [ns]: physics advanced per SYNC. Must be an integer number of the world's
  /// sub-steps (WorldParams::sub_step_s), within 1 ns.
  std::int64_t cycle_period_ns = 12'500'000;
  /// Parameters of every emulated drive (SDO timeout, quick-stop brake, ...).
  hil::cia402::DriveParams drive;
  /// Noise, bias, rate and seed of every sensor model; sensor i (bus-map order) gets seed
  /// `sensor.seed + i`. Ranges come from the bus map.
  FtSensorParams sensor;
  /// SYNC COB-ID (CiA 301 default 0x080).
  std::uint32_t sync_cob_id = 0x080;
  /// Over-current protection of every drive.
  I2tParams i2t;
  /// Every exoskeleton joint has a holding brake of its torque limit (the URDF effort), engaged
  /// while its drive does not hold it (SimDrivePlant); false: unbraked joints coast unpowered.
  bool holding_brakes = false;
  /// Master loss: cycle periods without SYNC after which the physics runs on its own clock
  /// (see the file comment); 0 = never (the physics waits for SYNC however long it takes).
  int master_loss_periods = 16;
  /// Drives played by real hardware (joint names or node ids; see the file comment).
  std::vector<std::string> hardware_drives;
};

/// What SimBus knows of a drive played by hardware (Mixed HIL, see the file comment).
struct HardwareDriveSample {
  std::uint64_t tpdos = 0;      ///< TPDOs of the drive decoded
  bool have_position = false;   ///< a position came
  double position_rad = 0.0;    ///< last 0x6064 [rad at the joint]
  double velocity_rad_s = 0.0;  ///< last 0x606C [rad/s at the joint]; 0 until one came
  double sample_time_s = 0.0;   ///< simulated time of the SYNC it answered [s]
};

/// Puts one error frame (CanFrame::error, classes can_err::k*) on bus `bus`; returns false when
/// it could not. Called from Service() (real-time path: must not block or throw).
using ErrorFrameEmitter = std::function<bool(std::size_t bus, const hil::CanFrame& frame)>;

/// One fault of SetFaults(), resolved to its device and SYNC window.
struct ScheduledFault {
  FaultSpec spec;
  FaultWindow window;
  std::size_t bus = 0;     ///< the target's bus
  std::size_t device = 0;  ///< drive, sensor or bus index, by TargetKindOf(spec.kind)
  std::size_t other = 0;   ///< the other sensor's index (sensor_swap)
  bool active = false;
  bool done = false;
  std::int64_t began_ns = 0;  ///< the service time it began at
};

/// What the observer gets at each cycle.
struct CycleInfo {
  std::uint64_t sync_count = 0;  ///< k: the SYNC that closed this cycle, 1 = the first
  double time_s = 0.0;           ///< simulated time of the state the TPDOs of SYNC k carry [s]
  /// 0: a cycle closed by SYNC k. n > 0: the n-th cycle run without SYNC since SYNC k (master
  /// loss, see the file comment); time_s is then that cycle's time.
  std::uint64_t cycles_since_sync = 0;
};

/// Sees the simulator's state once per cycle, after SYNC k arrived on every bus and before the
/// physics steps (the ground-truth writer). Real-time path: noexcept.
class CycleObserver {
 public:
  CycleObserver() = default;
  CycleObserver(const CycleObserver&) = delete;
  CycleObserver& operator=(const CycleObserver&) = delete;
  virtual ~CycleObserver() = default;
  virtual void OnCycle(const CycleInfo& info) noexcept = 0;
};

/// Counters of a SimBus (monotonic).
struct SimBusStats {
  std::uint64_t cycles = 0;               ///< physics cycles done (= SYNC count of every bus)
  std::uint64_t held_syncs = 0;           ///< SYNCs that waited for the other buses
  std::uint64_t frames_received = 0;      ///< frames taken from the channels
  std::uint64_t tx_failed = 0;            ///< frames a channel refused
  std::uint64_t sub_steps = 0;            ///< physics sub-steps done
  std::uint64_t faults_begun = 0;         ///< injected faults that began
  std::uint64_t faults_ended = 0;         ///< injected faults that ended
  std::uint64_t frames_muted = 0;         ///< device frames dropped by an injected fault
  std::uint64_t error_frames_rx = 0;      ///< error frames received (not given to devices)
  std::uint64_t error_frames_failed = 0;  ///< error frames the emitter could not send
  std::uint64_t overcurrent_faults = 0;   ///< I²t trips (EMCY 0x2310)
  std::uint64_t master_losses = 0;        ///< times the SYNC was lost (master loss began)
  std::uint64_t cycles_without_sync = 0;  ///< cycles run on the simulator's own clock
  std::uint64_t early_reactions = 0;      ///< master losses with a drive reaction in the window
  std::uint64_t syncs_dropped = 0;        ///< SYNCs a sync_loss fault kept from the devices
  std::uint64_t rpdos_dropped = 0;        ///< RPDOs rpdo_loss kept from their drive
  std::uint64_t drive_reboots = 0;        ///< drive_reboot resets
};

/// See the file comment. Not copyable or movable (devices hold references into it).
class SimBus {
 public:
  /// @param map       the bus map; `channels[i]` is the channel of `map.buses[i]`
  /// @param eds_dir   folder the map's relative `eds` paths are relative to
  /// @param world     the physics; must outlive the bus
  /// @param channels  one open channel per bus of the map, in map order (owned from now on)
  /// @param params    see SimBusParams
  /// @throws std::runtime_error naming the drive, sensor or bus at fault
  SimBus(const hil::BusMap& map, const std::filesystem::path& eds_dir, SimWorld& world,
         std::vector<std::unique_ptr<hil::CanChannel>> channels, const SimBusParams& params);
  ~SimBus();
  SimBus(const SimBus&) = delete;
  SimBus& operator=(const SimBus&) = delete;
  SimBus(SimBus&&) = delete;
  SimBus& operator=(SimBus&&) = delete;

  /// Sets the cycle observer (null: none); it must outlive its use.
  void SetObserver(CycleObserver* observer) noexcept { observer_ = observer; }

  /// Records every frame taken from the channels (the devices' own too, when the channels were
  /// opened to receive their own frames) into `log` (null: none); it must outlive its use.
  void SetBusLog(hil::CandumpRecorder* log) noexcept { bus_log_ = log; }

  /// Sets the emitter of bus faults' error frames (see the file comment).
  void SetErrorFrameEmitter(ErrorFrameEmitter emitter) { emitter_ = std::move(emitter); }
  /// Schedules `faults` (replacing any before). Targets: a drive by joint name or node id, a
  /// sensor by name, a bus by bus-map name or channel name.
  /// @throws std::invalid_argument naming the fault: unknown target, a bus fault without an
  ///         emitter
  void SetFaults(const std::vector<FaultSpec>& faults);
  [[nodiscard]] const std::vector<ScheduledFault>& faults() const noexcept { return faults_; }
  /// The output gate of drive i (its TPDO fault counters).
  [[nodiscard]] const DriveOutputGate& gate(std::size_t i) const noexcept {
    return *drives_[i].gate;
  }
  /// The I²t monitor of drive i.
  [[nodiscard]] const I2tMonitor& i2t(std::size_t i) const noexcept { return drives_[i].i2t; }

  /// Power-on of every device: drive boot-ups, sensors sample the initial state.
  void Start(std::int64_t now_ns) noexcept;
  /// Takes every frame waiting on every channel (except buses held at the SYNC barrier) and
  /// acts on it; steps the physics when a cycle completes (see the file comment); then Poll().
  void Service(std::int64_t now_ns) noexcept;
  /// Device timers (heartbeats, SDO and RPDO timeouts, fault reactions); then FlushTx().
  void Poll(std::int64_t now_ns) noexcept;
  /// At exit: takes what is still queued on every channel into the bus log (the devices' last
  /// frames come back from the kernel after the last Service()), acting on none of it.
  void DrainToLog() noexcept;
  /// Sends what the devices emitted, one batch per bus (CanChannel::SendBatch). Start(),
  /// Poll() (so Service()) and every cycle, before its physics, call it.
  void FlushTx() noexcept;
  [[nodiscard]] std::size_t num_buses() const noexcept { return buses_.size(); }
  [[nodiscard]] const std::string& bus_name(std::size_t bus) const noexcept;
  [[nodiscard]] std::uint32_t bitrate(std::size_t bus) const noexcept;
  [[nodiscard]] hil::CanChannel& channel(std::size_t bus) noexcept;
  [[nodiscard]] BusLoadMeter& load(std::size_t bus) noexcept;
  /// SYNCs acted on by bus `bus`.
  [[nodiscard]] std::uint64_t syncs(std::size_t bus) const noexcept;
  /// True while bus `bus` waits at the SYNC barrier with a SYNC queued.
  [[nodiscard]] bool Held(std::size_t bus) const noexcept;
  /// True while the SYNC is lost and the physics runs on its own clock (see the file comment).
  [[nodiscard]] bool SyncLost() const noexcept { return sync_lost_; }
  /// Cycles run without SYNC since the last SYNC (0 while SYNCs come).
  [[nodiscard]] std::uint64_t cycles_since_sync() const noexcept { return cycles_since_sync_; }

  [[nodiscard]] std::size_t num_drives() const noexcept { return drives_.size(); }
  [[nodiscard]] hil::cia402::Cia402Drive& drive(std::size_t i) noexcept {
    return *drives_[i].drive;
  }
  [[nodiscard]] const hil::cia402::Cia402Drive& drive(std::size_t i) const noexcept {
    return *drives_[i].drive;
  }
  [[nodiscard]] const SimDrivePlant& plant(std::size_t i) const noexcept {
    return *drives_[i].plant;
  }
  [[nodiscard]] const hil::DriveEntry& drive_entry(std::size_t i) const noexcept {
    return drives_[i].entry;
  }
  /// True when drive i is played by hardware (not emulated; see the file comment).
  [[nodiscard]] bool IsHardware(std::size_t i) const noexcept { return drives_[i].hardware; }
  /// What came from hardware drive i (nothing for an emulated one).
  [[nodiscard]] const HardwareDriveSample& hardware_sample(std::size_t i) const noexcept {
    return drives_[i].sample;
  }
  /// The cycle period the master wrote to drive i's 0x60C2 (value x 10^index s) [ns]; 0 when it
  /// cannot be represented.
  [[nodiscard]] std::int64_t DrivePeriodNs(std::size_t i) const noexcept;

  [[nodiscard]] std::size_t num_sensors() const noexcept { return sensors_.size(); }
  [[nodiscard]] const SimFtSensor& sensor(std::size_t i) const noexcept {
    return *sensors_[i].sensor;
  }
  [[nodiscard]] SimFtSensor& sensor(std::size_t i) noexcept { return *sensors_[i].sensor; }

  [[nodiscard]] const SimWorld& world() const noexcept { return *world_; }
  [[nodiscard]] const SimBusParams& params() const noexcept { return params_; }
  [[nodiscard]] int sub_steps_per_cycle() const noexcept { return sub_steps_per_cycle_; }
  [[nodiscard]] const SimBusStats& stats() const noexcept { return stats_; }

 private:
  struct Bus;
  struct DriveSlot {
    explicit DriveSlot(const I2tParams& p) : i2t(p) {}
    hil::DriveEntry entry;
    std::size_t bus = 0;
    std::unique_ptr<DriveOutputGate> gate;
    std::unique_ptr<SimDrivePlant> plant;
    std::unique_ptr<hil::cia402::Cia402Drive> drive;
    I2tMonitor i2t;
    hil::canopen::EntryRef<std::int16_t> torque_actual;
    hil::canopen::EntryRef<std::uint16_t> max_torque;
    // Mixed HIL: played by hardware; where its TPDOs carry position and velocity.
    bool hardware = false;
    int joint = -1;  // SimWorld exoskeleton joint
    struct Mapped {
      std::uint32_t cob_id = 0;  // 0: not mapped
      std::size_t byte = 0;      // byte offset of the 32-bit value
    };
    Mapped position;
    Mapped velocity;
    HardwareDriveSample sample;
    int rpdo_loss = 0;  // rpdo_loss faults active (nested)
  };
  struct SensorSlot {
    std::size_t bus = 0;
    int strap = -1;       // SimWorld strap index, -1: none (no arm)
    int frame_link = -1;  // Bullet link of ft_<name>
    std::unique_ptr<SimFtSensor> sensor;
  };

  void Dispatch(std::size_t bus, const hil::CanFrame& frame, std::int64_t now_ns) noexcept;
  void OnSync(std::size_t bus, const hil::CanFrame& frame, std::int64_t now_ns) noexcept;
  void TryAdvance(std::int64_t now_ns) noexcept;
  void StepPhysics() noexcept;
  void UpdateSensors() noexcept;
  void UpdatePowerStages() noexcept;
  /// Whether a received frame shows the master is there (see the file comment, Master loss).
  [[nodiscard]] bool FromTheMaster(const hil::CanFrame& f) const noexcept;
  void ApplyFaults(std::size_t bus, std::uint64_t sync, std::int64_t now_ns) noexcept;
  void BeginFault(ScheduledFault& f, bool begin) noexcept;
  void CheckOverCurrent(std::size_t bus) noexcept;
  void SuperviseSync(std::int64_t now_ns) noexcept;
  void ReadHardwareDrive(DriveSlot& d, const hil::CanFrame& frame, double sync_time_s) noexcept;
  void PrescribeHardwareJoints() noexcept;
  void RunCycleWithoutSync(std::int64_t now_ns) noexcept;
  [[nodiscard]] bool DropSync(std::size_t bus) noexcept;

  SimBusParams params_;
  SimWorld* world_;
  std::vector<std::unique_ptr<Bus>> buses_;
  std::vector<DriveSlot> drives_;
  std::vector<SensorSlot> sensors_;
  CycleObserver* observer_ = nullptr;
  hil::CandumpRecorder* bus_log_ = nullptr;
  ErrorFrameEmitter emitter_;
  std::vector<ScheduledFault> faults_;
  int sub_steps_per_cycle_ = 1;
  SimBusStats stats_;
  // Master loss (see the file comment).
  std::int64_t last_cycle_ns_ = -1;  // clock time of the last cycle closed by SYNC; -1: none yet
  std::int64_t last_master_frame_ns_ = -1;  // clock time of the last FromTheMaster() frame
  bool sync_dropped_ = false;               // the last SYNC was dropped by a sync_loss fault
  bool sync_lost_ = false;
  std::int64_t next_free_cycle_ns_ = 0;  // when the next cycle without SYNC is due
  std::uint64_t cycles_since_sync_ = 0;
  std::vector<hil::cia402::DriveFunction> function_at_sync_;  // per drive, at the last SYNC
};

}  // namespace exo::sim::devices
