// ControllerRuntime (read -> signals -> law -> supervisor -> write) on the in-process bench with
// the shipped configuration: the cycle allocates nothing after activation (operator new is
// counted around every Cycle()), and at rest with unloaded cuffs the torque the drives receive
// is the model's gravity compensation g(q), computed here separately, in per mille at the motor.
#include "exo/controller/runtime/controller_runtime.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "exo/controller/model/dynamics.hpp"
#include "exo/controller/model/exoskeleton_config.hpp"
#include "runtime_bench.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

// Counting replacements of the global allocation functions (this test binary only; noinline,
// so the compiler does not pair an inlined malloc/free with new/delete; as tests/model).
// NOLINTBEGIN(cppcoreguidelines-no-malloc)
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t size) { return ::operator new(size); }
[[gnu::noinline]] void* operator new(std::size_t size, std::align_val_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t size, std::align_val_t align) {
  return ::operator new(size, align);
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
// NOLINTEND(cppcoreguidelines-no-malloc)

namespace exo::controller {
namespace {

using testing::Bench;
using testing::SourceDir;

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
  const auto cycle = [&] {
    const std::int64_t start = bench.Now();
    hw.StartCycle(start);
    while (!hw.CycleComplete() && bench.Now() - start < 12'500'000) {
      bench.Wait(hw, testing::kMs);
      hw.Spin(bench.Now());
    }
    g_counting = true;
    rt.Cycle();
    g_counting = false;
  };
  for (int k = 0; k < 40; ++k) cycle();  // past the tare (16 readings)
  g_allocations = 0;
  for (int k = 0; k < 100; ++k) cycle();
  EXPECT_EQ(g_allocations.load(), 0U) << "allocations in 100 cycles";
  EXPECT_EQ(rt.Summary().cycles, 140U);
  EXPECT_EQ(rt.Summary().faults_total, 0U);
  EXPECT_EQ(rt.Summary().tare, TareStatus::kDone);
  EXPECT_EQ(rt.safety_output().state, SupervisorState::kRunning);

  // The bench's joints stand still and its sensors read zero: the law's command is the
  // feed-forward at rest, g(q) (friction of the smoothed model is 0 at v = 0, no inertia or
  // Coriolis term at rest), and the supervisor passes it unchanged (no wall, no limit).
  const auto urdf = LoadConfiguredExoskeleton((SourceDir() / "config/exoskeleton.yaml").string());
  const Model<kJoints> model = Model<kJoints>::FromUrdf(*urdf, "exoskeleton");
  Data<kJoints> data;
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
