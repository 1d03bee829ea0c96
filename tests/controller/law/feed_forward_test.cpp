// Dynamics feed-forward: the smoothed Stribeck friction (continuity at v = 0, agreement with the
// paper's printed formula far from it) and tau_com against RNEA.

#include "exo/controller/law/feed_forward.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "exo/model/dynamics.hpp"
#include "law_test_util.hpp"

namespace exo::controller {
namespace {

FrictionParameters Sample() {
  return FrictionParameters{.coulomb = 1.0,
                            .stiction = 1.5,
                            .stribeck_velocity = 0.05,
                            .smoothing_velocity = 0.01,
                            .viscous = 0.1};
}

/// The paper's equation as printed (with sgn in the Stribeck term), plus the viscous term.
double Printed(const FrictionParameters& p, double v) {
  const double sgn = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
  return 2.0 * p.coulomb / std::numbers::pi * std::atan(v / p.smoothing_velocity) +
         (p.stiction - p.coulomb) * std::exp(-std::fabs(v / p.stribeck_velocity)) * sgn +
         p.viscous * v;
}

TEST(FrictionTest, HandValue) {
  // v = a: s = (2/pi)(pi/4) = 1/2; f = 1/2 (1 + 0.5 exp(-0.2)) + 0.1 * 0.01.
  const double expected = 0.5 * (1.0 + 0.5 * std::exp(-0.2)) + 0.001;
  EXPECT_NEAR(SmoothedStribeckFriction(Sample(), 0.01), expected, 1e-15);
}

TEST(FrictionTest, ContinuousThroughZeroVelocity) {
  const FrictionParameters p = Sample();
  EXPECT_EQ(SmoothedStribeckFriction(p, 0.0), 0.0);
  // The slope at 0 is finite: s'(0) f_s + b = 2 f_s / (pi a) + b. Central difference at
  // eps = 1e-7 has O(eps^2 / a^2) = 1e-10 relative truncation error; 1e-6 allows rounding.
  const double eps = 1e-7;
  const double slope =
      (SmoothedStribeckFriction(p, eps) - SmoothedStribeckFriction(p, -eps)) / (2.0 * eps);
  const double expected = 2.0 * p.stiction / (std::numbers::pi * p.smoothing_velocity) + p.viscous;
  EXPECT_NEAR(slope / expected, 1.0, 1e-6);
  // Whereas the printed formula jumps by 2 (f_s - f_c) = 1 N m there.
  EXPECT_NEAR(Printed(p, eps) - Printed(p, -eps), 2.0 * (p.stiction - p.coulomb), 1e-4);
  // Sampled finely across zero, no step exceeds slope * dv (plus curvature allowance 1 %).
  double last = SmoothedStribeckFriction(p, -0.05);
  for (int k = -4999; k <= 5000; ++k) {
    const double v = 1e-5 * k;
    const double f = SmoothedStribeckFriction(p, v);
    EXPECT_LE(std::fabs(f - last), 1.01 * expected * 1e-5) << v;
    last = f;
  }
}

TEST(FrictionTest, IsOdd) {
  const FrictionParameters p = Sample();
  for (const double v : {1e-4, 0.003, 0.05, 0.7, 9.0}) {
    EXPECT_EQ(SmoothedStribeckFriction(p, -v), -SmoothedStribeckFriction(p, v)) << v;
  }
}

TEST(FrictionTest, AgreesWithThePrintedFormulaForSpeedsFarAboveA) {
  // f - f_printed = (f_s - f_c) exp(-|v/v_s|) (s(v) - sgn v), and |s(v) - sgn v| =
  // (2/pi) arctan(a/|v|) <= (2/pi) a/|v|: the bound below is that expression, exact.
  const FrictionParameters p = Sample();
  for (const double v : {0.1, 0.3, 1.0, 5.0, -0.1, -2.0}) {
    const double bound = (p.stiction - p.coulomb) * std::exp(-std::fabs(v / p.stribeck_velocity)) *
                             (2.0 / std::numbers::pi) * (p.smoothing_velocity / std::fabs(v)) +
                         1e-15;
    EXPECT_LE(std::fabs(SmoothedStribeckFriction(p, v) - Printed(p, v)), bound) << v;
  }
  // |v| = 100 a: within 0.7 % of the Stribeck excess of each other.
  EXPECT_NEAR(SmoothedStribeckFriction(p, 1.0), Printed(p, 1.0), 1e-9);
}

TEST(DynamicsFeedForwardTest, FullScalesEqualRneaPlusFriction) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  FeedForwardConfig config = test::DefaultConfig().feedforward;
  config.inertia_scale = config.coriolis_scale = config.gravity_scale = config.friction_scale = 1.0;
  const DynamicsFeedForward ff(model, config);
  ControlInput in;
  in.q = test::SamplePose();
  in.qd << 0.5, -0.3, 1.2, -0.8, 2.0, -1.5, 0.7, -2.5, 1.1;
  in.qdd << 3.0, -2.0, 5.0, -4.0, 6.0, -7.0, 8.0, -9.0, 10.0;
  model::Data<kJoints> data;
  FeedForwardTerms out;
  ff.Compute(in, data, out);
  model::Data<kJoints> ref;
  const JointVector rnea = Rnea(model, ref, in.q, in.qd, in.qdd);
  JointVector friction;
  for (int i = 0; i < kJoints; ++i) {
    friction(i) = SmoothedStribeckFriction(config.friction[static_cast<std::size_t>(i)], in.qd(i));
  }
  // CRBA + RNEA passes against one RNEA: agree to ~1e-15 relative (docs/models.md); 1e-12 N m
  // against torques of order 10 N m.
  EXPECT_LT((out.total - (rnea + friction)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(out.friction, friction);
  // Without the inertia term (the default) the mass matrix is skipped: h + g + f remain.
  config.inertia_scale = 0.0;
  DynamicsFeedForward(model, config).Compute(in, data, out);
  const JointVector no_inertia = Rnea(model, ref, in.q, in.qd, JointVector::Zero());
  EXPECT_LT((out.total - (no_inertia + friction)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(out.inertia, JointVector::Zero());
}

TEST(DynamicsFeedForwardTest, EachTermIsScaledOnItsOwn) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  FeedForwardConfig config = test::DefaultConfig().feedforward;
  config.inertia_scale = 0.3;
  config.coriolis_scale = 0.6;
  config.gravity_scale = 0.9;
  config.friction_scale = 0.5;
  const DynamicsFeedForward ff(model, config);
  ControlInput in;
  in.q = test::SamplePose();
  in.qd << -0.5, 0.3, -1.2, 0.8, -2.0, 1.5, -0.7, 2.5, -1.1;
  in.qdd << -3.0, 2.0, -5.0, 4.0, -6.0, 7.0, -8.0, 9.0, -10.0;
  model::Data<kJoints> data;
  FeedForwardTerms out;
  ff.Compute(in, data, out);
  // Each part from RNEA alone: g = RNEA(q, 0, 0), M qdd = RNEA(q, 0, qdd) - g,
  // h = RNEA(q, qd, 0) - g.
  model::Data<kJoints> ref;
  const JointVector zero = JointVector::Zero();
  const JointVector g = Rnea(model, ref, in.q, zero, zero);
  const JointVector mqdd = Rnea(model, ref, in.q, zero, in.qdd) - g;
  const JointVector h = Rnea(model, ref, in.q, in.qd, zero) - g;
  constexpr double kTol = 1e-12;  // as above
  EXPECT_LT((out.gravity - 0.9 * g).cwiseAbs().maxCoeff(), kTol);
  EXPECT_LT((out.inertia - 0.3 * mqdd).cwiseAbs().maxCoeff(), kTol);
  EXPECT_LT((out.coriolis - 0.6 * h).cwiseAbs().maxCoeff(), kTol);
  for (int i = 0; i < kJoints; ++i) {
    EXPECT_EQ(out.friction(i), 0.5 * SmoothedStribeckFriction(
                                         config.friction[static_cast<std::size_t>(i)], in.qd(i)));
  }
  EXPECT_LT(
      (out.total - (out.inertia + out.coriolis + out.gravity + out.friction)).cwiseAbs().maxCoeff(),
      1e-14);
  // Afterwards the workspace holds the kinematics of q (the Jacobians rely on it).
  EXPECT_EQ(data.q, in.q);
}

}  // namespace
}  // namespace exo::controller
