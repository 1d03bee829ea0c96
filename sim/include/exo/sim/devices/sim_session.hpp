#pragma once
/// @file
/// One simulator run put together from its configuration: the exoskeleton (config/
/// exoskeleton.yaml), the subject's generated arm, the scenario's task and straps, the
/// SimWorld, the simulated person (HumanArmDriver), every device of the bus map on its channel
/// (SimBus) and, optionally, the ground-truth file. exo-sim is a thin loop over this; the tests
/// build the same session on a VirtualBus.
///
/// The world starts in the common zero pose of both bodies (the donning pose, in which the
/// straps are put on); the scenario's strap overrides (docs/scenarios.md `straps`) replace the
/// default strap parameters: offset_mm [mm] -> offset position, offset_deg -> offset rotation
/// (taken as a rotation vector [deg], equal to XYZ angles for small donning angles),
/// stiffness_n_per_mm x 1000 -> N/m, the rest in their SI units. With a trial seed
/// (SessionOptions::trial_seed, exo-sim --trial-seed) the trial's drawn donning (trial.hpp) is
/// applied on top: its offsets added to the straps' offsets (mm -> m, deg -> rad, componentwise
/// on the rotation vector), its tightness multiplying each strap's four gain vectors, and the
/// person's motor noise drawn with it. Unstrapped (SessionOptions::unstrapped) every strap's
/// stiffness and damping are 0: the straps carry no load, the exoskeleton stays on the bus.
///
/// Construction is configuration: it throws std::runtime_error whose message names the file
/// and key (configuration, bus map, scenario, subject) or the device at fault.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/can_channel.hpp"
#include "exo/sim/devices/ground_truth.hpp"
#include "exo/sim/devices/human_driver.hpp"
#include "exo/sim/devices/sim_bus.hpp"
#include "exo/sim/devices/sim_config.hpp"
#include "exo/sim/devices/sim_state.hpp"
#include "exo/sim/devices/trial.hpp"
#include "exo/sim/human/scenario.hpp"
#include "exo/sim/sim_world.hpp"

namespace urdf {
class ModelInterface;
}

namespace exo::sim::devices {

/// What the command line chooses.
struct SessionOptions {
  std::string scenario;               ///< scenario name (docs/scenarios.md), required
  int subject = 0;                    ///< config/subjects.yaml id; 0 = the scenario's
  std::optional<std::uint64_t> seed;  ///< sensor noise seed; empty = the configuration's
  /// This trial's donning and motor noise drawn from this seed (config `trial:`); empty = the
  /// nominal donning and no motor noise.
  std::optional<std::uint64_t> trial_seed;
  /// The person without the exoskeleton: straps of zero stiffness and damping (no load).
  bool unstrapped = false;
  std::filesystem::path truth_path;  ///< ground-truth file; empty = none
  /// Faults injected in addition to the configuration's `faults` (exo-sim --fault).
  std::vector<FaultSpec> faults;
  /// Puts bus faults' error frames on the bus (SimBus::SetErrorFrameEmitter); may be empty
  /// when no bus fault is configured.
  ErrorFrameEmitter error_frames;
};

/// Opens the channel of one bus-map bus (SocketCanChannel, a VirtualBus channel, ...).
using ChannelOpener = std::function<std::unique_ptr<hil::CanChannel>(const hil::BusEntry& bus)>;

/// See the file comment. Not copyable or movable.
class SimSession {
 public:
  /// @throws std::runtime_error (see the file comment)
  SimSession(const SimConfig& config, const SessionOptions& options, const ChannelOpener& open);
  ~SimSession();
  SimSession(const SimSession&) = delete;
  SimSession& operator=(const SimSession&) = delete;

  [[nodiscard]] SimBus& bus() noexcept { return *bus_; }
  [[nodiscard]] SimWorld& world() noexcept { return *world_; }
  /// The simulated person; null when the configuration has no human.
  [[nodiscard]] HumanArmDriver* human() noexcept { return human_.get(); }
  [[nodiscard]] GroundTruthWriter* truth() noexcept { return truth_.get(); }
  [[nodiscard]] const human::Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const hil::BusMap& bus_map() const noexcept { return map_; }
  [[nodiscard]] const SimConfig& config() const noexcept { return config_; }
  [[nodiscard]] int subject() const noexcept { return subject_; }
  [[nodiscard]] std::uint64_t seed() const noexcept { return seed_; }
  /// The trial drawn from SessionOptions::trial_seed; empty without one.
  [[nodiscard]] const std::optional<TrialDraw>& trial() const noexcept { return trial_; }
  [[nodiscard]] bool unstrapped() const noexcept { return unstrapped_; }
  /// Flushes the ground truth (if any).
  void Flush() noexcept;

  /// The simulator's state: the world's, the person's and the sensor models' (allocates: between
  /// cycles, not inside one).
  [[nodiscard]] SimState State() const;
  /// Sets the simulator to a State() saved by a session of the same configuration, scenario,
  /// subject, seed, trial seed and strapping, so that its physics, person and sensor noise continue
  /// bit for bit from there. The CANopen devices are not part of it: they are as at power-on (the
  /// master brings them up again), see docs/simulator.md "Saved states".
  /// @throws std::runtime_error naming what does not fit (nothing is changed then)
  void SetState(const SimState& state);

 private:
  SimConfig config_;
  hil::BusMap map_;
  human::Scenario scenario_;
  int subject_ = 1;
  std::uint64_t seed_ = 1;
  std::optional<TrialDraw> trial_;
  bool unstrapped_ = false;
  std::shared_ptr<urdf::ModelInterface> exo_urdf_;
  std::shared_ptr<urdf::ModelInterface> arm_urdf_;
  std::unique_ptr<SimWorld> world_;
  std::unique_ptr<HumanArmDriver> human_;
  std::unique_ptr<SimBus> bus_;
  std::unique_ptr<GroundTruthWriter> truth_;
};

/// Scene parameters of a scenario: `world` plus the scenario's strap overrides applied to the
/// default straps, then the trial's donning (`trial`, may be null) and, `unstrapped`, zero
/// strap gains (see the file comment).
SceneParams SceneFor(const human::Scenario& scenario, const WorldParams& world,
                     const TrialDraw* trial = nullptr, bool unstrapped = false);

}  // namespace exo::sim::devices
