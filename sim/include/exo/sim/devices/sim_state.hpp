#pragma once
/// @file
/// The simulator's whole state at a cycle boundary, and its file.
///
/// SimState = WorldState (simulated time, both bodies' q and qd, the drives' stick state, the
/// joint solvers' warm starts) + HumanState (the person's effort integrals and counters; the
/// reference is a function of simulated time) + one FtSensorState per bus-map sensor (noise
/// generator, sample clock, held sample). SimWorld returns and takes the world's part,
/// SimSession the whole. What is not in it: the parameters (the configuration, scenario, subject,
/// seed and trial seed rebuild them; the trial's motor noise is a function of simulated time), and
/// the CANopen devices' communication state (NMT, CiA 402, PDO timers), which a loaded run starts
/// at power-on so that the master under test brings them up again; docs/simulator.md "Saved
/// states".
///
/// The file is YAML, read back through exo::support::YamlReader (errors name file, line and
/// key). Every double is written as its shortest round-trip decimal text, so a save and a load
/// give the same bits.
///
///   format: exohil-sim-state 1
///   scenario: elbow_flexion@1.5        # what the state was saved from (checked on load)
///   subject: 1
///   seed: 1
///   trial_seed: 42                     # only when saved with a trial seed (checked on load)
///   unstrapped: true                   # only when saved unstrapped (checked on load)
///   world: {time_s: .., sub_steps: .., exo_q: [..], exo_qd: [..], arm_q: [..], arm_qd: [..],
///           drives: [{command_nm: .., brake_nm: .., ...}, ..],
///           exo_drive_warm_start: [..], exo_stop_warm_start: [..], arm_stop_warm_start: [..]}
///   human: {effort: {..}, motor: {..}, task: {..}}     # absent without a person
///   sensors: [{name: UA, rng: "..", next_sample_s: .., wrench: [6], overload_mask: ..,
///              time_s: .., count: ..}, ..]

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "exo/sim/devices/human_driver.hpp"
#include "exo/sim/ft_sensor_model.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim::devices {

/// See the file comment.
struct SimState {
  std::string scenario;                     ///< scenario name the state was saved from
  int subject = 0;                          ///< subject id
  std::uint64_t seed = 0;                   ///< sensor noise seed
  std::optional<std::uint64_t> trial_seed;  ///< the trial seed (SessionOptions); empty = none
  bool unstrapped = false;                  ///< saved from an unstrapped run
  WorldState world;
  std::optional<HumanState> human;        ///< absent without a person
  std::vector<std::string> sensor_names;  ///< bus-map sensor names, in SimBus order
  std::vector<FtSensorState> sensors;     ///< the same order
};

/// Writes `state` to `path` (see the file comment).
/// @throws std::runtime_error naming the file when it cannot be written
void SaveSimState(const SimState& state, const std::filesystem::path& path);
/// Reads a file written by SaveSimState().
/// @throws support::ConfigError "FILE:LINE: KEY: what was expected"
SimState LoadSimState(const std::filesystem::path& path);

}  // namespace exo::sim::devices
