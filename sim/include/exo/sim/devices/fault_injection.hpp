#pragma once
/// @file
/// Faults on demand (the design brief's Safety: "exo-sim injects each of these faults on demand
/// and the tests prove the reaction from the CAN log"), and the drive's own over-current
/// protection (I²t).
///
/// A fault is written `KIND[=CODE]:TARGET@START[+DURATION]` (exo-sim `--fault`, repeatable, and
/// the `faults:` list of config/sim.yaml; docs/simulator.md "Fault injection"):
///  - KIND: a drive fault `emcy` (CODE: the EMCY error code, hex or decimal, default 0x1000),
///    `drive_silent`, `no_tpdo`, `no_heartbeat`, `rpdo_loss`, `tpdo_delay[=CYCLES]` (1..16,
///    default 1), `tpdo_duplicate`, `tpdo_length=N` (DLC 0..8), `drive_reboot` (an event: no
///    DURATION), `hard_stop=NM` (a constant torque [N m] on the exoskeleton joint, + towards
///    its upper limit, |NM| in (0, 200]), `jerk=NM` (the person's rectangular torque pulse [N m]
///    at the arm joint that drives the drive's joint, |NM| in (0, 100], DURATION default 0.1 s);
///    a sensor fault `sensor_silent`, `sensor_stuck`, `sensor_saturated`, `sensor_garbage`,
///    `sensor_drift=N_PER_S` (the force axes' bias grows by N_PER_S N per simulated second,
///    |N_PER_S| in (0, 1000]), `sensor_swap=OTHER` (the sensor and the sensor OTHER answer
///    with each other's CAN ids: a swapped cable pair); a bus fault `bus_warning`,
///    `bus_passive`, `bus_off`, `sync_loss`.
///  - TARGET: a drive by joint name (`EL2`) or node id (`6`), a sensor by name (`UA`), a bus
///    by its bus-map name (`vcan0`).
///  - START, DURATION: simulated seconds (SYNC count x cycle period, never the wall clock, so a
///    lock-step run with faults stays deterministic). The fault begins at the first SYNC whose
///    TPDOs sample a time at or after START, i.e. SYNC k0 = round(START / T) + 1 of the
///    target's bus, before the devices answer that SYNC; it ends at SYNC k0 + max(1,
///    round(DURATION / T)); without DURATION it lasts to the end of the run.
///
/// Parsing throws std::invalid_argument naming the spelling and what was expected. Everything
/// that runs per SYNC (I2tMonitor, the sinks) is noexcept and allocation-free.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "exo/hil/can_frame.hpp"
#include "exo/hil/canopen/frame_sink.hpp"

namespace exo::sim::devices {

/// What is injected.
enum class FaultKind : std::uint8_t {
  kDriveEmcy,         ///< Cia402Drive::Fault(code): EMCY + Fault; reset refused while active
  kDriveSilent,       ///< the drive sends nothing (TPDO, heartbeat, EMCY, SDO); still listens
  kDriveNoTpdo,       ///< the drive's TPDOs (0x180..0x4FF + node) are not sent
  kDriveNoHeartbeat,  ///< the drive's heartbeat / boot-up (0x700 + node) is not sent
  kSensorSilent,      ///< the sensor sends no response frames
  kSensorStuck,       ///< the sensor repeats the frames of its last reading, byte for byte
  kSensorSaturated,   ///< every axis at its range limit, overload flags 0x3F
  kSensorGarbage,     ///< implausible values: every axis beyond its range, flags clear
  kBusWarning,        ///< error frame: controller error warning (then error active)
  kBusPassive,        ///< error frame: controller error passive (then error active)
  kBusOff,            ///< error frame: bus-off; the bus's devices are mute; then restarted
  kRpdoLoss,          ///< exo-sim drops every RPDO (0x200..0x57F + node) before the drive
  kTpdoDelay,         ///< the drive's TPDOs of SYNC k go out after SYNC k + CYCLES
  kTpdoDuplicate,     ///< every TPDO of the drive is sent twice, back to back
  kTpdoLength,        ///< the drive's TPDOs go out with DLC N (zero-padded or cut)
  kDriveReboot,       ///< the drive resets (NMT reset node): boot-up, power-on dictionary
  kHardStop,          ///< a constant external torque on the exoskeleton joint
  kJerk,              ///< the person's torque pulse at the arm joint of the drive's joint
  kSensorDrift,       ///< the force axes' bias grows linearly in simulated time
  kSensorSwap,        ///< the sensor and OTHER answer with each other's CAN ids
  /// The bus's devices get no SYNC (the master stops sending it, the rest of its traffic
  /// goes on): no RPDO is latched, no TPDO sent; after SimBusParams::master_loss_periods the
  /// physics runs on its own clock (sim_bus.hpp "Master loss"). START and DURATION count the
  /// SYNCs on the wire, dropped ones included.
  kSyncLoss,
};

/// The kind of device a fault kind applies to.
enum class FaultTargetKind : std::uint8_t { kDrive, kSensor, kBus };

/// `emcy`, `drive_silent`, ... (the spelling of the syntax).
std::string_view ToString(FaultKind kind) noexcept;
FaultTargetKind TargetKindOf(FaultKind kind) noexcept;

/// One parsed fault.
struct FaultSpec {
  FaultKind kind = FaultKind::kDriveEmcy;
  std::string target;           ///< joint name or node id, sensor name or bus name
  double start_s = 0.0;         ///< simulated time [s], >= 0
  double duration_s = -1.0;     ///< [s]; < 0: to the end of the run
  std::uint16_t code = 0x1000;  ///< EMCY error code (kDriveEmcy)
  /// The kind's number: CYCLES (kTpdoDelay), DLC (kTpdoLength), N m (kHardStop, kJerk),
  /// N/s (kSensorDrift); 0 for the others.
  double value = 0.0;
  std::string other;  ///< the other sensor's name (kSensorSwap)
  std::string text;   ///< the spelling it was parsed from
};

/// DURATION of a `jerk` written without one [s] (8 cycles at 12.5 ms).
inline constexpr double kJerkDefaultDurationS = 0.1;

/// The syntax, for --help and error messages.
inline constexpr std::string_view kFaultSyntax = "KIND[=CODE]:TARGET@START[+DURATION]";

/// Parses one fault spelling (see the file comment). @throws std::invalid_argument
FaultSpec ParseFaultSpec(std::string_view text);

/// The first SYNC of a fault and the SYNC it ends at (exclusive; UINT64_MAX = never) for cycle
/// period `period_s` (see the file comment).
struct FaultWindow {
  std::uint64_t first_sync = 1;
  std::uint64_t end_sync = UINT64_MAX;
};
FaultWindow WindowOf(const FaultSpec& spec, double period_s) noexcept;

/// Over-current protection of an emulated drive (the drive's own limits; docs/simulator.md
/// "Drive over-current"). The current is taken proportional to torque, so the ratio of motor
/// current to rated current is r = |0x6077| / 1000 (torque actual in per mille of 0x6076, the
/// torque the motor produced during the last cycle). A thermal (I²t) load integrates
///     x <- max(0, x + (r² - c²) T)
/// every SYNC (T the cycle period, c the continuous ratio the drive carries indefinitely) and the
/// drive faults when x reaches the limit
///     X = (m² - c²) t_peak,   m = 0x6072 / 1000 (max torque, read at every SYNC),
/// i.e. exactly after t_peak at the drive's maximum torque 0x6072, after
/// (m² - c²) t_peak / (r² - c²) at a constant r in (c, m], never at or below c (and never when
/// m <= c: such a drive cannot be overloaded). The fault is EMCY 0x2310 (CiA 402 / IEC
/// 61800-7-201 "continuous over-current", error register 0x03: generic + current) and Fault.
struct I2tParams {
  double continuous_ratio = 1.0;  ///< c: continuous current / rated current, > 0
  double peak_time_s = 1.0;       ///< t_peak [s] at m; 0 = protection off
};

/// The I²t integrator of one drive. noexcept, allocation-free.
class I2tMonitor {
 public:
  explicit I2tMonitor(const I2tParams& params) noexcept : params_(params) {}
  /// One cycle: `torque_per_mille` = 0x6077, `max_torque_per_mille` = 0x6072, `period_s` = T.
  /// @returns true at the cycle the load reaches the limit (once per crossing).
  bool Update(int torque_per_mille, int max_torque_per_mille, double period_s) noexcept;
  /// x / X in [0, 1] (0 when the protection cannot trip).
  [[nodiscard]] double load() const noexcept { return load_; }
  [[nodiscard]] double integral() const noexcept { return x_; }
  [[nodiscard]] const I2tParams& params() const noexcept { return params_; }
  void Reset() noexcept {
    x_ = 0.0;
    load_ = 0.0;
    tripped_ = false;
  }

 private:
  I2tParams params_;
  double x_ = 0.0;
  double load_ = 0.0;
  bool tripped_ = false;
};

/// True for an RPDO of node `node` (11-bit COB-IDs 0x200..0x57F, the predefined connection set
/// of RPDO1..4).
[[nodiscard]] constexpr bool IsRpdoOf(const hil::CanFrame& frame, std::uint8_t node) noexcept {
  return !frame.extended && !frame.error && !frame.remote && (frame.id & 0x7FU) == node &&
         frame.id >= 0x200U && frame.id < 0x580U;
}

/// The output of one emulated drive: forwards to the bus's sink unless an injected fault drops
/// or changes the frame. `silent` drops everything, `no_tpdo` the TPDOs (11-bit COB-IDs
/// 0x180..0x4FF of the node), `no_heartbeat` the heartbeat / boot-up (0x700 + node) (dropped
/// frames counted in `muted`). On the TPDOs: `tpdo_duplicate` sends each twice (counted in
/// `duplicated`), `tpdo_length` >= 0 sends each with that DLC, the bytes beyond the original
/// length zero (`resized`), `tpdo_delay` > 0 holds each until the gate's SYNC count reaches the
/// count it was sent at + tpdo_delay (OnSync(), before the drive answers that SYNC; `delayed`);
/// frames held when the delay ends go out at the next OnSync(). The on/off flags are counts, so
/// overlapping faults of one kind nest. noexcept, allocation-free: the delay line is a fixed
/// ring of kDelayCapacity frames (a frame that does not fit is sent at once, counted in
/// `delay_overflow`).
class DriveOutputGate final : public hil::canopen::FrameSink {
 public:
  /// Largest tpdo_delay [SYNCs] (ParseFaultSpec checks CYCLES against it).
  static constexpr int kMaxDelayCycles = 16;
  /// Frames the delay line holds: four TPDOs per SYNC.
  static constexpr std::size_t kDelayCapacity = std::size_t{4} * (kMaxDelayCycles + 1);

  DriveOutputGate(hil::canopen::FrameSink& bus, std::uint8_t node) noexcept
      : bus_(bus), node_(node) {}
  hil::SendStatus Send(const hil::CanFrame& frame) noexcept override {
    const bool own = !frame.extended && (frame.id & 0x7FU) == node_;
    const bool tpdo = own && frame.id >= 0x180U && frame.id < 0x500U;
    const bool heartbeat = own && (frame.id & ~0x7FU) == 0x700U;
    if (silent > 0 || (tpdo && no_tpdo > 0) || (heartbeat && no_heartbeat > 0)) {
      ++muted;
      return hil::SendStatus::kOk;  // lost on the wire: the drive cannot tell
    }
    if (!tpdo) return bus_.Send(frame);
    hil::CanFrame f = frame;
    if (tpdo_length >= 0) {
      const auto n = static_cast<std::uint8_t>(tpdo_length);
      for (std::size_t i = n; i < f.len; ++i) f.data[i] = 0;  // zero past len (CanFrame)
      f.len = n;
      ++resized;
    }
    if (tpdo_delay > 0 && held_ < kDelayCapacity) {
      line_[(head_ + held_) % kDelayCapacity] = {f, sync_ + static_cast<std::uint64_t>(tpdo_delay)};
      ++held_;
      ++delayed;
      if (tpdo_duplicate > 0 && held_ < kDelayCapacity) {
        line_[(head_ + held_) % kDelayCapacity] = line_[(head_ + held_ - 1) % kDelayCapacity];
        ++held_;
        ++duplicated;
      }
      return hil::SendStatus::kOk;
    }
    if (tpdo_delay > 0) ++delay_overflow;
    const hil::SendStatus s = bus_.Send(f);
    if (tpdo_duplicate > 0) {
      ++duplicated;
      (void)bus_.Send(f);
    }
    return s;
  }
  /// SYNC `sync` of the drive's bus arrived (before the drive answers it): releases the held
  /// frames that are due (all of them once tpdo_delay is 0).
  void OnSync(std::uint64_t sync) noexcept {
    sync_ = sync;
    while (held_ > 0 && (tpdo_delay <= 0 || line_[head_].due <= sync)) {
      (void)bus_.Send(line_[head_].frame);
      head_ = (head_ + 1) % kDelayCapacity;
      --held_;
    }
  }
  int silent = 0;
  int no_tpdo = 0;
  int no_heartbeat = 0;
  int tpdo_duplicate = 0;
  int tpdo_delay = 0;    ///< [SYNCs], 0 = none
  int tpdo_length = -1;  ///< DLC, -1 = unchanged
  std::uint64_t muted = 0;
  std::uint64_t delayed = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t resized = 0;
  std::uint64_t delay_overflow = 0;
  [[nodiscard]] std::size_t held() const noexcept { return held_; }

 private:
  struct Held {
    hil::CanFrame frame;
    std::uint64_t due = 0;
  };
  hil::canopen::FrameSink& bus_;
  std::uint8_t node_;
  std::array<Held, kDelayCapacity> line_{};
  std::size_t head_ = 0;
  std::size_t held_ = 0;
  std::uint64_t sync_ = 0;
};

/// EMCY code of the I²t over-current fault.
inline constexpr std::uint16_t kOverCurrentCode = 0x2310;

}  // namespace exo::sim::devices
