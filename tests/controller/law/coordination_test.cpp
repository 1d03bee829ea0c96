// Strategy 2 (FCM with the IDM): p_c and k_c against the paper's formulas by hand, each
// branch of the intention distinction, and tau_FCM against an independent Jacobian through the
// paper's selection matrices.

#include "exo/controller/law/coordination.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "law_test_util.hpp"

namespace exo::controller {
namespace {

// Closed-form values through one atan: a few ulp.
constexpr double kTol = 1e-14;

TEST(CoordinationGainTest, IsOneAtZeroRatio) {
  for (const double lambda : {0.1, 1.0, 7.0}) EXPECT_EQ(CoordinationGain(0.0, lambda), 1.0);
}

TEST(CoordinationGainTest, HandValues) {
  // (2/pi) arctan(+-1) + 1 = 1 +- 1/2.
  EXPECT_NEAR(CoordinationGain(1.0, 1.0), 1.5, kTol);
  EXPECT_NEAR(CoordinationGain(-1.0, 1.0), 0.5, kTol);
  EXPECT_NEAR(CoordinationGain(0.5, 2.0), 1.5, kTol);  // lambda scales p
}

TEST(CoordinationGainTest, TendsToZeroAndTwoAtTheLimits) {
  // k_c = 1 - (2/pi) arctan(1 / (lambda p)) for p > 0, so 2 - k_c ~ 2 / (pi lambda p):
  // 6.4e-10 at lambda p = 1e9; the bounds below are 2x that.
  EXPECT_GT(CoordinationGain(-1e9, 1.0), 0.0);
  EXPECT_LT(CoordinationGain(-1e9, 1.0), 1.3e-9);
  EXPECT_LT(CoordinationGain(1e9, 1.0), 2.0);
  EXPECT_GT(CoordinationGain(1e9, 1.0), 2.0 - 1.3e-9);
  EXPECT_NEAR(CoordinationGain(-std::numeric_limits<double>::infinity(), 1.0), 0.0, 1e-15);
  EXPECT_NEAR(CoordinationGain(std::numeric_limits<double>::infinity(), 1.0), 2.0, 1e-15);
  // Monotonic in p.
  double last = 0.0;
  for (double p = -50.0; p <= 50.0; p += 0.5) {
    const double k = CoordinationGain(p, 1.3);
    EXPECT_GT(k, last) << p;
    last = k;
  }
}

TEST(CoordinationRatioTest, BothBranchesOfPc) {
  EXPECT_EQ(CoordinationRatio(2.0, 1.0), 1.0);   // a_d / a_p >= 1: a_d / a_p - 1
  EXPECT_EQ(CoordinationRatio(1.0, 4.0), -3.0);  // a_d / a_p < 1: -a_p / a_d + 1
  EXPECT_EQ(CoordinationRatio(3.0, 3.0), 0.0);   // equal magnitudes: no change of gain
  EXPECT_TRUE(std::isnan(CoordinationRatio(0.0, 1.0)));
  EXPECT_TRUE(std::isnan(CoordinationRatio(1.0, 0.0)));
  EXPECT_TRUE(std::isnan(CoordinationRatio(std::nan(""), 1.0)));
}

/// Thresholds, coordination parameters and lambdas chosen for hand computation.
FcmConfig HandConfig() {
  FcmConfig c;
  c.threshold = {{{3.0, 4.0}, {2.0, 5.0}, {1.0, 2.0}}};
  c.f_mc_c = {{{3.0, 4.0}, {6.0, 8.0}, {0.0, 2.0}}};  // norms 5, 10, 2
  c.lambda_elbow = 2.0;
  c.lambda_wrist = 0.5;
  c.gain << 1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2;
  return c;
}

/// Classified forces with the given major forces (F_y, F_z) per cuff and F_x = `fx` everywhere.
ClassifiedForces Forces(double ua_y, double ua_z, double fa_y, double fa_z, double ha_y,
                        double ha_z, double fx = 0.0) {
  std::array<Wrench, kCuffs> w{};
  w[0] << fx, ua_y, ua_z, 0.1, 0.2, 0.3;
  w[1] << fx, fa_y, fa_z, 0.1, 0.2, 0.3;
  w[2] << fx, ha_y, ha_z, 0.1, 0.2, 0.3;
  ClassifiedForces out;
  ForceClassifier(0.0).Classify(w, out);
  return out;
}

TEST(IntentionDistinctionTest, JointOrientedWhenEveryForearmMajorForceIsBelowItsThreshold) {
  const IntentionDistinction idm(HandConfig());
  const IntentResult r = idm.Elbow(Forces(20.0, 20.0, 1.9, -4.9, 0.0, 0.0));
  EXPECT_EQ(r.intent, Intent::kJoint);
  EXPECT_EQ(r.k_c, 0.0);  // Strategy 2: tau_c^e = 0
}

TEST(IntentionDistinctionTest, JointOrientedWhenEveryUpperArmMajorForceIsBelowItsThreshold) {
  const IntentionDistinction idm(HandConfig());
  const IntentResult r = idm.Elbow(Forces(-2.9, 3.9, 20.0, 20.0, 0.0, 0.0));
  EXPECT_EQ(r.intent, Intent::kJoint);
  EXPECT_EQ(r.k_c, 0.0);
}

TEST(IntentionDistinctionTest, TargetOrientedWhenBothCuffsHaveAMajorForceAboveThreshold) {
  const IntentionDistinction idm(HandConfig());
  // UA (6, -8): |F| 10, a_s = 10 / 5 = 2. FA (-3, 4): |F_y| 3 >= 2, |F| 5, a_e = 5 / 10 = 0.5.
  // a_e / a_s = 0.25 < 1 -> p = -a_s / a_e + 1 = -3; k_c = (2/pi) arctan(2 * -3) + 1.
  const IntentResult r = idm.Elbow(Forces(6.0, -8.0, -3.0, 4.0, 0.0, 0.0));
  EXPECT_EQ(r.intent, Intent::kTarget);
  EXPECT_NEAR(r.a_proximal, 2.0, kTol);
  EXPECT_NEAR(r.a_distal, 0.5, kTol);
  EXPECT_NEAR(r.p, -3.0, kTol);
  EXPECT_NEAR(r.k_c, 2.0 / std::numbers::pi * std::atan(-6.0) + 1.0, kTol);
  // The forearm dominating: FA (0, 30): a_e = 3, a_e / a_s = 1.5 -> p = 0.5, k_c = 1.5.
  const IntentResult d = idm.Elbow(Forces(6.0, -8.0, 0.0, 30.0, 0.0, 0.0));
  EXPECT_EQ(d.intent, Intent::kTarget);
  EXPECT_NEAR(d.p, 0.5, kTol);
  EXPECT_NEAR(d.k_c, 1.5, kTol);
}

TEST(IntentionDistinctionTest, ComparesMagnitudesSoBothSignsCount) {
  const IntentionDistinction idm(HandConfig());
  EXPECT_EQ(idm.Elbow(Forces(-6.0, 8.0, 3.0, -4.0, 0.0, 0.0)).intent, Intent::kTarget);
  EXPECT_EQ(idm.Elbow(Forces(-6.0, -8.0, -3.0, -4.0, 0.0, 0.0)).intent, Intent::kTarget);
}

TEST(IntentionDistinctionTest, AForceExactlyAtItsThresholdIsNotBelowIt) {
  // The printed target branch uses F >= F_th: at the threshold the cuff counts as moving.
  const IntentionDistinction idm(HandConfig());
  EXPECT_EQ(idm.Elbow(Forces(3.0, 0.0, 0.0, 5.0, 0.0, 0.0)).intent, Intent::kTarget);
  EXPECT_EQ(idm.Elbow(Forces(2.999, 0.0, 0.0, 5.0, 0.0, 0.0)).intent, Intent::kJoint);
}

TEST(IntentionDistinctionTest, NonFiniteInputGivesNoIntentAndNoCoordination) {
  const IntentionDistinction idm(HandConfig());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const IntentResult& r : {idm.Elbow(Forces(nan, 8.0, 3.0, 4.0, 0.0, 0.0)),
                                idm.Elbow(Forces(6.0, 8.0, 3.0, nan, 0.0, 0.0)),
                                idm.Wrist(Forces(6.0, 8.0, 3.0, 4.0, nan, 3.0))}) {
    EXPECT_EQ(r.intent, Intent::kNone);
    EXPECT_EQ(r.k_c, 0.0);
  }
}

TEST(IntentionDistinctionTest, WristBranches) {
  const IntentionDistinction idm(HandConfig());
  // Hand below its thresholds (|0.9| < 1, |1.9| < 2): joint-oriented.
  EXPECT_EQ(idm.Wrist(Forces(6.0, 8.0, 3.0, 4.0, 0.9, 1.9)).intent, Intent::kJoint);
  // Hand above, forearm and upper arm both below: joint-oriented.
  EXPECT_EQ(idm.Wrist(Forces(1.0, 1.0, 1.0, 1.0, 3.0, 0.0)).intent, Intent::kJoint);
  // Hand above, only the forearm above (UA below): target-oriented with a_es = a_e + a_s.
  // HA (3, 0): a_w = 3 / 2 = 1.5; FA (-3, 4): a_e = 0.5; UA (0, 2.5): a_s = 2.5 / 5 = 0.5.
  // a_es = 1; a_w / a_es = 1.5 -> p = 0.5; k_c^w = (2/pi) arctan(0.5 * 0.5) + 1.
  const IntentResult r = idm.Wrist(Forces(0.0, 2.5, -3.0, 4.0, 3.0, 0.0));
  EXPECT_EQ(r.intent, Intent::kTarget);
  EXPECT_NEAR(r.a_distal, 1.5, kTol);
  EXPECT_NEAR(r.a_proximal, 1.0, kTol);
  EXPECT_NEAR(r.p, 0.5, kTol);
  EXPECT_NEAR(r.k_c, 2.0 / std::numbers::pi * std::atan(0.25) + 1.0, kTol);
  // Upper arm dominating: UA (30, 40): a_s = 10, a_es = 10.5, a_w / a_es < 1 ->
  // p = 1 - 10.5 / 1.5 = -6.
  const IntentResult s = idm.Wrist(Forces(30.0, 40.0, -3.0, 4.0, 3.0, 0.0));
  EXPECT_EQ(s.intent, Intent::kTarget);
  EXPECT_NEAR(s.p, -6.0, 1e-13);
  EXPECT_NEAR(s.k_c, 2.0 / std::numbers::pi * std::atan(-3.0) + 1.0, 1e-13);
}

TEST(CoordinationMechanismTest, TorqueIsTheSelectedJacobianTransposeOfTheScaledForces) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  const FcmConfig config = HandConfig();
  const CoordinationMechanism fcm(model, config);
  // Target-oriented at the elbow and at the wrist, F_x = 2.5 N at every cuff.
  const ClassifiedForces forces = Forces(6.0, -8.0, -3.0, 4.0, 3.0, -1.5, 2.5);
  const JointVector q = test::SamplePose();
  model::Data<kJoints> data;
  ForwardKinematics(model, data, q);
  FcmResult out;
  fcm.Compute(data, forces, out);
  ASSERT_EQ(out.elbow.intent, Intent::kTarget);
  ASSERT_EQ(out.wrist.intent, Intent::kTarget);

  // F_c by hand: UA [F_x, 0...]; FA and HA [F_x, F_y, F_z, 0, 0, 0] times k_c.
  Wrench fs = Wrench::Zero();
  fs(0) = 2.5;
  Wrench fe = Wrench::Zero();
  fe.head<3>() << 2.5, -3.0, 4.0;
  fe *= out.elbow.k_c;
  Wrench fw = Wrench::Zero();
  fw.head<3>() << 2.5, 3.0, -1.5;
  fw *= out.wrist.k_c;
  EXPECT_TRUE(out.f_c[0].isApprox(fs, 1e-15));
  EXPECT_TRUE(out.f_c[1].isApprox(fe, 1e-15));
  EXPECT_TRUE(out.f_c[2].isApprox(fw, 1e-15));

  // eq. tau_fcm: [E4; O5x4] tau^s + [O1x5; E5; O3x5] tau^e + [O1x8; E8] tau^w.
  const auto js = test::FiniteDifferenceJacobian(model, q, model.FrameIndex("ft_ua"),
                                                 model.Range("SC1", "SH2"));
  const auto je = test::FiniteDifferenceJacobian(model, q, model.FrameIndex("ft_fa"),
                                                 model.Range("SC2", "EL2"));
  const auto jw = test::FiniteDifferenceJacobian(model, q, model.FrameIndex("ft_ha"),
                                                 model.Range("SC2", "WR3"));
  Eigen::Matrix<double, 9, 4> ss = Eigen::Matrix<double, 9, 4>::Zero();
  ss.topRows<4>().setIdentity();
  Eigen::Matrix<double, 9, 5> se = Eigen::Matrix<double, 9, 5>::Zero();
  se.middleRows<5>(1).setIdentity();
  Eigen::Matrix<double, 9, 8> sw = Eigen::Matrix<double, 9, 8>::Zero();
  sw.bottomRows<8>().setIdentity();
  const JointVector expected =
      ss * (js.transpose() * fs) + se * (je.transpose() * fe) + sw * (jw.transpose() * fw);
  // Finite-difference Jacobian error ~1e-10 m per rad times |F| < 10 N: 1e-8 is 10x above.
  EXPECT_LT((out.tau_raw - expected).cwiseAbs().maxCoeff(), 1e-8) << out.tau_raw.transpose() << "\n"
                                                                  << expected.transpose();
  EXPECT_LT((out.tau - config.gain.cwiseProduct(expected)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(CoordinationMechanismTest, JointOrientedLeavesOnlyTheUpperArmsAxialForce) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  const CoordinationMechanism fcm(model, HandConfig());
  // Forearm and hand below their thresholds: no F_c^e, F_c^w; UA's uncoupled F_x stays.
  const ClassifiedForces forces = Forces(6.0, -8.0, 1.0, 1.0, 0.5, 0.5, 4.0);
  const JointVector q = test::SamplePose();
  model::Data<kJoints> data;
  ForwardKinematics(model, data, q);
  FcmResult out;
  fcm.Compute(data, forces, out);
  EXPECT_EQ(out.elbow.intent, Intent::kJoint);
  EXPECT_EQ(out.wrist.intent, Intent::kJoint);
  EXPECT_EQ(out.f_c[1], Wrench::Zero());
  EXPECT_EQ(out.f_c[2], Wrench::Zero());
  const auto js = test::FiniteDifferenceJacobian(model, q, model.FrameIndex("ft_ua"),
                                                 model.Range("SC1", "SH2"));
  Wrench fs = Wrench::Zero();
  fs(0) = 4.0;
  JointVector expected = JointVector::Zero();
  expected.head<4>() = js.transpose() * fs;
  EXPECT_LT((out.tau_raw - expected).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(out.tau_raw.tail<5>(), (Eigen::Matrix<double, 5, 1>::Zero()));
}

}  // namespace
}  // namespace exo::controller
