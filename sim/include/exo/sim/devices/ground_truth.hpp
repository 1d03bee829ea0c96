#pragma once
/// @file
/// The simulator's ground truth: what only a simulator knows, one row per
/// cycle (SYNC count k), so that a run can be scored without trusting the controller.
///
/// File format (docs/simulator.md, "Ground truth"): text, '#' comment lines first (format
/// version, scenario, subject, seed, cycle period, sub-step), then one header line of
/// comma-separated column names, then one comma-separated row per cycle. Numbers are printed
/// with 9 significant digits ("%.9g"), "nan" where a value does not exist (the hand reference
/// of a joint task). Without an arm (human.enabled: false) the arm_, ref_, strap_ and effort
/// columns (and the hand_p_ and act_ columns) are left out. Row k holds the state at the instant
/// the TPDOs of SYNC k sampled: simulated time (k - 1) T; after a master loss (sim_bus.hpp)
/// the rows of the cycles run without SYNC follow, with the same k and cycles_since_sync
/// 1, 2, ... Columns (GroundTruthColumns()):
///
///   sync, cycles_since_sync, t_s, task_t_s,
///   exo_q_<J>, exo_qd_<J>          exoskeleton joints J (SC1..WR3) [rad, rad/s], true (not
///                                  quantised)
///   exo_tau_<J>                    motor torque applied for the coming cycle [N m, joint side],
///                                  after the physical torque limit
///   exo_fric_<J>                   dry friction torque of the last sub-step [N m]
///   arm_q_<j>, arm_qd_<j>          human joints j (sc_elevation..wrist_deviation) [rad, rad/s]
///   arm_tau_<j>                    human joint torque of the last sub-step [N m]
///   ref_q_<j>, ref_qd_<j>          the task reference at t_s (hold / lead-in / task) [rad,
///                                  rad/s]
///   ref_p_x, ref_p_y, ref_p_z      hand reference (hand tasks) [m, arm base frame]
///   strap_<S>_fx..fz, _tx..tz      strap S (UA, FA, HA) wrench on the cuff, world axes, about
///                                  the cuff frame origin [N, N m]
///   strap_<S>_dx..dz               strap displacement d in its attachment frame [m]
///   ft_<S>_fx..fz, _tx..tz         true wrench in sensor S's frame, before noise, bias,
///                                  saturation and quantisation [N, N m]
///   effort_sq                      human effort so far: integral of sum tau^2 [N^2 m^2 s]
///   hand_p_x, hand_p_y, hand_p_z   the hand point (frame hand_end, the point hand tasks
///                                  track) at arm_q_*, by the arm model's forward kinematics
///                                  [m, arm base frame, as ref_p_*]
///   act_bb, act_ad                 biceps brachii / anterior deltoid activation from the
///                                  elbow / shoulder flexion torque arm_tau_* [% MVC]
///                                  (human::MuscleActivationModel, the subject's strength)
///
/// Writing: OnCycle() formats into a fixed buffer (no allocation) and writes to a stdio stream
/// with a 1 MiB buffer; Flush() (and the destructor) flush it. Write errors are counted.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "exo/model/model.hpp"
#include "exo/sim/devices/human_driver.hpp"
#include "exo/sim/devices/sim_bus.hpp"
#include "exo/sim/human/muscle_activation.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim::devices {

/// Column names of the ground-truth file for this world and bus (see the file comment).
std::vector<std::string> GroundTruthColumns(const SimWorld& world, const SimBus& bus,
                                            const HumanArmDriver* human);

/// See the file comment. Not copyable.
class GroundTruthWriter final : public CycleObserver {
 public:
  /// Opens (truncates) `path` and writes the comment lines (`header`: one line each, without
  /// the '#') and the column names. `human` may be null (no arm). World, bus and human must
  /// outlive the writer. @throws std::runtime_error naming the file when it cannot be opened.
  GroundTruthWriter(const std::filesystem::path& path, const SimWorld& world, const SimBus& bus,
                    HumanArmDriver* human, const std::vector<std::string>& header);
  ~GroundTruthWriter() override;
  GroundTruthWriter(const GroundTruthWriter&) = delete;
  GroundTruthWriter& operator=(const GroundTruthWriter&) = delete;

  void OnCycle(const CycleInfo& info) noexcept override;
  /// Flushes the stream to the file.
  void Flush() noexcept;

  [[nodiscard]] std::uint64_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::uint64_t write_errors() const noexcept { return write_errors_; }
  [[nodiscard]] std::size_t columns() const noexcept { return columns_; }

 private:
  void Put(double v) noexcept;
  void PutInt(std::uint64_t v) noexcept;

  std::filesystem::path path_;
  const SimWorld* world_;
  const SimBus* bus_;
  HumanArmDriver* human_;
  std::FILE* file_ = nullptr;
  std::vector<char> stream_buffer_;
  std::vector<char> line_;
  std::size_t used_ = 0;
  bool first_ = true;
  std::size_t columns_ = 0;
  human::TaskSample ref_;
  exo::model::Data<9> arm_data_;  // the hand's forward kinematics (no allocation per row)
  int hand_frame_ = -1;
  int elbow_flexion_ = -1;  // model joint indices
  int shoulder_flexion_ = -1;
  std::optional<human::MuscleActivationModel> activation_;
  std::uint64_t rows_ = 0;
  std::uint64_t write_errors_ = 0;
};

}  // namespace exo::sim::devices
