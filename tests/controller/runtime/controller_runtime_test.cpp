// ControllerRuntime (read -> signals -> law -> supervisor -> write) on the in-process bench with
// the shipped configuration: the cycle allocates nothing after activation (the shared counter of
// tests/testing counts operator new calls around every Cycle()), and at rest with unloaded cuffs
// the torque the drives receive is the model's gravity compensation g(q), computed here separately,
// in per mille at the motor.
#include "exo/controller/runtime/controller_runtime.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "allocation_counter.hpp"
#include "exo/model/dynamics.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "runtime_bench.hpp"
#include "scratch_dir.hpp"

namespace exo::controller {
namespace {

using testing::Bench;
using testing::SourceDir;

// Every relative path of the file, log.path included, is relative to the file's folder, not to
// the working directory of whoever starts the controller.
TEST(ControllerConfigTest, RelativeLogPathResolvesAgainstTheFilesFolder) {
  const std::filesystem::path dir = ::exo::test::ScratchDir() / "cfg";
  std::filesystem::create_directories(dir);
  const auto load = [&](const std::string& log_line) {
    std::ofstream(dir / "controller.yaml") << "bus_map: can/bus_map.yaml\nlog:\n" << log_line;
    return LoadControllerConfig(dir / "controller.yaml");
  };
  const ControllerConfig c = load("  path: logs/signals.csv\n");
  EXPECT_EQ(c.log_path, dir / "logs/signals.csv");
  EXPECT_EQ(c.bus_map, dir / "can/bus_map.yaml");
  EXPECT_EQ(load("  path: /tmp/abs.csv\n").log_path, std::filesystem::path("/tmp/abs.csv"));
  EXPECT_TRUE(load("  path: \"\"\n").log_path.empty());
}

TEST(ControllerRuntimeTest, CyclesWithoutAllocatingAndSendsGravityCompensationAtRest) {
  ControllerConfig config = LoadControllerConfig(SourceDir() / "config/controller.yaml");
  config.log_path.clear();
  Bench bench;
  bench.CreateDevices();
  // Every joint at 0 but EL2, whose 0 lies inside the supervisor's wall (URDF lower limit
  // -0.087 rad + 0.1 rad margin): EL2 at 130 380 counts = 0.49999 rad.
  constexpr std::int32_t kEl2Counts = 130'380;
  bench.Drive(6).plant.position_counts = kEl2Counts;
  ControllerRuntime rt(config, RuntimeOptions{}, bench.Factory());
  bench.StartDevices();
  ASSERT_TRUE(rt.Activate(bench)) << rt.FailureReason();

  ExoskeletonHardware& hw = rt.hardware();
  long cycle_allocations = 0;  // operator new calls inside rt.Cycle() only
  const auto cycle = [&] {
    const std::int64_t start = bench.Now();
    hw.StartCycle(start);
    while (!hw.CycleComplete() && bench.Now() - start < 12'500'000) {
      bench.Wait(hw, testing::kMs);
      hw.Spin(bench.Now());
    }
    const long before = exo::test::AllocationCount();
    rt.Cycle();
    cycle_allocations += exo::test::AllocationCount() - before;
  };
  for (int k = 0; k < 40; ++k) cycle();  // past the tare (16 readings)
  cycle_allocations = 0;
  for (int k = 0; k < 100; ++k) cycle();
  EXPECT_EQ(cycle_allocations, 0) << "allocations in 100 cycles";
  EXPECT_EQ(rt.Summary().cycles, 140U);
  EXPECT_EQ(rt.Summary().faults_total, 0U);
  EXPECT_EQ(rt.Summary().tare, TareStatus::kDone);
  EXPECT_EQ(rt.safety_output().state, SupervisorState::kRunning);

  // The bench's joints stand still and its sensors read zero: the law's command is the
  // feed-forward at rest, g(q) (friction of the smoothed model is 0 at v = 0, no inertia or
  // Coriolis term at rest), and the supervisor passes it unchanged (no wall, no limit).
  const auto urdf =
      model::LoadConfiguredExoskeleton((SourceDir() / "config/exoskeleton.yaml").string());
  const model::Model<kJoints> model = model::Model<kJoints>::FromUrdf(*urdf, "exoskeleton");
  model::Data<kJoints> data;
  JointVector q = JointVector::Zero();
  q(5) = kEl2Counts * 2.0 * testing::kPi / (16384.0 * 100.0);  // docs/protocol.md section 2
  const JointVector g = Gravity(model, data, q);
  ASSERT_GT(g.cwiseAbs().maxCoeff(), 1.0);  // there is something to compensate
  for (int j = 0; j < kJoints; ++j) {
    // 1e-9 N m: the same model evaluated twice; the rate limit does not bind at rest.
    EXPECT_NEAR(rt.safety_output().tau(j), g(j), 1e-9) << "joint " << j;
  }
  cycle();  // that command is applied at this SYNC
  for (std::uint8_t n = 1; n <= 9; ++n) {
    const hil::DriveEntry& d = hw.DriveOf(n - 1);
    // Per mille of the rated torque at the motor: tau / (rated [N m] x gear) x 1000, rounded.
    const double expected =
        std::round(g(n - 1) * 1000.0 / (d.rated_torque_mnm * 1e-3 * d.gear_ratio));
    EXPECT_EQ(bench.Drive(n).plant.last.torque_per_mille, static_cast<std::int16_t>(expected))
        << "node " << int{n};
  }
}

}  // namespace
}  // namespace exo::controller
