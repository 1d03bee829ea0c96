// Strategy 1 (BAS): the gains against values computed by hand from the paper's formulas, and
// tau_BAS against an independent Jacobian (finite differences of the sensor frames' poses).

#include "exo/controller/law/binding_alignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "exo/controller/law/force_classifier.hpp"
#include "law_test_util.hpp"

namespace exo::controller {
namespace {

// Closed-form gains are evaluated with sin/cos of exact multiples of pi: the residual is a few
// ulp (cos(pi) + 1 = 0 exactly in double, sin(pi) = 1.2e-16), so 1e-15 is ample.
constexpr double kTol = 1e-15;

TEST(BasGainsTest, AtZeroForceTheTorqueCountsFullyAndTheForceHalf) {
  const BasPairGains g = BasGains(0.0, 20.0);
  EXPECT_NEAR(g.k_t, 1.0, kTol);  // (cos 0 + 1) / 2
  EXPECT_NEAR(g.k_f, 0.5, kTol);  // (sin 0 + 1) / 2
  EXPECT_EQ(g.force, 0.0);
}

TEST(BasGainsTest, AtHalfFmaxTheForceCountsFullyAndTheTorqueHalf) {
  for (const double f : {10.0, -10.0}) {
    const BasPairGains g = BasGains(f, 20.0);
    EXPECT_NEAR(g.k_f, 1.0, kTol) << f;  // (sin(pi/2) + 1) / 2
    EXPECT_NEAR(g.k_t, 0.5, kTol) << f;  // (cos(pi/2) + 1) / 2
    EXPECT_EQ(g.force, f);
  }
}

TEST(BasGainsTest, AtFmaxTheTorqueCountsNothingAndTheForceHalf) {
  const BasPairGains g = BasGains(20.0, 20.0);
  EXPECT_NEAR(g.k_t, 0.0, kTol);  // (cos(pi) + 1) / 2
  EXPECT_NEAR(g.k_f, 0.5, kTol);  // (sin(pi) + 1) / 2
}

TEST(BasGainsTest, BeyondFmaxTheForceSaturatesWithItsSign) {
  for (const double f : {35.0, -35.0, 1e6}) {
    const BasPairGains g = BasGains(f, 20.0);
    EXPECT_EQ(g.force, std::copysign(20.0, f));
    EXPECT_NEAR(g.k_t, 0.0, kTol);
    EXPECT_NEAR(g.k_f, 0.5, kTol);
    // F' = k_f F_max sgn(F): half the threshold, "diminished to maintain safety".
    EXPECT_NEAR(g.k_f * g.force, std::copysign(10.0, f), 1e-12);
  }
}

TEST(BasGainsTest, QuarterFmaxByHand) {
  // r = 1/4: k_f = (sin(pi/4) + 1) / 2 = (1/sqrt(2) + 1) / 2, k_t = (cos(pi/4) + 1) / 2.
  const BasPairGains g = BasGains(-5.0, 20.0);
  const double expected = (1.0 / std::numbers::sqrt2 + 1.0) / 2.0;
  EXPECT_NEAR(g.k_f, expected, kTol);
  EXPECT_NEAR(g.k_t, expected, kTol);
}

/// The BAS wrenches written out by hand from the paper's F_a definitions for `w` and F_max.
std::array<Wrench, kCuffs> HandFa(const std::array<Wrench, kCuffs>& w, const CuffForcePair& fmax,
                                  double rc) {
  std::array<Wrench, kCuffs> fa{};
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const auto gain = [](double f, double m) {
      const double fs = std::clamp(f, -m, m);
      const double r = std::fabs(fs) / m;
      return std::array<double, 3>{fs, (std::sin(std::numbers::pi * r) + 1.0) / 2.0,
                                   (std::cos(std::numbers::pi * r) + 1.0) / 2.0};
    };
    const auto gy = gain(w[c](1), fmax[c][0]);
    const auto gz = gain(w[c](2), fmax[c][1]);
    fa[c] << 0.0, gy[1] * gy[0], gz[1] * gz[0], (c == 2 ? w[c](3) : rc * w[c](3)), gz[2] * w[c](4),
        gy[2] * w[c](5);
  }
  return fa;
}

TEST(BindingAlignmentTest, TorqueIsTheSensorJacobianTransposeOfFa) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  BasConfig config = test::DefaultConfig().bas;
  config.gain << 1.0, 0.7, 0.9, 1.1, 0.8, 1.2, 0.6, 1.3, 0.5;  // distinct gains per joint
  config.f_max = {{{12.0, 30.0}, {25.0, 8.0}, {15.0, 15.0}}};
  for (const double rc : {0.0, 0.3}) {
    const BindingAlignment bas(model, config);
    const ForceClassifier classifier(rc);
    // Forces chosen to hit every regime: below F_max/2, above it, saturated.
    const std::array<Wrench, kCuffs> w = {test::DistinctWrench(4.0), test::DistinctWrench(-5.0),
                                          test::DistinctWrench(6.0)};
    ClassifiedForces classified;
    classifier.Classify(w, classified);
    const JointVector q = test::SamplePose();
    model::Data<kJoints> data;
    ForwardKinematics(model, data, q);
    BasResult out;
    bas.Compute(data, classified, out);

    const std::array<Wrench, kCuffs> fa = HandFa(w, config.f_max, rc);
    JointVector expected = JointVector::Zero();  // SC1 gets no BAS torque
    const std::array<const char*, 3> frames = {"ft_ua", "ft_fa", "ft_ha"};
    const std::array<model::JointRange, 3> ranges = {
        model.Range("SC2", "SH2"), model.Range("EL1", "EL2"), model.Range("WR1", "WR3")};
    for (std::size_t c = 0; c < kCuffs; ++c) {
      // 1e-9: the F_a entries agree to 1e-15; the finite-difference Jacobian carries O(h^2)
      // truncation (~1e-10 m) and cancellation (~1e-11) error, times |F_a| < 30 N.
      EXPECT_TRUE(out.f_a[c].isApprox(fa[c], 1e-14)) << c << "\n" << out.f_a[c] << "\n" << fa[c];
      const auto j =
          test::FiniteDifferenceJacobian(model, q, model.FrameIndex(frames[c]), ranges[c]);
      expected.segment(ranges[c].first, ranges[c].count) = j.transpose() * fa[c];
    }
    EXPECT_LT((out.tau_raw - expected).cwiseAbs().maxCoeff(), 1e-8)
        << out.tau_raw.transpose() << "\n"
        << expected.transpose();
    EXPECT_EQ(out.tau_raw(0), 0.0);
    EXPECT_LT((out.tau - config.gain.cwiseProduct(expected)).cwiseAbs().maxCoeff(), 1e-8);
    // The pair gains are reported per cuff: UA's F_y = -8 N against F_max 12 N.
    EXPECT_NEAR(out.gains[0][0].k_f, (std::sin(std::numbers::pi * 8.0 / 12.0) + 1.0) / 2.0, kTol);
    EXPECT_EQ(out.gains[1][0].force, 10.0);  // FA F_y = +10 N, unsaturated
    EXPECT_EQ(out.gains[1][1].force, -8.0);  // FA F_z = -15 N -> -F_max
  }
}

}  // namespace
}  // namespace exo::controller
