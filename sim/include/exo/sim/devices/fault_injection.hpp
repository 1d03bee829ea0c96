#pragma once
/// @file
/// Faults on demand (the design brief's Safety: "exo-sim injects each of these faults on demand
/// and the tests prove the reaction from the CAN log"), and the drive's own over-current
/// protection (I²t).
///
/// A fault is written `KIND[=CODE]:TARGET@START[+DURATION]` (exo-sim `--fault`, repeatable, and
/// the `faults:` list of config/sim.yaml; docs/simulator.md "Fault injection"):
///  - KIND: a drive fault `emcy` (CODE: the EMCY error code, hex or decimal, default 0x1000),
///    `drive_silent`, `no_tpdo`, `no_heartbeat`; a sensor fault `sensor_silent`,
///    `sensor_stuck`, `sensor_saturated`, `sensor_garbage`; a bus fault `bus_warning`,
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
  std::string text;             ///< the spelling it was parsed from
};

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

/// The output of one emulated drive: forwards to the bus's sink unless an injected fault drops
/// the frame (counted in `muted`). `silent` drops everything, `no_tpdo` the TPDOs (11-bit
/// COB-IDs 0x180..0x4FF of the node), `no_heartbeat` the heartbeat / boot-up (0x700 + node).
/// The flags are counts, so overlapping faults of one kind nest.
class DriveOutputGate final : public hil::canopen::FrameSink {
 public:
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
    return bus_.Send(frame);
  }
  int silent = 0;
  int no_tpdo = 0;
  int no_heartbeat = 0;
  std::uint64_t muted = 0;

 private:
  hil::canopen::FrameSink& bus_;
  std::uint8_t node_;
};

/// EMCY code of the I²t over-current fault.
inline constexpr std::uint16_t kOverCurrentCode = 0x2310;

}  // namespace exo::sim::devices
