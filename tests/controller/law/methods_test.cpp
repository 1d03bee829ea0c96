// The five methods behind MakeControlLaw(): every field of ControlTerms written, tau_cmd =
// tau_com + tau_ft, each method's feedback against its definition, and no allocation in
// Compute()/Reset().

#include "exo/controller/law/methods.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "allocation_counter.hpp"
#include "exo/controller/law/binding_alignment.hpp"
#include "exo/controller/law/coordination.hpp"
#include "exo/controller/law/feed_forward.hpp"
#include "exo/model/dynamics.hpp"
#include "law_test_util.hpp"

namespace exo::controller {
namespace {

constexpr std::array<Method, 5> kMethods = {Method::kFeedForward, Method::kVirtualMass,
                                            Method::kBas, Method::kFcm, Method::kBasFcm};

/// A cycle's input at the sample pose with forces above every default IDM threshold.
ControlInput SampleInput() {
  ControlInput in;
  in.q = test::SamplePose();
  in.qd << 0.2, -0.1, 0.4, -0.3, 0.5, -0.6, 0.3, -0.2, 0.1;
  in.qdd << 1.0, -0.5, 2.0, -1.5, 2.5, -3.0, 1.5, -1.0, 0.5;
  in.wrench = {test::DistinctWrench(4.0), test::DistinctWrench(-3.0), test::DistinctWrench(2.0)};
  in.dt = 0.0125;
  return in;
}

/// Every field of `t` set to NaN, so a field Compute() forgets to write shows up.
ControlTerms Poisoned() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ControlTerms t;
  for (JointVector* v :
       {&t.tau_cmd, &t.tau_com, &t.tau_friction, &t.tau_gravity, &t.tau_ft, &t.tau_bas, &t.tau_fcm,
        &t.tau_inertia, &t.tau_coriolis, &t.tau_human, &t.tau_breakaway, &t.tau_net}) {
    v->setConstant(nan);
  }
  for (auto& c : t.k_f) c = {nan, nan};
  for (auto& c : t.k_t) c = {nan, nan};
  t.k_c_elbow = t.k_c_wrist = t.p_c_elbow = t.p_c_wrist = nan;
  t.intent_elbow = t.intent_wrist = 99;
  return t;
}

bool AllFinite(const ControlTerms& t) {
  bool ok = t.tau_cmd.allFinite() && t.tau_com.allFinite() && t.tau_friction.allFinite() &&
            t.tau_gravity.allFinite() && t.tau_ft.allFinite() && t.tau_bas.allFinite() &&
            t.tau_fcm.allFinite() && t.tau_inertia.allFinite() && t.tau_coriolis.allFinite() &&
            t.tau_human.allFinite() && t.tau_breakaway.allFinite() && t.tau_net.allFinite() &&
            std::isfinite(t.k_c_elbow) && std::isfinite(t.k_c_wrist) &&
            std::isfinite(t.p_c_elbow) && std::isfinite(t.p_c_wrist) && t.intent_elbow <= 2 &&
            t.intent_wrist <= 2;
  for (std::size_t c = 0; c < kCuffs; ++c) {
    for (std::size_t p = 0; p < 2; ++p) {
      ok = ok && std::isfinite(t.k_f[c][p]) && std::isfinite(t.k_t[c][p]);
    }
  }
  return ok;
}

TEST(ControlLawTest, EveryMethodWritesEveryFieldAndSendsFeedForwardPlusFeedback) {
  const ControlInput in = SampleInput();
  const DynamicsFeedForward feedforward(test::Exoskeleton(), test::DefaultConfig().feedforward);
  for (const Method m : kMethods) {
    // VMC's inertia part is its own rho (vmc.inertia_reduction) in place of s_M.
    FeedForwardTerms ff;
    model::Data<kJoints> data;
    JointVector tau_h;
    if (m == Method::kVirtualMass) {
      feedforward.Compute(in, data, ff, tau_h, test::DefaultConfig().vmc.inertia_reduction);
    } else {
      feedforward.Compute(in, data, ff, tau_h);
    }
    auto law = MakeControlLaw(m, test::DefaultConfig(), test::Exoskeleton());
    EXPECT_EQ(law->method(), m);
    law->Reset(in);
    ControlTerms t = Poisoned();
    law->Compute(in, t);
    EXPECT_TRUE(AllFinite(t)) << ToString(m);
    EXPECT_EQ(t.tau_cmd, t.tau_com + t.tau_ft) << ToString(m);
    EXPECT_EQ(t.tau_com, ff.total) << ToString(m);
    EXPECT_EQ(t.tau_gravity, ff.gravity) << ToString(m);
    EXPECT_EQ(t.tau_friction, ff.friction) << ToString(m);
    EXPECT_EQ(t.tau_inertia, ff.inertia) << ToString(m);
    EXPECT_EQ(t.tau_coriolis, ff.coriolis) << ToString(m);
    EXPECT_EQ(t.tau_human, tau_h) << ToString(m);
    EXPECT_EQ(t.tau_breakaway, ff.breakaway) << ToString(m);
    EXPECT_EQ(t.tau_net, ff.net) << ToString(m);
    EXPECT_GT(t.tau_inertia.norm(), 0.0) << ToString(m);  // s_M and rho are not 0 by default
    EXPECT_EQ(t.tau_ft.norm() > 0.0, m != Method::kVirtualMass) << ToString(m);
    const bool bas = m == Method::kBas || m == Method::kBasFcm;
    const bool fcm = m == Method::kFcm || m == Method::kBasFcm;
    EXPECT_EQ(t.tau_bas.isZero(0.0), !bas) << ToString(m);
    EXPECT_EQ(t.tau_fcm.isZero(0.0), !fcm) << ToString(m);
    EXPECT_EQ(t.k_t[0][0] != 0.0, bas) << ToString(m);
    EXPECT_EQ(t.intent_elbow != 0, fcm) << ToString(m);
    if (bas || fcm) {
      EXPECT_EQ(t.tau_ft, t.tau_bas + t.tau_fcm) << ToString(m);
    }
  }
}

TEST(ControlLawTest, BasFcmIsTheSumOfTheStrategiesComputedSeparatelyWithItsOwnGains) {
  // bas+fcm's own gains (bas_fcm.*), made unlike bas.gain and fcm.gain so that a law that took
  // the single strategies' gains would differ.
  ControlLawConfig config = test::DefaultConfig();
  config.bas_fcm.bas_gain = 0.5 * config.bas.gain;
  config.bas_fcm.fcm_gain = 1.5 * config.fcm.gain;
  const model::Model<kJoints>& model = test::Exoskeleton();
  const ControlInput in = SampleInput();
  auto law = MakeControlLaw(Method::kBasFcm, config, model);
  ControlTerms t;
  law->Compute(in, t);
  model::Data<kJoints> data;
  ForwardKinematics(model, data, in.q);
  ClassifiedForces classified;
  ForceClassifier(config.classifier.redundant_gain).Classify(in.wrench, classified);
  BasConfig bas_config = config.bas;
  bas_config.gain = config.bas_fcm.bas_gain;
  FcmConfig fcm_config = config.fcm;
  fcm_config.gain = config.bas_fcm.fcm_gain;
  BasResult bas;
  BindingAlignment(model, bas_config).Compute(data, classified, bas);
  FcmResult fcm;
  CoordinationMechanism(model, fcm_config).Compute(data, classified, fcm);
  // Same arithmetic on the same kinematics (ComputeDynamics' FK equals ForwardKinematics').
  EXPECT_LT((t.tau_bas - bas.tau).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((t.tau_fcm - fcm.tau).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(t.k_c_elbow, fcm.elbow.k_c);
  EXPECT_EQ(t.k_c_wrist, fcm.wrist.k_c);
  EXPECT_EQ(t.p_c_elbow, fcm.elbow.p);
  EXPECT_EQ(t.intent_elbow, static_cast<std::uint8_t>(fcm.elbow.intent));
  EXPECT_EQ(t.intent_wrist, static_cast<std::uint8_t>(fcm.wrist.intent));
  for (std::size_t c = 0; c < kCuffs; ++c) {
    EXPECT_EQ(t.k_f[c][0], bas.gains[c][0].k_f);
    EXPECT_EQ(t.k_t[c][1], bas.gains[c][1].k_t);
  }
}

TEST(ControlLawTest, FeedForwardMethodIsTheDecoupledJacobianTranspose) {
  const ControlLawConfig& config = test::DefaultConfig();
  const model::Model<kJoints>& model = test::Exoskeleton();
  const ControlInput in = SampleInput();
  auto law = MakeControlLaw(Method::kFeedForward, config, model);
  ControlTerms t;
  law->Compute(in, t);
  // UA -> SC1..SH2, FA -> EL1..EL2, HA -> WR1..WR3, full wrenches.
  const std::array<const char*, 3> frames = {"ft_ua", "ft_fa", "ft_ha"};
  const std::array<model::JointRange, 3> ranges = {
      model.Range("SC1", "SH2"), model.Range("EL1", "EL2"), model.Range("WR1", "WR3")};
  JointVector expected;
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const auto j =
        test::FiniteDifferenceJacobian(model, in.q, model.FrameIndex(frames[c]), ranges[c]);
    expected.segment(ranges[c].first, ranges[c].count) = j.transpose() * in.wrench[c];
  }
  // Finite-difference Jacobian error ~1e-10 times |w| < 20: 1e-8.
  EXPECT_LT((t.tau_ft - config.ff.gain.cwiseProduct(expected)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(ControlLawTest, VirtualMassFeedsTheWrenchBalanceAccelerationThroughTheInverseDynamics) {
  // tau_cmd = rho .* tau_net + h + g + f + b and no other force feedback (tau_ft = 0), with
  // tau_net = M qdd_hat the wrench balance; feedforward.inertia_scale is not used by VMC.
  ControlLawConfig config = test::DefaultConfig();
  const model::Model<kJoints>& model = test::Exoskeleton();
  config.vmc.inertia_reduction << 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.175;
  config.feedforward.inertia_scale = 0.1;  // ignored by VMC
  auto law = MakeControlLaw(Method::kVirtualMass, config, model);
  ControlInput in = SampleInput();
  in.tau_applied << 20.0, -10.0, 15.0, -5.0, 4.0, -3.0, 1.0, -0.5, 0.2;
  law->Reset(in);
  ControlTerms t = Poisoned();
  law->Compute(in, t);
  EXPECT_TRUE(AllFinite(t));
  EXPECT_EQ(t.tau_ft, JointVector::Zero());
  EXPECT_EQ(t.tau_inertia, config.vmc.inertia_reduction.cwiseProduct(t.tau_net));
  EXPECT_EQ(t.tau_cmd, t.tau_com);
  // tau_net from its definition: tau_applied + J^T w (finite-difference Jacobians) - h - g - f.
  JointVector tau_h = JointVector::Zero();
  const std::array<const char*, 3> frames = {"ft_ua", "ft_fa", "ft_ha"};
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const auto j = test::FiniteDifferenceJacobian(model, in.q, model.FrameIndex(frames[c]),
                                                  model.Range("SC1", "WR3"));
    tau_h += j.transpose() * in.wrench[c];
  }
  model::Data<kJoints> ref;
  const JointVector zero = JointVector::Zero();
  const JointVector h_plus_g = Rnea(model, ref, in.q, in.qd, zero);
  JointVector f;
  for (int i = 0; i < kJoints; ++i) {
    f(i) = SmoothedStribeckFriction(config.feedforward.friction[static_cast<std::size_t>(i)],
                                    in.qd(i));
  }
  // FD Jacobians ~1e-10 times |w| < 20 N: 1e-8 N m.
  EXPECT_LT((t.tau_human - tau_h).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((t.tau_net - (in.tau_applied + tau_h - h_plus_g - f)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(ControlLawTest, VirtualMassRendersTheReducedInertiaInClosedLoop) {
  // The loop through the drives: tau_applied = the last command. At a fixed state the inertia
  // part then obeys u_k = rho (u_{k-1} + tau_h + b) per joint and settles at
  // rho (tau_h + b) / (1 - rho): the balance (1 - rho) M qdd = tau_h + b, i.e. the person
  // accelerates an exoskeleton of inertia (1 - rho) M. Convergence factor rho per cycle:
  // 0.175^60 < 1e-45, so 60 cycles leave rounding only.
  ControlLawConfig config = test::DefaultConfig();
  const model::Model<kJoints>& model = test::Exoskeleton();
  config.vmc.inertia_reduction << 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.175;
  auto law = MakeControlLaw(Method::kVirtualMass, config, model);
  ControlInput in = SampleInput();
  ControlTerms t;
  law->Reset(in);
  for (int k = 0; k < 60; ++k) {
    law->Compute(in, t);
    in.tau_applied = t.tau_cmd;
  }
  const JointVector& rho = config.vmc.inertia_reduction;
  const JointVector expected =
      rho.cwiseProduct(t.tau_human + t.tau_breakaway).cwiseQuotient(JointVector::Ones() - rho);
  EXPECT_LT((t.tau_inertia - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(expected.cwiseAbs().minCoeff(), 1e-3);  // every joint is pushed
}

TEST(ControlLawTest, VirtualMassSurvivesNonFiniteForces) {
  const ControlLawConfig& config = test::DefaultConfig();
  auto law = MakeControlLaw(Method::kVirtualMass, config, test::Exoskeleton());
  ControlInput in = SampleInput();
  ControlTerms t;
  in.wrench[0](0) = std::numeric_limits<double>::quiet_NaN();
  law->Compute(in, t);
  EXPECT_EQ(t.tau_inertia, JointVector::Zero());  // no NaN through the acceleration feedback
  EXPECT_TRUE(t.tau_breakaway.allFinite());
  in.wrench[0](0) = 0.0;
  law->Compute(in, t);
  EXPECT_TRUE(AllFinite(t));
}

TEST(ControlLawTest, ComputeAndResetAllocateNothing) {
  for (const Method m : kMethods) {
    auto law = MakeControlLaw(m, test::DefaultConfig(), test::Exoskeleton());
    ControlInput in = SampleInput();
    ControlTerms t;
    law->Compute(in, t);  // warm-up outside the count
    const long before = exo::test::AllocationCount();
    for (int k = 0; k < 100; ++k) {
      in.q(k % kJoints) += 1e-3;
      in.wrench[static_cast<std::size_t>(k % 3)](k % 6) += 0.5;
      law->Compute(in, t);
      if (k % 10 == 0) law->Reset(in);
    }
    EXPECT_EQ(exo::test::AllocationCount() - before, 0) << ToString(m);
  }
}

}  // namespace
}  // namespace exo::controller
