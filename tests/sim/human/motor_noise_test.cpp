// The human's signal-dependent motor noise (MotorNoiseParams, HumanMotorModel): its shape has
// unit RMS, it is a function of time alone, its size is base + fraction x |command|, it is
// added before the saturation, and without it the model's torques are unchanged bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "exo/sim/human/motor_model.hpp"
#include "human_test_util.hpp"

namespace exo::sim::human {
namespace {

/// Eight sines at 1, 2, ..., 8 Hz (+ 0.5 Hz per joint), phases spread: every frequency is a
/// whole multiple of 0.5 Hz, so 2 s is a common period.
MotorNoiseParams HarmonicNoise(double base_nm, double fraction) {
  MotorNoiseParams n;
  n.base_nm = base_nm;
  n.signal_fraction = fraction;
  n.num_sines = 8;
  for (std::size_t j = 0; j < 9; ++j) {
    for (std::size_t k = 0; k < 8; ++k) {
      n.omega[j][k] =
          2.0 * std::numbers::pi * (static_cast<double>(k + 1) + (j % 2 == 1 ? 0.5 : 0.0));
      n.phase[j][k] = 0.37 * static_cast<double>(k * 7 + j);
    }
  }
  return n;
}

TEST(MotorNoiseTest, ShapeHasUnitRmsOverACommonPeriod) {
  const MotorNoiseParams n = HarmonicNoise(0.05, 0.05);
  // n^2 is a trigonometric polynomial of frequencies up to 2 x 8.5 Hz; the rectangle rule with
  // 4000 samples over its 2 s period integrates it exactly (up to round-off, 1e-12).
  constexpr int kSamples = 4000;
  for (int j = 0; j < 9; ++j) {
    double sum_sq = 0.0;
    double sum = 0.0;
    for (int i = 0; i < kSamples; ++i) {
      const double v = n.Shape(j, 2.0 * i / kSamples);
      sum += v;
      sum_sq += v * v;
    }
    EXPECT_NEAR(sum_sq / kSamples, 1.0, 1e-12) << "joint " << j;
    EXPECT_NEAR(sum / kSamples, 0.0, 1e-12) << "joint " << j;
  }
  // A pure function of time: the same t gives the same bits whatever came before.
  const double at_3 = n.Shape(4, 3.0);
  (void)n.Shape(4, 100.0);
  EXPECT_EQ(n.Shape(4, 3.0), at_3);
  // Off: no sines, or no size.
  EXPECT_FALSE(MotorNoiseParams{}.enabled());
  EXPECT_EQ(MotorNoiseParams{}.Shape(0, 1.0), 0.0);
  EXPECT_FALSE(HarmonicNoise(0.0, 0.0).enabled());
  EXPECT_TRUE(n.enabled());
}

TEST(HumanMotorModelTest, NoiseIsSignalDependentAndAddedBeforeTheSaturation) {
  const auto model = test::Arm(1);
  const MotorParameters quiet = DefaultMotorParameters(*model);
  MotorParameters noisy = quiet;
  noisy.noise = HarmonicNoise(0.05, 0.05);
  HumanMotorModel a(model, quiet);
  HumanMotorModel b(model, noisy);
  TaskSample ref;
  ref.q = DefaultTaskParameters(TaskKind::kElbowFlexion).posture;
  ref.q(5) += 0.4;  // a command of several N m at the elbow, gravity elsewhere
  Vector9 q = DefaultTaskParameters(TaskKind::kElbowFlexion).posture;
  const Vector9 qd = Vector9::Constant(0.1);
  for (const double t : {0.0, 0.123, 1.7, 42.0}) {
    const Vector9 tau_c = a.Compute(q, qd, ref, t);
    const Vector9 tau = b.Compute(q, qd, ref, t);
    EXPECT_TRUE(a.noise().isZero());
    for (int j = 0; j < 9; ++j) {
      const double expected = (0.05 + 0.05 * std::abs(tau_c(j))) * noisy.noise.Shape(j, t);
      // Both are the same double operations on the same command: round-off only.
      EXPECT_NEAR(b.noise()(j), expected, 1e-12) << "joint " << j << " at " << t << " s";
      EXPECT_NEAR(tau(j) - tau_c(j), expected, 1e-12) << "joint " << j << " at " << t << " s";
    }
  }
  // The elbow command of 0.4 rad x 15 N m/rad + gravity: the noise's size grew with it.
  EXPECT_GT(std::abs(a.torque()(5)), 5.0);
  // Before the saturation: a command at the strength limit stays at the limit, noise or not.
  TaskSample far;
  far.q.setConstant(10.0);
  const Vector9& sat = b.Compute(Vector9::Zero(), Vector9::Zero(), far, 0.3);
  for (int j = 0; j < 9; ++j) EXPECT_LE(std::abs(sat(j)), model->effort_limit()(j)) << j;
  // Without noise the torques are the noise-free model's, bit for bit (the default parameters
  // against parameters whose noise has a size but no sines).
  MotorParameters sizeless = quiet;
  sizeless.noise.base_nm = 1.0;
  sizeless.noise.signal_fraction = 0.5;
  HumanMotorModel c(model, sizeless);
  const Vector9 tau_a = a.Compute(q, qd, ref, 0.5);
  const Vector9 tau_c2 = c.Compute(q, qd, ref, 0.5);
  for (int j = 0; j < 9; ++j) EXPECT_EQ(tau_a(j), tau_c2(j)) << j;
}

TEST(HumanMotorModelTest, BadNoiseParametersAreRefused) {
  const auto model = test::Arm(1);
  MotorParameters p = DefaultMotorParameters(*model);
  p.noise.num_sines = MotorNoiseParams::kMaxSines + 1;
  EXPECT_THROW((void)HumanMotorModel(model, p), std::runtime_error);
  p.noise.num_sines = 2;
  p.noise.base_nm = -0.1;
  EXPECT_THROW((void)HumanMotorModel(model, p), std::runtime_error);
  p.noise.base_nm = 0.1;
  p.noise.omega[3][1] = std::nan("");
  EXPECT_THROW((void)HumanMotorModel(model, p), std::runtime_error);
}

}  // namespace
}  // namespace exo::sim::human
