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
  for (JointVector* v : {&t.tau_cmd, &t.tau_com, &t.tau_friction, &t.tau_gravity, &t.tau_ft,
                         &t.tau_bas, &t.tau_fcm, &t.tau_inertia, &t.tau_coriolis, &t.qd_virtual}) {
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
            t.qd_virtual.allFinite() && std::isfinite(t.k_c_elbow) && std::isfinite(t.k_c_wrist) &&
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
  FeedForwardTerms ff;
  model::Data<kJoints> data;
  DynamicsFeedForward(test::Exoskeleton(), test::DefaultConfig().feedforward).Compute(in, data, ff);
  for (const Method m : kMethods) {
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
    EXPECT_GT(t.tau_ft.norm(), 0.0) << ToString(m);
    const bool bas = m == Method::kBas || m == Method::kBasFcm;
    const bool fcm = m == Method::kFcm || m == Method::kBasFcm;
    EXPECT_EQ(t.tau_bas.isZero(0.0), !bas) << ToString(m);
    EXPECT_EQ(t.tau_fcm.isZero(0.0), !fcm) << ToString(m);
    EXPECT_EQ(t.k_t[0][0] != 0.0, bas) << ToString(m);
    EXPECT_EQ(t.intent_elbow != 0, fcm) << ToString(m);
    EXPECT_EQ(t.qd_virtual.isZero(0.0), m != Method::kVirtualMass) << ToString(m);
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

TEST(ControlLawTest, VirtualMassIntegratesTheStrapTorqueAndIsTracked) {
  ControlLawConfig config = test::DefaultConfig();
  const model::Model<kJoints>& model = test::Exoskeleton();
  config.vmc.max_velocity.setConstant(12.0);  // the largest allowed: no clamp in this test
  auto law = MakeControlLaw(Method::kVirtualMass, config, model);
  ControlInput in = SampleInput();
  in.qd.setZero();
  // A tenth of the sample's wrenches, so the steady virtual velocity stays below the clamp.
  for (Wrench& w : in.wrench) w *= 0.1;
  law->Reset(in);
  // tau_h = sum_i J_i^T F_i with the base-to-cuff Jacobians.
  JointVector tau_h = JointVector::Zero();
  const std::array<const char*, 3> frames = {"ft_ua", "ft_fa", "ft_ha"};
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const auto j = test::FiniteDifferenceJacobian(model, in.q, model.FrameIndex(frames[c]),
                                                  model.Range("SC1", "WR3"));
    tau_h += j.transpose() * in.wrench[c];
  }
  const VmcConfig& v = config.vmc;
  ControlTerms t;
  law->Compute(in, t);
  // One semi-implicit step from rest: qd_v = dt tau_h / (I_v + dt D_v).
  const JointVector first =
      (in.dt * tau_h).cwiseQuotient(v.virtual_inertia + in.dt * v.virtual_damping);
  EXPECT_LT((t.qd_virtual - first).cwiseAbs().maxCoeff(),
            1e-8 * in.dt / v.virtual_inertia.minCoeff());
  EXPECT_LT((t.tau_ft - v.tracking_gain.cwiseProduct(t.qd_virtual)).cwiseAbs().maxCoeff(), 1e-12);
  // Under a constant force it settles at tau_h / D_v (geometric convergence, factor
  // I_v / (I_v + dt D_v) per cycle; 4000 cycles leave < 1e-6 of the start for every joint).
  for (int k = 0; k < 4000; ++k) law->Compute(in, t);
  const JointVector steady = tau_h.cwiseQuotient(v.virtual_damping);
  ASSERT_LT(steady.cwiseAbs().maxCoeff(), config.vmc.max_velocity.minCoeff());
  EXPECT_LT(
      ((t.qd_virtual - steady).cwiseAbs().array() / (steady.cwiseAbs().array() + 1e-9)).maxCoeff(),
      1e-6);
  // The tracking law: tau_ft = K (qd_v - qd).
  in.qd.setConstant(0.1);
  law->Compute(in, t);
  EXPECT_LT((t.tau_ft - v.tracking_gain.cwiseProduct(t.qd_virtual - in.qd)).cwiseAbs().maxCoeff(),
            1e-12);
  // Reset starts the virtual mass at the measured velocity (within the clamp).
  in.qd << 0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5;
  law->Reset(in);
  in.wrench = {Wrench::Zero(), Wrench::Zero(), Wrench::Zero()};
  law->Compute(in, t);
  const JointVector decayed = v.virtual_inertia.cwiseProduct(in.qd).cwiseQuotient(
      v.virtual_inertia + in.dt * v.virtual_damping);
  EXPECT_LT((t.qd_virtual - decayed).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(ControlLawTest, VirtualVelocityIsClampedAndSurvivesNonFiniteForces) {
  const ControlLawConfig& config = test::DefaultConfig();
  auto law = MakeControlLaw(Method::kVirtualMass, config, test::Exoskeleton());
  ControlInput in = SampleInput();
  in.wrench[2] *= 1e4;  // huge push at the hand
  ControlTerms t;
  for (int k = 0; k < 200; ++k) law->Compute(in, t);
  EXPECT_LE((t.qd_virtual.cwiseAbs() - config.vmc.max_velocity).maxCoeff(), 0.0);
  const JointVector held = t.qd_virtual;
  in.wrench[0](0) = std::numeric_limits<double>::quiet_NaN();
  law->Compute(in, t);
  EXPECT_EQ(t.qd_virtual, held);  // not integrated: the state is not poisoned
  in.wrench[0](0) = 0.0;
  law->Compute(in, t);
  EXPECT_TRUE(t.qd_virtual.allFinite());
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
