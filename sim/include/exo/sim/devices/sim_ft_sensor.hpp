#pragma once
/// @file
/// One emulated force/torque sensor on the bus: a sim::FtSensorModel (noise, bias, range,
/// quantisation, sample-and-hold) whose held sample goes out through the sensor's CAN profile
/// (hil::rft::FtSensorProfile; the bus map's `profile`, Robotous RFT by default).
///
/// Protocol behaviour (Robotous RFT, docs/protocol.md section 9): a start command (0x0B on the
/// command id) switches continuous output on, a stop command (0x0C) off; anything else on the
/// command id is malformed (counted, ignored). An identity read (RFT 0x02, read serial number)
/// is answered at once with the bus map's `serial` (SensorEntry::serial; "SIM-" + the name
/// when the map has none), on the ids the sensor answers on (the wire profile: a swapped cable
/// answers on the other sensor's ids with its own serial number), not while silent. While
/// output is on, every SYNC of the sensor's
/// bus sends the sample held at that SYNC as the profile's response frames (two for RFT, first
/// response id 1 then 2). Output is off at power-on. The sample's overload mask (the axes the
/// model clipped to the range) goes out as the profile's overload indication (RFT: byte 13,
/// bit i = axis i), as a real sensor at its range reports overload: a true Fx of 80 N on a
/// 50 N sensor reads 50.00 N with bit 0 set (`0F1#0B09C40000000000`, `0F2#0000000000010000`).
///
/// Time: Update() is called by the simulator after every physics sub-step with the true wrench
/// in the sensor frame; the model samples at its own rate (sample-and-hold) and OnSync() sends
/// what it holds. HandleFrame(), Update() and OnSync() are noexcept and allocation-free.
///
/// Injected faults (SetFault(); fault_injection.hpp), applied at OnSync() while output is on:
///  - kSilent: nothing is sent;
///  - kStuck: the frames of the last reading sent before the fault began are sent again, byte
///    for byte (the reading held at the onset when none was sent yet);
///  - kSaturated: every axis reads its range limit (the sign of the true value, + for 0) with
///    all six overload flags set, as a sensor driven far beyond its range reports;
///  - kGarbage: implausible values: every axis a pseudo-random value beyond its range (and
///    within int16) with the overload flags clear, new values every SYNC (a seeded generator,
///    so lock-step runs stay deterministic); byte 0 stays the answered command 0x0B.
/// And two that change the sensor itself, not one reading:
///  - SetDrift(rate, t0): the force axes' bias drifts, Fx, Fy and Fz each read
///    rate x (t - t0) N more at simulated time t (torques unchanged), added to the true wrench
///    before the model's noise, range clip and quantisation, so a drifting sensor reaches its
///    range and flags overload as the electronics would; rate 0: no drift.
///  - SetWireProfile(p): the sensor answers with profile p's CAN ids (its responses go out on
///    p's response ids, it takes p's commands): a swapped cable or a sensor configured with
///    another's ids; null: its own.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/rft/ft_sensor_profile.hpp"
#include "exo/sim/ft_sensor_model.hpp"

namespace exo::sim::devices {

/// Counters of a SimFtSensor (monotonic).
struct FtDeviceStats {
  std::uint64_t start_commands = 0;  ///< start commands received
  std::uint64_t stop_commands = 0;   ///< stop commands received
  std::uint64_t identity_reads = 0;  ///< identity reads (serial number) answered
  std::uint64_t malformed = 0;       ///< frames on the command id that are no command
  std::uint64_t readings_sent = 0;   ///< readings put on the bus (all their frames accepted)
  std::uint64_t tx_failed = 0;       ///< response frames the sink refused
  std::uint64_t overloads = 0;       ///< readings sent with an overload bit set
  std::uint64_t faulted = 0;         ///< SYNCs answered under an injected fault (or not at all)
};

/// An injected sensor fault (see the file comment).
enum class SensorFault : std::uint8_t { kNone, kSilent, kStuck, kSaturated, kGarbage };

/// See the file comment. Not copyable.
class SimFtSensor {
 public:
  /// @param entry  the bus map's sensor (name, profile, ids, ranges)
  /// @param model  noise, bias, rate, seed of the physics-side model; its ranges are replaced
  ///               by the bus map's (the sensor's range is a property of the device)
  /// @param sink   where the response frames go; must outlive the sensor
  /// @throws std::runtime_error naming the sensor for an unknown profile or bad parameters
  SimFtSensor(const hil::SensorEntry& entry, FtSensorParams model, hil::canopen::FrameSink& sink);
  ~SimFtSensor();
  SimFtSensor(const SimFtSensor&) = delete;
  SimFtSensor& operator=(const SimFtSensor&) = delete;

  /// Acts on one received frame. @returns true when it was on this sensor's command id.
  bool HandleFrame(const hil::CanFrame& frame) noexcept;
  /// After a physics sub-step: the true wrench in the sensor frame at simulated time `time_s`.
  void Update(double time_s, const Wrench& true_wrench) noexcept;
  /// At a SYNC of the sensor's bus: sends the held sample when output is on.
  void OnSync() noexcept;
  /// Power-on state again (output off).
  void Reset() noexcept { streaming_ = false; }
  /// Injects `fault` from the next OnSync() on (kNone: healthy again).
  void SetFault(SensorFault fault) noexcept;
  [[nodiscard]] SensorFault fault() const noexcept { return fault_; }
  /// Force-bias drift of `rate_n_per_s` [N/s] from simulated time `t0_s` (see the file comment).
  void SetDrift(double rate_n_per_s, double t0_s) noexcept {
    drift_rate_ = rate_n_per_s;
    drift_t0_ = t0_s;
  }
  /// The drift now added to each force axis [N].
  [[nodiscard]] double drift_n() const noexcept { return drift_n_; }
  /// Answer with `wire`'s CAN ids (null: the sensor's own); `wire` must outlive its use.
  void SetWireProfile(const hil::rft::FtSensorProfile* wire) noexcept {
    wire_ = wire != nullptr ? wire : profile_.get();
  }

  [[nodiscard]] bool streaming() const noexcept { return streaming_; }
  [[nodiscard]] const hil::SensorEntry& entry() const noexcept { return entry_; }
  [[nodiscard]] const FtSensorModel& model() const noexcept { return model_; }
  /// The sensor model, to restore a saved simulator state (FtSensorModel::SetState).
  [[nodiscard]] FtSensorModel& model() noexcept { return model_; }
  [[nodiscard]] const hil::rft::FtSensorProfile& profile() const noexcept { return *profile_; }
  /// The true wrench of the last Update() (sensor frame) [N, N m].
  [[nodiscard]] const Wrench& true_wrench() const noexcept { return true_wrench_; }
  [[nodiscard]] const FtDeviceStats& stats() const noexcept { return stats_; }

 private:
  hil::SensorEntry entry_;
  std::string serial_;  ///< the identity answer
  std::unique_ptr<hil::rft::FtSensorProfile> profile_;
  FtSensorModel model_;
  hil::canopen::FrameSink* sink_;
  Wrench true_wrench_{};
  bool streaming_ = false;
  SensorFault fault_ = SensorFault::kNone;
  std::array<hil::CanFrame, hil::rft::kMaxResponseFrames> last_{};  // last reading sent
  std::size_t last_frames_ = 0;
  std::uint64_t garbage_state_ = 0;                             // splitmix64 state of kGarbage
  std::unique_ptr<hil::rft::FtSensorProfile> garbage_encoder_;  // RFT with the wire's full scale
  const hil::rft::FtSensorProfile* wire_ =
      nullptr;               // the ids on the wire (profile_ unless swapped)
  double drift_rate_ = 0.0;  // [N/s]
  double drift_t0_ = 0.0;    // [s]
  double drift_n_ = 0.0;     // the drift of the last Update() [N]
  FtDeviceStats stats_;
};

}  // namespace exo::sim::devices
