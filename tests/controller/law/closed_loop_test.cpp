// Every method's default gains in closed loop with the exoskeleton model strapped to a fixed
// arm, at the paper's 80 Hz with the bench's one-cycle delay: the loop must settle. This is the
// stability argument for config/controller_law.yaml's gains (docs/control-law.md): force
// feedback through a stiff strap with a delay is the classic way such a loop goes unstable,
// and a fixed (infinitely stiff) arm is its worst case.
//
// Plant: exo::controller's Model<9> of the exoskeleton (the simulator builds its Bullet body
// from the same URDF), integrated by RK4 at 50 us; friction as exo::sim's drives (see
// PlantFriction), so the compensation's smoothed model differs from it as a real one would;
// straps as exo::sim's StrapModel: per-axis spring-dampers in the attachment frame at the cuff
// origin, stiffness 2 / 4.5 / 4.5 N/mm and 2 / 12 / 12 N m/rad, damping 20 N s/m and the defaults
// of sim/src/strap_model.cpp per strap; the attachment frames fixed where the cuffs are at the
// reference pose. Sensor readings are the strap wrench on the cuff in the ft_* frame about its
// origin (sim/src/ft_sensor_model.cpp), sampled at SYNC k; the command computed from them is
// applied from SYNC k+1 (clipped to the URDF effort, as the emulated drives do).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "exo/controller/law/feed_forward.hpp"
#include "exo/controller/law/methods.hpp"
#include "exo/model/dynamics.hpp"
#include "exo/support/config_error.hpp"
#include "law_test_util.hpp"

namespace exo::controller {
namespace {

struct Strap {
  int cuff = -1;
  int sensor = -1;
  Eigen::Isometry3d attachment = Eigen::Isometry3d::Identity();
  Eigen::Vector3d k_lin{2000.0, 4500.0, 4500.0};
  Eigen::Vector3d d_lin{20.0, 20.0, 20.0};
  Eigen::Vector3d k_ang{2.0, 12.0, 12.0};
  Eigen::Vector3d d_ang;
};

struct LoopResult {
  bool finite = true;
  double late_max_error = 0.0;     ///< max |q - q0| over the last second [rad]
  double late_max_velocity = 0.0;  ///< max |qd| over the last second [rad/s]
  double peak_force = 0.0;         ///< max |F| of any sensor over the run [N]
  double late_max_force = 0.0;     ///< max |F| of any sensor over the last second [N]
};

class StrappedExoskeleton {
 public:
  StrappedExoskeleton(const model::Model<kJoints>& model, const JointVector& q0,
                      const FeedForwardConfig& friction)
      : model_(model), friction_(friction) {
    const std::array<const char*, 3> cuffs = {"cuff_ua", "cuff_fa", "cuff_ha"};
    const std::array<const char*, 3> sensors = {"ft_ua", "ft_fa", "ft_ha"};
    const std::array<Eigen::Vector3d, 3> d_ang = {Eigen::Vector3d(0.02, 0.1, 0.1),
                                                  Eigen::Vector3d(0.01, 0.05, 0.05),
                                                  Eigen::Vector3d(0.005, 0.02, 0.02)};
    ForwardKinematics(model_, data_, q0);
    for (std::size_t c = 0; c < kCuffs; ++c) {
      straps_[c].cuff = model.FrameIndex(cuffs[c]);
      straps_[c].sensor = model.FrameIndex(sensors[c]);
      straps_[c].d_ang = d_ang[c];
      FramePlacement(model_, data_, straps_[c].cuff, straps_[c].attachment);
    }
  }

  /// Strap torque on the joints and the three sensor readings at (q, qd).
  void Straps(const JointVector& q, const JointVector& qd, JointVector& tau,
              std::array<Wrench, kCuffs>& reading) {
    ForwardKinematics(model_, data_, q);
    tau.setZero();
    for (std::size_t c = 0; c < kCuffs; ++c) {
      const Strap& s = straps_[c];
      Eigen::Isometry3d cuff;
      Eigen::Isometry3d sensor;
      FramePlacement(model_, data_, s.cuff, cuff);
      FramePlacement(model_, data_, s.sensor, sensor);
      Eigen::Matrix<double, 6, kJoints> j;
      FrameJacobian(model_, data_, s.cuff, model::JointRange{0, kJoints},
                    model::ReferenceFrame::kWorldAligned, j);
      const Eigen::Matrix<double, 6, 1> twist = j * qd;
      const Eigen::Matrix3d ra = s.attachment.linear();
      const Eigen::Vector3d d = ra.transpose() * (cuff.translation() - s.attachment.translation());
      const Eigen::AngleAxisd aa(ra.transpose() * cuff.linear());
      const Eigen::Vector3d r = aa.angle() * aa.axis();
      const Eigen::Vector3d v = ra.transpose() * twist.head<3>();
      const Eigen::Vector3d w = ra.transpose() * twist.tail<3>();
      const Eigen::Vector3d f =
          ra * (-(s.k_lin.cwiseProduct(d)) - s.d_lin.cwiseProduct(v));  // on the cuff, world
      const Eigen::Vector3d t = ra * (-(s.k_ang.cwiseProduct(r)) - s.d_ang.cwiseProduct(w));
      Wrench world;
      world << f, t;
      tau.noalias() += j.transpose() * world;
      const Eigen::Matrix3d rs = sensor.linear().transpose();
      reading[c] << rs * f, rs * (t + (cuff.translation() - sensor.translation()).cross(f));
    }
  }

  /// exo::sim's drive friction (sim/src/joint_drive_model.cpp: f_c + (f_s - f_c)
  /// exp(-(v/v_s)^2) against the motion, plus b v) with the sign smoothed by tanh(v / 5 mrad/s)
  /// for the integrator (the simulator's stiction is a constraint; this is the steepest
  /// smooth stand-in RK4 at 50 us integrates on the 3e-4 kg m^2 wrist links). Parameters from
  /// the friction configuration, whose f_c, f_s, b equal the simulator's.
  double PlantFriction(int i, double v) const {
    const FrictionParameters& p = friction_.friction[static_cast<std::size_t>(i)];
    const double x = v / 0.05;
    return std::tanh(v / 0.005) * (p.coulomb + (p.stiction - p.coulomb) * std::exp(-x * x)) +
           p.viscous * v;
  }

  /// qdd under `applied` [N m] plus straps and friction.
  JointVector Acceleration(const JointVector& q, const JointVector& qd,
                           const JointVector& applied) {
    JointVector tau_strap;
    std::array<Wrench, kCuffs> unused;
    Straps(q, qd, tau_strap, unused);
    JointVector tau = applied + tau_strap;
    for (int i = 0; i < kJoints; ++i) tau(i) -= PlantFriction(i, qd(i));
    return ForwardDynamics(model_, dyn_, q, qd, tau);
  }

 private:
  const model::Model<kJoints>& model_;
  FeedForwardConfig friction_;
  model::Data<kJoints> data_;
  model::Data<kJoints> dyn_;
  std::array<Strap, kCuffs> straps_;
};

/// Reference pose: arm half raised, elbow bent, wrist off neutral.
JointVector ReferencePose() {
  JointVector q;
  q << 0.1, 0.05, 0.5, 0.3, -0.3, 1.0, 0.2, -0.2, 0.1;
  return q;
}

LoopResult RunLoop(Method method, const ControlLawConfig& config, double seconds,
                   double offset_rad) {
  const model::Model<kJoints>& model = test::Exoskeleton();
  const JointVector q0 = ReferencePose();
  StrappedExoskeleton plant(model, q0, config.feedforward);
  auto law = MakeControlLaw(method, config, model);
  constexpr double kCycle = 0.0125;
  constexpr int kSubSteps = 250;
  constexpr double h = kCycle / kSubSteps;
  JointVector q = q0 + JointVector::Constant(offset_rad);
  JointVector qd = JointVector::Zero();
  JointVector qd_last = qd;
  JointVector applied = JointVector::Zero();  // drives start at zero torque
  const int cycles = static_cast<int>(seconds / kCycle);
  const int late = cycles - static_cast<int>(1.0 / kCycle);
  LoopResult result;
  ControlInput in;
  ControlTerms terms;
  in.dt = kCycle;
  for (int k = 0; k < cycles; ++k) {
    // SYNC k: the drives sample q, qd; the sensors the strap wrench.
    JointVector unused;
    plant.Straps(q, qd, unused, in.wrench);
    in.q = q;
    in.qd = qd;
    in.qdd = (qd - qd_last) / kCycle;
    qd_last = qd;
    in.tau_applied = applied;  // latched at this SYNC: the command of cycle k-1
    for (const Wrench& w : in.wrench) {
      result.peak_force = std::max(result.peak_force, w.head<3>().norm());
      if (k >= late) result.late_max_force = std::max(result.late_max_force, w.head<3>().norm());
    }
    if (k == 0) law->Reset(in);
    law->Compute(in, terms);
    // Physics over [k, k+1) with the command latched at SYNC k (computed in cycle k-1).
    for (int s = 0; s < kSubSteps; ++s) {
      const JointVector a1 = plant.Acceleration(q, qd, applied);
      const JointVector q2 = q + 0.5 * h * qd, v2 = qd + 0.5 * h * a1;
      const JointVector a2 = plant.Acceleration(q2, v2, applied);
      const JointVector q3 = q + 0.5 * h * v2, v3 = qd + 0.5 * h * a2;
      const JointVector a3 = plant.Acceleration(q3, v3, applied);
      const JointVector q4 = q + h * v3, v4 = qd + h * a3;
      const JointVector a4 = plant.Acceleration(q4, v4, applied);
      q += h / 6.0 * (qd + 2.0 * v2 + 2.0 * v3 + v4);
      qd += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    applied = terms.tau_cmd.cwiseMax(-model.effort_limit()).cwiseMin(model.effort_limit());
    if (!q.allFinite() || !qd.allFinite()) {
      result.finite = false;
      return result;
    }
    if (k >= late) {
      result.late_max_error = std::max(result.late_max_error, (q - q0).cwiseAbs().maxCoeff());
      result.late_max_velocity = std::max(result.late_max_velocity, qd.cwiseAbs().maxCoeff());
    }
  }
  return result;
}

class ClosedLoopTest : public ::testing::TestWithParam<Method> {};

/// Settled: the motion has stopped (last second below 10 mrad/s) and the strap forces have
/// decayed below 8 N, a sixth of the 48 N at the start (friction holds a few newtons in the
/// straps' soft directions). The diverging runs of the gain sweep in docs/control-law.md ended
/// above 38 N and 6 rad/s.
bool Settled(const LoopResult& r) {
  return r.finite && r.late_max_velocity < 1e-2 && r.late_max_force < 8.0;
}

/// `config` with every force-feedback gain of every method multiplied by `factor` (VMC's: its
/// inertia reduction rho) and the inertia feed-forward s_M set to `inertia_scale`.
ControlLawConfig ScaledGains(ControlLawConfig config, double factor, double inertia_scale) {
  config.ff.gain *= factor;
  config.bas.gain *= factor;
  config.fcm.gain *= factor;
  config.bas_fcm.bas_gain *= factor;
  config.bas_fcm.fcm_gain *= factor;
  config.vmc.inertia_reduction *= factor;
  config.feedforward.inertia_scale = inertia_scale;
  return config;
}

/// The repository's law with its fixed-arm force-feedback gains (ff 0.3, bas 0.2, fcm 0.1,
/// bas+fcm 0.2 + 0.1, rho 0.08): about half of each method's limit against this fixed arm, set
/// explicitly so that the test keeps its meaning when the committed gains change. The bound
/// scripts/tune-gains finds on the strapped person (docs/control-law.md "Tuning") diverges here
/// (TheTuningsStabilityBoundAloneNeedsThePersonsCompliance); the committed gains, below it,
/// settle (CommittedGainsSettleAgainstAFixedArm).
ControlLawConfig FixedArmGains() {
  ControlLawConfig c = test::DefaultConfig();
  c.ff.gain.setConstant(0.3);
  c.bas.gain.setConstant(0.2);
  c.fcm.gain.setConstant(0.1);
  c.bas_fcm.bas_gain.setConstant(0.2);
  c.bas_fcm.fcm_gain.setConstant(0.1);
  c.vmc.inertia_reduction.setConstant(0.08);
  return c;
}

TEST(ClosedLoopHarnessTest, TheTuningsStabilityBoundAloneNeedsThePersonsCompliance) {
  // ff at the bound of scripts/tune-gains (k_c / 2 per group on the strapped person,
  // config/tuned_gains.json: shoulder 0.525, elbow 1.05, wrist 0.438), the gains the procedure
  // would take without its performance term, against a rigid arm diverge: a wall is stiffer than
  // any wearer the procedure has (its stiffest, joint impedance x 5). The committed gains, at
  // the performance term's fraction of that bound, settle (CommittedGainsSettle... below). If
  // this starts to settle, the tuning's plant and the fixed arm have come together and
  // docs/control-law.md "What the tuning does not cover" must say so.
  ControlLawConfig bound = test::DefaultConfig();
  bound.ff.gain << 0.525, 0.525, 0.525, 0.525, 1.05, 1.05, 0.438, 0.438, 0.438;
  const LoopResult r = RunLoop(Method::kFeedForward, bound, 3.0, 0.01);
  EXPECT_FALSE(Settled(r)) << "late |qd| " << r.late_max_velocity << " rad/s";
}

TEST_P(ClosedLoopTest, CommittedGainsSettleAgainstAFixedArm) {
  // config/controller_law.yaml as committed (scripts/tune-gains' choice on the strapped person,
  // docs/control-law.md "Tuning"): also against the rigid arm, beyond the procedure's
  // stiffest wearer, the loop settles.
  const Method m = GetParam();
  const LoopResult r = RunLoop(m, test::DefaultConfig(), 3.0, 0.01);
  EXPECT_TRUE(Settled(r)) << ToString(m) << ": finite " << r.finite << ", late |qd| "
                          << r.late_max_velocity << " rad/s, late |F| " << r.late_max_force << " N";
}

TEST_P(ClosedLoopTest, FixedArmGainsAndTwiceThemSettleAgainstAFixedArmAt80HzWithOneCycleDelay) {
  // The defaults; twice the force-feedback gains (ff at 0.6 is the boundary of the gain sweep
  // itself, so with the inertia term off: the force-gain criterion of before issue 17); twice
  // the inertia scale s_M with the default gains. Doubling both diverges (ff x2 with any
  // s_M >= 0.025, docs/control-law.md): the ranges bound each key alone.
  const Method m = GetParam();
  const double s_m = FixedArmGains().feedforward.inertia_scale;
  for (const auto& [factor, inertia] :
       std::array<std::pair<double, double>, 3>{{{1.0, s_m}, {2.0, 0.0}, {1.0, 2.0 * s_m}}}) {
    // 0.01 rad on every joint: strap forces up to 48 N at the start (the BAS's non-linear
    // range); 3 s is several time constants of the slowest strap mode's damping.
    const LoopResult r = RunLoop(m, ScaledGains(FixedArmGains(), factor, inertia), 3.0, 0.01);
    EXPECT_TRUE(Settled(r)) << ToString(m) << " x" << factor << ", s_M " << inertia << ": finite "
                            << r.finite << ", late |qd| " << r.late_max_velocity
                            << " rad/s, late |F| " << r.late_max_force << " N";
  }
}

std::string MethodName(const ::testing::TestParamInfo<Method>& p) {
  return p.param == Method::kBasFcm ? std::string("bas_fcm") : std::string(ToString(p.param));
}

INSTANTIATE_TEST_SUITE_P(AllMethods, ClosedLoopTest,
                         ::testing::Values(Method::kFeedForward, Method::kVirtualMass, Method::kBas,
                                           Method::kFcm, Method::kBasFcm),
                         MethodName);

TEST(ClosedLoopHarnessTest, DetectsTheDelayInstabilityOfAHighForceGain) {
  // BAS + FCM with both gains at the largest value the loader accepts for each
  // (bas_fcm.bas_gain 0.6, bas_fcm.fcm_gain 0.3) must fail the settle criterion: proof that the
  // harness sees the instability the default gains avoid, and that the per-key ranges do not
  // bound a combination.
  ControlLawConfig config = test::DefaultConfig();
  config.bas_fcm.bas_gain.setConstant(0.6);
  config.bas_fcm.fcm_gain.setConstant(0.3);
  const LoopResult r = RunLoop(Method::kBasFcm, config, 3.0, 0.01);
  EXPECT_FALSE(Settled(r));
}

TEST(ClosedLoopHarnessTest, InertiaTermsSettleAtTheirRangesBoundWithDefaultGains) {
  // The ranges' bounds are the sweep's largest settling values (docs/control-law.md "The
  // acceleration estimate": every method settled at s_M = 0.1 with the fixed-arm gains, ff and
  // bas+fcm diverged at 0.125; VMC settled at rho = 0.175 and failed at 0.19).
  for (const Method m : {Method::kFeedForward, Method::kBas, Method::kFcm, Method::kBasFcm}) {
    ControlLawConfig config = FixedArmGains();
    config.feedforward.inertia_scale = 0.1;
    const LoopResult r = RunLoop(m, config, 3.0, 0.01);
    EXPECT_TRUE(Settled(r)) << ToString(m) << ": late |qd| " << r.late_max_velocity
                            << " rad/s, late |F| " << r.late_max_force << " N";
  }
  ControlLawConfig vmc = FixedArmGains();
  vmc.vmc.inertia_reduction.setConstant(0.175);
  EXPECT_TRUE(Settled(RunLoop(Method::kVirtualMass, vmc, 3.0, 0.01)));
}

TEST(ClosedLoopHarnessTest, GainsAboveTheirRangeAreRefused) {
  // ff 6 is beyond the bound of 5 (above every stability boundary scripts/tune-gains found,
  // docs/control-law.md "Tuning"): the factory refuses it.
  ControlLawConfig config = test::DefaultConfig();
  config.ff.gain.setConstant(6.0);
  EXPECT_THROW((void)MakeControlLaw(Method::kFeedForward, config, test::Exoskeleton()),
               support::ConfigError);
  // s_M = 0.125 diverged with ff's and bas+fcm's default gains; rho = 0.95 leaves the
  // exoskeleton a twentieth of its inertia, beyond the bound of 0.9.
  ControlLawConfig inertia = test::DefaultConfig();
  inertia.feedforward.inertia_scale = 0.125;
  EXPECT_THROW((void)MakeControlLaw(Method::kBasFcm, inertia, test::Exoskeleton()),
               support::ConfigError);
  ControlLawConfig vmc = test::DefaultConfig();
  vmc.vmc.inertia_reduction.setConstant(0.95);
  EXPECT_THROW((void)MakeControlLaw(Method::kVirtualMass, vmc, test::Exoskeleton()),
               support::ConfigError);
}

}  // namespace
}  // namespace exo::controller
