// SimState: a simulator state saved mid-run, written to a file and loaded into a fresh session
// of the same configuration continues bit for bit (physics, person, sensor noise); a state that
// does not fit is refused with a reason.
#include "exo/sim/devices/sim_state.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "exo/sim/devices/sim_session.hpp"

namespace exo::sim::devices {
namespace {

using hil::CanFrame;
using ::testing::HasSubstr;

std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

std::filesystem::path Scratch(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("exohil-" + std::to_string(::getpid()) + "-" + name);
}

/// One session on its own VirtualBus, clocked by a SYNC every 12.5 ms from a bare master
/// channel, with the three sensors streaming (so their noise generators run). No controller
/// enables the drives: with `holding_brakes` false (an exoskeleton without brakes) the person
/// drags the unpowered joints against their friction; true, the brakes hold them.
class Bench {
 public:
  explicit Bench(std::uint64_t seed, std::optional<std::uint64_t> trial_seed = std::nullopt,
                 bool unstrapped = false, bool holding_brakes = false)
      : vbus_("vcan0"), master_(vbus_.Open()) {
    SessionOptions so;
    so.scenario = "elbow_flexion@1.5";
    so.seed = seed;
    so.trial_seed = trial_seed;
    so.unstrapped = unstrapped;
    SimConfig config = LoadSimConfig(SourcePath("config/sim.yaml"));
    config.holding_brakes = holding_brakes;
    session_ = std::make_unique<SimSession>(config, so,
                                            [&](const hil::BusEntry&) { return vbus_.Open(); });
    session_->bus().Start(now_);
    for (const auto& s : session_->bus_map().sensors) {
      master_->Send(hil::rft::RobotousRft(s.rft).StartCommand());
    }
    session_->bus().Service(now_);
  }

  void Cycle() {
    now_ += 12'500'000;
    master_->Send(CanFrame::Classic(0x80, {}));
    session_->bus().Service(now_);
    hil::ReceivedFrame rf;
    while (master_->Receive(rf)) {
    }
  }

  /// The bits of everything the run produced at this cycle: both bodies' q and qd, the drives'
  /// torques, the strap forces, the sensors' samples and the person's effort.
  std::vector<std::uint64_t> Fingerprint() const {
    std::vector<std::uint64_t> bits;
    const auto add = [&](double v) { bits.push_back(std::bit_cast<std::uint64_t>(v)); };
    const SimState s = session_->State();
    for (const auto* v : {&s.world.exo_q, &s.world.exo_qd, &s.world.arm_q, &s.world.arm_qd}) {
      for (const double x : *v) add(x);
    }
    const SimWorld& w = const_cast<SimSession&>(*session_).world();
    for (int j = 0; j < 9; ++j) add(w.drive(j).dry_friction_nm());
    for (int i = 0; i < w.num_straps(); ++i) add(w.strap(i).state().force.length());
    for (const FtSensorState& f : s.sensors) {
      for (const double x : f.output.wrench) add(x);
      bits.push_back(f.output.count);
    }
    add(s.human->effort.squared_torque);
    add(s.world.time_s);
    return bits;
  }

  SimSession& session() { return *session_; }

 private:
  hil::VirtualBus vbus_;
  std::unique_ptr<hil::CanChannel> master_;
  std::unique_ptr<SimSession> session_;
  std::int64_t now_ = 0;
};

/// Saves after `before` cycles, runs `after` more, and runs a fresh session from the file.
void ExpectBitIdenticalContinuation(int before, int after,
                                    std::optional<std::uint64_t> trial_seed = std::nullopt,
                                    bool holding_brakes = false) {
  const std::filesystem::path file = Scratch("sim_state_" + std::to_string(before) + ".yaml");
  Bench original(7, trial_seed, false, holding_brakes);
  for (int k = 0; k < before; ++k) original.Cycle();
  SaveSimState(original.session().State(), file);
  std::vector<std::vector<std::uint64_t>> expected;
  for (int k = 0; k < after; ++k) {
    original.Cycle();
    expected.push_back(original.Fingerprint());
  }

  Bench restored(7, trial_seed, false, holding_brakes);
  restored.session().SetState(LoadSimState(file));
  for (int k = 0; k < after; ++k) {
    restored.Cycle();
    ASSERT_EQ(restored.Fingerprint(), expected[static_cast<std::size_t>(k)])
        << "cycle " << k + 1 << " after the restore";
  }
  // The run moved: the check above compares states that change from cycle to cycle.
  EXPECT_NE(expected.front(), expected.back());
  std::filesystem::remove(file);
}

// Saved at 0.25 s, while the person holds the donning pose and the unpowered drives stick: the
// stick anchors and the solver's warm starts carry the holding, and the continuation runs
// through the break-away at the start of the lead-in (0.5 s).
TEST(SimStateTest, RestoredWhileTheJointsStickContinuesBitIdentically) {
  ExpectBitIdenticalContinuation(20, 60);
}

// Saved at 2.5 s, in the task: the person drags the exoskeleton, the sensors stream.
TEST(SimStateTest, RestoredInTheTaskContinuesBitIdentically) {
  ExpectBitIdenticalContinuation(200, 80);
}

// With a trial seed: the trial's donning is rebuilt from the seed, and its motor noise is a
// function of simulated time, so nothing of it is in the state and the continuation is still
// exact (in the task, where the noise acts on a moving arm).
TEST(SimStateTest, RestoredWithATrialSeedContinuesBitIdentically) {
  ExpectBitIdenticalContinuation(200, 80, 11);
}

// With the holding brakes (docs/simulator.md "Holding brake"): saved at 2.5 s, the brakes hold
// the undriven exoskeleton while the person pushes into the straps; the brakes' state is in the
// file (holding_brake_nm per drive) and the continuation is exact.
TEST(SimStateTest, RestoredWhileTheBrakesHoldContinuesBitIdentically) {
  ExpectBitIdenticalContinuation(200, 80, std::nullopt, true);
}

TEST(SimStateTest, FileRoundTripIsExact) {
  const std::filesystem::path a = Scratch("state_a.yaml");
  const std::filesystem::path b = Scratch("state_b.yaml");
  Bench bench(3);
  for (int k = 0; k < 150; ++k) bench.Cycle();
  const SimState s = bench.session().State();
  SaveSimState(s, a);
  const SimState loaded = LoadSimState(a);
  SaveSimState(loaded, b);
  const auto text = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::ostringstream out;
    out << in.rdbuf();
    return out.str();
  };
  EXPECT_EQ(text(a), text(b));
  ASSERT_EQ(loaded.world.exo_q.size(), s.world.exo_q.size());
  for (std::size_t j = 0; j < s.world.exo_q.size(); ++j) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(loaded.world.exo_q[j]),
              std::bit_cast<std::uint64_t>(s.world.exo_q[j]));
  }
  EXPECT_EQ(loaded.sensors.at(0).rng, s.sensors.at(0).rng);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(SimStateTest, AStateThatDoesNotFitIsRefusedWithTheReason) {
  const std::filesystem::path file = Scratch("state_seed.yaml");
  Bench seven(7);
  seven.Cycle();
  SaveSimState(seven.session().State(), file);
  Bench eight(8);
  try {
    eight.session().SetState(LoadSimState(file));
    ADD_FAILURE() << "a state of seed 7 was taken by a run with seed 8";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("seed 7, this run has 8"));
  }
  SimState s = seven.session().State();
  s.world.exo_q.pop_back();
  try {
    seven.session().SetState(s);
    ADD_FAILURE() << "a state with 8 exoskeleton joints was taken";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exo_q: 8 entries (expected 9"));
  }
  // The trial seed and the strapping are part of what a state was saved from.
  const std::filesystem::path trial_file = Scratch("state_trial.yaml");
  Bench trial(7, 5);
  trial.Cycle();
  SaveSimState(trial.session().State(), trial_file);
  EXPECT_EQ(LoadSimState(trial_file).trial_seed, std::optional<std::uint64_t>(5));
  const auto refusal = [](Bench& bench, const std::filesystem::path& path) {
    try {
      bench.session().SetState(LoadSimState(path));
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("taken");
  };
  Bench other_trial(7, 6);
  EXPECT_THAT(refusal(other_trial, trial_file),
              HasSubstr("saved with trial_seed 5, this run has trial_seed 6"));
  EXPECT_THAT(refusal(seven, trial_file),
              HasSubstr("saved with trial_seed 5, this run has nominal"));
  Bench unstrapped(7, 5, true);
  EXPECT_THAT(refusal(unstrapped, trial_file),
              HasSubstr("saved with trial_seed 5, this run has trial_seed 5, unstrapped"));
  SaveSimState(unstrapped.session().State(), trial_file);
  EXPECT_TRUE(LoadSimState(trial_file).unstrapped);
  Bench same(7, 5, true);
  EXPECT_EQ(refusal(same, trial_file), "taken");
  std::filesystem::remove(trial_file);
  // A damaged file names its line and key.
  {
    std::ofstream(file) << "format: exohil-sim-state 1\nscenario: x\nsubject: 1\nseed: 1\n"
                           "world: {time_s: abc}\nsensors: []\n";
  }
  try {
    (void)LoadSimState(file);
    ADD_FAILURE() << "a damaged state file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(":5: world.time_s: expected a number, got 'abc'"));
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace exo::sim::devices
