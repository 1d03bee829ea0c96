// Dynamics feed-forward: the smoothed Stribeck friction (continuity at v = 0, agreement with the
// paper's printed formula far from it) and tau_com against RNEA.

#include "exo/controller/law/feed_forward.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "exo/model/dynamics.hpp"
#include "exo/model/kinematics.hpp"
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

/// The person's torque tau_h = sum_i J_i^T w_i with finite-difference Jacobians (independent
/// of FrameJacobian; law_test_util.hpp).
JointVector HumanTorqueByFiniteDifferences(const model::Model<kJoints>& model, const JointVector& q,
                                           const std::array<Wrench, kCuffs>& w) {
  JointVector tau = JointVector::Zero();
  const std::array<const char*, kCuffs> frames = {"ft_ua", "ft_fa", "ft_ha"};
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const auto j = test::FiniteDifferenceJacobian(model, q, model.FrameIndex(frames[c]),
                                                  model::JointRange{0, kJoints});
    tau += j.transpose() * w[c];
  }
  return tau;
}

std::array<Wrench, kCuffs> SampleWrenches() {
  return {test::DistinctWrench(2.0), test::DistinctWrench(-1.5), test::DistinctWrench(0.7)};
}

/// The model friction f(qd) of every joint [N m].
JointVector ModelFriction(const FeedForwardConfig& config, const JointVector& qd) {
  JointVector f;
  for (int i = 0; i < kJoints; ++i) {
    f(i) = SmoothedStribeckFriction(config.friction[static_cast<std::size_t>(i)], qd(i));
  }
  return f;
}

TEST(DynamicsFeedForwardTest, InertiaTermIsMTimesTheAccelerationTheTorquesBalance) {
  // Torques built from a chosen acceleration qdd_true by RNEA: tau_applied = RNEA(q, qd,
  // qdd_true) + f(qd) - tau_h. The wrench balance then gives M qdd_hat = M qdd_true, which
  // RNEA(q, 0, qdd_true) - g checks (another algorithm than the RNEA passes of the feed-forward).
  const model::Model<kJoints>& model = test::Exoskeleton();
  FeedForwardConfig config = test::DefaultConfig().feedforward;
  config.inertia_scale = config.coriolis_scale = config.gravity_scale = config.friction_scale = 1.0;
  for (auto& p : config.friction) p.breakaway_fraction = 0.0;  // f alone (breakaway below)
  const DynamicsFeedForward ff(model, config);
  ControlInput in;
  in.q = test::SamplePose();
  in.qd << 0.5, -0.3, 1.2, -0.8, 2.0, -1.5, 0.7, -2.5, 1.1;
  in.wrench = SampleWrenches();
  JointVector qdd_true;
  qdd_true << 3.0, -2.0, 5.0, -4.0, 6.0, -7.0, 8.0, -9.0, 10.0;
  model::Data<kJoints> ref;
  const JointVector tau_h_fd = HumanTorqueByFiniteDifferences(model, in.q, in.wrench);
  const JointVector friction = ModelFriction(config, in.qd);
  in.tau_applied = Rnea(model, ref, in.q, in.qd, qdd_true) + friction - tau_h_fd;
  model::Data<kJoints> data;
  FeedForwardTerms out;
  JointVector tau_h;
  ff.Compute(in, data, out, tau_h);
  // Finite-difference Jacobians: O(h^2) ~ 1e-10 per entry (law_test_util.hpp) times wrenches of
  // a few N: 1e-8 N m.
  EXPECT_LT((tau_h - tau_h_fd).cwiseAbs().maxCoeff(), 1e-8);
  const JointVector zero = JointVector::Zero();
  const JointVector g = Rnea(model, ref, in.q, zero, zero);
  const JointVector m_qdd = Rnea(model, ref, in.q, zero, qdd_true) - g;
  // tau_h enters twice (built with the FD Jacobian, removed with FrameJacobian): 1e-8 N m each.
  EXPECT_LT((out.inertia - m_qdd).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((out.net - m_qdd).cwiseAbs().maxCoeff(), 1e-7);
  // tau_com = M qdd_true + h + g + f = tau_applied + tau_h at unit scales.
  EXPECT_LT((out.total - (in.tau_applied + tau_h)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(out.friction, friction);
  EXPECT_EQ(out.breakaway, JointVector::Zero());
  // Without the inertia term: h + g + f remain (RNEA with qdd = 0).
  config.inertia_scale = 0.0;
  DynamicsFeedForward(model, config).Compute(in, data, out, tau_h);
  const JointVector no_inertia = Rnea(model, ref, in.q, in.qd, zero);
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
  in.tau_applied << 20.0, -10.0, 15.0, -5.0, 4.0, -3.0, 1.0, -0.5, 0.2;
  in.wrench = SampleWrenches();
  model::Data<kJoints> data;
  FeedForwardTerms out;
  JointVector tau_h;
  ff.Compute(in, data, out, tau_h);
  // Each part from RNEA alone: g = RNEA(q, 0, 0), h = RNEA(q, qd, 0) - g; the net torque from
  // its definition with those.
  model::Data<kJoints> ref;
  const JointVector zero = JointVector::Zero();
  const JointVector g = Rnea(model, ref, in.q, zero, zero);
  const JointVector h = Rnea(model, ref, in.q, in.qd, zero) - g;
  const JointVector net = in.tau_applied + tau_h - h - g - ModelFriction(config, in.qd);
  constexpr double kTol = 1e-12;  // RNEA passes against RNEA: ~1e-15 relative (docs/models.md)
  EXPECT_LT((out.gravity - 0.9 * g).cwiseAbs().maxCoeff(), kTol);
  EXPECT_LT((out.inertia - 0.3 * net).cwiseAbs().maxCoeff(), kTol);
  EXPECT_LT((out.coriolis - 0.6 * h).cwiseAbs().maxCoeff(), kTol);
  for (int i = 0; i < kJoints; ++i) {
    const FrictionParameters& p = config.friction[static_cast<std::size_t>(i)];
    EXPECT_EQ(out.breakaway(i), 0.5 * BreakawayAssistance(p, in.qd(i), tau_h(i)));
    EXPECT_NEAR(out.friction(i), 0.5 * SmoothedStribeckFriction(p, in.qd(i)) + out.breakaway(i),
                1e-15);
  }
  EXPECT_LT(
      (out.total - (out.inertia + out.coriolis + out.gravity + out.friction)).cwiseAbs().maxCoeff(),
      1e-14);
  // Afterwards the workspace holds the kinematics of q (the Jacobians rely on it).
  EXPECT_EQ(data.q, in.q);
}

TEST(DynamicsFeedForwardTest, NonFiniteWrenchGivesNoInertiaTerm) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  FeedForwardConfig config = test::DefaultConfig().feedforward;
  config.inertia_scale = 0.2;
  ControlInput in;
  in.q = test::SamplePose();
  in.wrench[1](2) = std::nan("");
  model::Data<kJoints> data;
  FeedForwardTerms out;
  JointVector tau_h;
  DynamicsFeedForward(model, config).Compute(in, data, out, tau_h);
  EXPECT_EQ(out.inertia, JointVector::Zero());
  EXPECT_TRUE(out.breakaway.allFinite());
}

// ---------------------------------------------------------------------------------------------
// The wrench-balance acceleration estimate against a known trajectory.

TEST(AccelerationEstimateTest, MatchesTheFiniteDifferenceAccelerationOfAKnownTrajectory) {
  // q(t) = q0 + A sin(w t + phi) per joint; the torques that produce it are built with RNEA
  // (tau_applied = RNEA(q, qd, qdd(t)) + f(qd) - tau_h, with a person's wrench varying in time).
  // The estimate (CRBA + Cholesky of the wrench balance) must equal the second central
  // difference of the sampled q(t): its truncation error is h^2 / 12 max|d4q/dt4| =
  // h^2 / 12 A w^4 = 6.4e-6 rad/s^2 at h = 1 ms, A = 0.3, w = 4 rad/s; its rounding
  // 4 eps |q| / h^2 ~ 1e-9. Tolerance 1e-4 rad/s^2 against accelerations up to A w^2 = 4.8.
  const model::Model<kJoints>& model = test::Exoskeleton();
  const FeedForwardConfig& config = test::DefaultConfig().feedforward;
  const StrapJointTorque strap_torque(model);
  const JointVector q0 = test::SamplePose();
  JointVector phase;
  phase << 0.0, 0.7, 1.4, 2.1, 2.8, 3.5, 4.2, 4.9, 5.6;
  constexpr double kA = 0.3;
  constexpr double kW = 4.0;
  const auto at = [&](double t) -> JointVector {
    return q0 + kA * (kW * t + phase.array()).sin().matrix();
  };
  constexpr double h = 1e-3;
  model::Data<kJoints> data;
  model::Data<kJoints> ref;
  double worst = 0.0;
  for (int k = 0; k < 16; ++k) {
    const double t = 0.1 * k;
    const JointVector q = at(t);
    const JointVector qd = kA * kW * (kW * t + phase.array()).cos().matrix();
    const JointVector qdd_exact = -kA * kW * kW * (kW * t + phase.array()).sin().matrix();
    std::array<Wrench, kCuffs> w = SampleWrenches();
    for (Wrench& x : w) x *= std::cos(3.0 * t);
    ForwardKinematics(model, data, q);
    JointVector tau_h;
    strap_torque.Compute(data, w, tau_h);
    const JointVector friction = ModelFriction(config, qd);
    const JointVector tau_applied = Rnea(model, ref, q, qd, qdd_exact) + friction - tau_h;
    const JointVector qdd_hat =
        EstimateAcceleration(model, data, q, qd, tau_applied, tau_h, friction);
    const JointVector qdd_fd = (at(t + h) - 2.0 * q + at(t - h)) / (h * h);
    worst = std::max(worst, (qdd_hat - qdd_fd).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(worst, 0.0);  // a real comparison, not the same numbers twice
}

// ---------------------------------------------------------------------------------------------
// Breakaway assistance.

FrictionParameters Breakaway() {
  FrictionParameters p = Sample();
  p.breakaway_fraction = 1.0;
  p.breakaway_torque = 1.5;
  return p;
}

TEST(BreakawayTest, ZeroWhenThePersonPushesNothing) {
  const FrictionParameters p = Breakaway();
  for (const double v : {0.0, 1e-4, -0.02, 0.3}) EXPECT_EQ(BreakawayAssistance(p, v, 0.0), 0.0);
}

TEST(BreakawayTest, AtRestItSuppliesTheStaticFrictionInTheDirectionOfThePush) {
  const FrictionParameters p = Breakaway();
  // v = 0: f(0) = 0, so the missing static friction is f_s; sat(tau_h / tau_on) scales it.
  EXPECT_DOUBLE_EQ(BreakawayAssistance(p, 0.0, 1.5), p.stiction);
  EXPECT_DOUBLE_EQ(BreakawayAssistance(p, 0.0, -3.0), -p.stiction);
  EXPECT_DOUBLE_EQ(BreakawayAssistance(p, 0.0, 0.75), 0.5 * p.stiction);
  FrictionParameters half = p;
  half.breakaway_fraction = 0.5;
  EXPECT_DOUBLE_EQ(BreakawayAssistance(half, 0.0, 10.0), 0.5 * p.stiction);
}

TEST(BreakawayTest, BoundedAndNeverMoreThanStaticFrictionWithTheModel) {
  // For a push along the motion, f(v) + b(v) <= f_s at every speed (b fills at most the gap
  // f_s - |f|), and |b| <= beta f_s; it fades with exp(-|v / v_s|).
  const FrictionParameters p = Breakaway();
  for (int k = -2000; k <= 2000; ++k) {
    const double v = 1e-4 * k;
    const double push = v >= 0.0 ? 5.0 : -5.0;
    const double b = BreakawayAssistance(p, v, push);
    EXPECT_LE(std::fabs(b), p.stiction + 1e-15) << v;
    EXPECT_LE(std::fabs(SmoothedStribeckFriction(p, v) + b), p.stiction + 1e-12) << v;
  }
  EXPECT_LT(std::fabs(BreakawayAssistance(p, 0.5, 5.0)), 1e-4 * p.stiction);  // 10 v_s: e^-10
}

TEST(BreakawayTest, NonFiniteInputGivesNothing) {
  const FrictionParameters p = Breakaway();
  EXPECT_EQ(BreakawayAssistance(p, std::nan(""), 1.0), 0.0);
  EXPECT_EQ(BreakawayAssistance(p, 0.0, std::nan("")), 0.0);
  EXPECT_EQ(BreakawayAssistance(p, 0.0, std::numeric_limits<double>::infinity()), 0.0);
}

}  // namespace
}  // namespace exo::controller
