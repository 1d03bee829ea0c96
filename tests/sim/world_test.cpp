// SimWorld and JointDriveModel: energy conservation of the unactuated exoskeleton, stiction
// below and breakaway above the friction torque, the human torque hook, hard stops, encoder.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "sim_test_util.hpp"

namespace exo::sim {
namespace {

using test::Model9;
using test::Vector9;

// A raised pose inside every limit: shoulder girdle elevated, arm forward and out, elbow bent.
constexpr std::array<double, 9> kRaised = {0.6, 0.3, 1.2, 0.9, -0.8, 1.2, 0.5, 0.6, 0.3};

SceneParams Frictionless() {
  SceneParams p;
  p.world.friction = false;
  return p;
}

struct EnergyRun {
  double max_deviation = 0.0;    // max |E(t) - E(0)| over the smooth window [J]
  double max_gain = 0.0;         // max E(t) - E(0) over the whole run [J]
  double final_change = 0.0;     // E(T) - E(0) [J]
  double swing = 0.0;            // max |PE(t) - PE(0)| as the energy scale [J]
  double smooth_swing = 0.0;     // the same over the smooth window [J]
  double smooth_s = 0.0;         // end of the smooth window [s]
  double max_speed = 0.0;        // largest joint speed of the run [rad/s]
  double bullet_vs_model = 0.0;  // max |E_bullet - E_model| [J]
};

// The energy test's start: raised by about 30 degrees at the shoulder units, elbow bent.
constexpr std::array<double, 9> kSwingStart = {0.3, 0.1, 0.5, 0.4, -0.3, 0.8, 0.2, 0.3, 0.1};

/// Mechanical energy [J] from Bullet's own state (link-frame COM velocities and principal
/// inertias), the check on the reference: sum m v^2 / 2 + w^T I w / 2 + m g z.
double BulletEnergy(const BodyKinematics& kin) {
  const btMultiBody& mb = kin.body().multibody();
  double e = 0.0;
  for (int i = 0; i < mb.getNumLinks(); ++i) {
    const LinkMotion& m = kin.link(i);
    const btVector3 w = m.com_pose.getBasis().transpose() * m.angular;
    e += 0.5 * mb.getLinkMass(i) * m.linear.length2() + 0.5 * (mb.getLinkInertia(i) * w).dot(w) +
         mb.getLinkMass(i) * 9.81 * m.com_pose.getOrigin().z();
  }
  return e;
}

/// The frictionless, unactuated exoskeleton released at rest from `start`. The smooth window
/// lasts until a joint first reaches a hard stop or the 12 rad/s velocity limit of the drives.
EnergyRun RunEnergy(double sub_step, double seconds, bool limits,
                    const std::array<double, 9>& start) {
  SceneParams p = Frictionless();
  p.world.sub_step_s = sub_step;
  p.world.joint_limits = limits;
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  const Model9 model = Model9::FromUrdf(*test::ExoUrdf(), "exoskeleton");
  model::Data<9> data;
  EXPECT_TRUE(world.SetExoState(start, std::array<double, 9>{}));
  Vector9 q, v;
  test::ReadState(world.exo(), model, q, v);
  const double e0 = test::MechanicalEnergy(model, data, q, v);
  const double pe0 = test::MechanicalEnergy(model, data, q, Vector9::Zero());
  EnergyRun run;
  bool smooth = true;
  const int steps = static_cast<int>(std::lround(seconds / sub_step));
  for (int k = 0; k < steps; ++k) {
    world.Step(1);
    test::ReadState(world.exo(), model, q, v);
    const double e = test::MechanicalEnergy(model, data, q, v);
    for (int j = 0; j < 9; ++j) {
      const auto& lim = test::ExoUrdf()->getJoint(model.joint_name(j))->limits;
      if (q(j) <= lim->lower || q(j) >= lim->upper || std::abs(v(j)) >= lim->velocity) {
        smooth = false;
      }
    }
    if (smooth) {
      run.smooth_s = world.time_s();
      run.max_deviation = std::max(run.max_deviation, std::abs(e - e0));
      run.smooth_swing =
          std::max(run.smooth_swing,
                   std::abs(test::MechanicalEnergy(model, data, q, Vector9::Zero()) - pe0));
    }
    run.max_gain = std::max(run.max_gain, e - e0);
    run.max_speed = std::max(run.max_speed, v.cwiseAbs().maxCoeff());
    run.bullet_vs_model =
        std::max(run.bullet_vs_model, std::abs(BulletEnergy(world.exo_kinematics()) - e));
    run.swing = std::max(run.swing,
                         std::abs(test::MechanicalEnergy(model, data, q, Vector9::Zero()) - pe0));
    run.final_change = e - e0;
  }
  return run;
}

// Why the energy rose in the earlier version of this test (limits off, 5 s): released without
// hard stops the frictionless chain folds through its stops and whips, joint speeds reach
// 120-190 rad/s (15x the drives' 12 rad/s) in the light wrist links, 0.1-0.2 rad per step;
// semi-implicit Euler's truncation error there gained 36 J at 1 ms, 5.2 J at 0.5 ms, 4.7 J at
// 0.25 ms, 1.5 J at 0.125 ms. The same scheme on exo::controller's independent model gains as
// much (diverges at 1 ms, 3.1 J at 0.25 ms) while RK4 on it holds 3.6e-5 J, and Bullet's own
// link-sum energy equals the model's to 2e-13 J: the model is conservative and the energy
// measure right; the gain is the first-order integrator outside the device's envelope, not an
// instability of Bullet inside it. So the test checks (1) the energy measure, (2) conservation
// in the smooth window (no stop touched, every joint below its velocity limit) with first-order
// convergence, and (3) with the hard stops the device has, no gain at all over 5 s.
TEST(SimWorldTest, UnactuatedExoskeletonConservesEnergy) {
  const EnergyRun ms = RunEnergy(1e-3, 5.0, true, kSwingStart);
  const EnergyRun half = RunEnergy(5e-4, 5.0, true, kSwingStart);
  const EnergyRun quarter = RunEnergy(2.5e-4, 5.0, true, kSwingStart);
  const EnergyRun raised = RunEnergy(1e-3, 5.0, true, kRaised);
  for (const auto& [name, r] :
       {std::pair{"1 ms", ms}, std::pair{"0.5 ms", half}, std::pair{"0.25 ms", quarter},
        std::pair{"1 ms from kRaised", raised}}) {
    std::printf(
        "%s: smooth window %.3f s, swing there %.3f J, max |dE| there %.3g J; 5 s with stops: max "
        "gain %.3g J, final "
        "%.3g J, swing %.3f J, max speed %.1f rad/s; |E_bullet - E_model| %.2g J\n",
        name, r.smooth_s, r.smooth_swing, r.max_deviation, r.max_gain, r.final_change, r.swing,
        r.max_speed, r.bullet_vs_model);
  }
  ASSERT_GT(ms.swing, 1.0);     // it really swings (several joules move between PE and KE)
  ASSERT_GT(ms.smooth_s, 0.1);  // and the smooth window is long enough to say something
  // (1) The measure: two independent energies (Bullet's link sums, exo::controller's CRBA and
  // FK) agree to round-off on every step (measured 4e-14 J); 1e-9 J leaves room for it.
  EXPECT_LT(ms.bullet_vs_model, 1e-9);
  // (2) Smooth window: semi-implicit Euler in (q, qd) with configuration-dependent M(q) is not
  // symplectic, so its energy error is O(dt) per unit time. Bound: 1 % of the energy exchanged
  // at 1 ms (measured 0.050 J of 9.8 J exchanged there, 0.5 %), and halving the step must shrink
  // it at least by 1.6 (first order gives 2; measured 2.0 and 2.0).
  EXPECT_LT(ms.max_deviation, 0.01 * ms.smooth_swing);
  EXPECT_LT(half.max_deviation, ms.max_deviation / 1.6);
  EXPECT_LT(quarter.max_deviation, half.max_deviation / 1.6);
  // (3) With the hard stops (inelastic, they only remove energy): never more than 0.5 % of the
  // exchanged energy above the start, from either pose, at 1 ms (measured 0 J: every stop hit
  // removes energy, and in between the error stays at the smooth window's O(dt) level).
  EXPECT_LT(ms.max_gain, 0.005 * ms.swing);
  EXPECT_LT(raised.max_gain, 0.005 * raised.swing);
}

// A small swing about the hanging pose: the shoulder's two pendulum joints SH1 (flexion) and
// SH2 (abduction) swing, every other joint is held at zero.
constexpr std::array<bool, 9> kSwinging = {false, false, true,  true, false,
                                           false, false, false, false};
constexpr double kSwingAmplitude = 0.1;  // initial offset of SH1 and SH2 from equilibrium [rad]

/// The hanging pose: the other joints at zero, SH1 and SH2 where gravity is in equilibrium
/// (g(q) = 0 on them, Newton's method on exo::controller's gravity torques). Not the zero pose:
/// the exoskeleton's links carry their motors off the arm's axis.
Vector9 HangingPose(const Model9& model) {
  model::Data<9> data;
  Vector9 q = Vector9::Zero();
  for (int it = 0; it < 30; ++it) {
    const Vector9 g = model::Gravity(model, data, q);
    Eigen::Matrix2d jac;
    for (int c = 0; c < 2; ++c) {
      Vector9 dq = Vector9::Zero();
      dq(2 + c) = 1e-6;
      const Vector9 plus = model::Gravity(model, data, Vector9(q + dq));
      const Vector9 minus = model::Gravity(model, data, Vector9(q - dq));
      jac.col(c) = (plus - minus).segment<2>(2) / 2e-6;
    }
    q.segment<2>(2) -= jac.inverse() * g.segment<2>(2);
  }
  return q;
}

// The long check the 5 s release above cannot give (its smooth window ends at the first stop,
// 0.2-0.3 s in): 10 s of a small swing about the hanging pose at 1 ms, no command, the hard
// stops on but never touched. The swinging joints SH1 and SH2 are frictionless; the others are
// held by a stiction no load here reaches (only SH1 and SH2 are pendulums in equilibrium near
// the zero pose; released, SC1, WR2 and EL1 fall or drift to their stops). Semi-implicit Euler
// on an oscillator does not drift: its energy error oscillates with the motion at O(dt)
// amplitude instead of growing, so the error of the last seconds must be no larger than that
// of the first (no secular gain or loss), and the whole error stays a small part of the energy
// exchanged.
TEST(SimWorldTest, SmallSwingAboutTheHangingPoseKeepsItsEnergyForTenSeconds) {
  constexpr double kDtS = 1e-3;
  constexpr double kSeconds = 10.0;
  SceneParams p;
  const Model9 model = Model9::FromUrdf(*test::ExoUrdf(), "exoskeleton");
  for (int j = 0; j < 9; ++j) {
    JointDriveParams d =
        DefaultJointDriveParams(test::ExoUrdf()->getJoint(model.joint_name(j))->limits->effort);
    // Swinging joints frictionless; the others held by a stiction no load here reaches (a
    // stuck joint does no work, so the held joints take no energy in or out).
    const double f = kSwinging[static_cast<std::size_t>(j)] ? 0.0 : 1000.0;
    d.friction = FrictionParams{f, f, 0.0, d.friction.stribeck_velocity};
    p.drives.push_back(d);
  }
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  model::Data<9> data;
  const Vector9 rest = HangingPose(model);
  std::array<double, 9> start{};
  for (int j = 0; j < 9; ++j) {
    start[static_cast<std::size_t>(j)] =
        rest(j) + (kSwinging[static_cast<std::size_t>(j)] ? kSwingAmplitude : 0.0);
  }
  EXPECT_TRUE(world.SetExoState(start, std::array<double, 9>{}));
  Vector9 q, v;
  test::ReadState(world.exo(), model, q, v);
  const double e0 = test::MechanicalEnergy(model, data, q, v);
  const double pe0 = e0;       // released at rest
  double swing = 0.0;          // max |PE(t) - PE(0)|: the energy exchanged [J]
  double first_max = 0.0;      // max |E - E0| over the first 2 s [J]
  double last_max = 0.0;       // over the last 2 s [J]
  double max_dev = 0.0;        // over the whole run [J]
  double first_mean = 0.0;     // mean E - E0 over the first 2 s [J]
  double last_mean = 0.0;      // over the last 2 s [J]
  double margin = 1e9;         // smallest distance of any joint to a stop [rad]
  double max_speed_ratio = 0;  // largest |qd| / velocity limit
  int stop_rows = 0;           // most stop rows the joint solver had in any step
  double held_travel = 0.0;    // largest |q - q(0)| of a held joint [rad]
  const int steps = static_cast<int>(std::lround(kSeconds / kDtS));
  const int window = static_cast<int>(std::lround(2.0 / kDtS));
  for (int k = 1; k <= steps; ++k) {
    world.Step(1);
    stop_rows = std::max(stop_rows, world.exo_solver().last_stop_rows());
    test::ReadState(world.exo(), model, q, v);
    const double de = test::MechanicalEnergy(model, data, q, v) - e0;
    swing =
        std::max(swing, std::abs(test::MechanicalEnergy(model, data, q, Vector9::Zero()) - pe0));
    max_dev = std::max(max_dev, std::abs(de));
    if (k <= window) {
      first_max = std::max(first_max, std::abs(de));
      first_mean += de / window;
    }
    if (k > steps - window) {
      last_max = std::max(last_max, std::abs(de));
      last_mean += de / window;
    }
    for (int j = 0; j < 9; ++j) {
      const auto& lim = test::ExoUrdf()->getJoint(model.joint_name(j))->limits;
      margin = std::min({margin, q(j) - lim->lower, lim->upper - q(j)});
      max_speed_ratio = std::max(max_speed_ratio, std::abs(v(j)) / lim->velocity);
      if (!kSwinging[static_cast<std::size_t>(j)]) {
        held_travel = std::max(held_travel, std::abs(q(j) - start[static_cast<std::size_t>(j)]));
      }
    }
  }
  std::printf(
      "small swing, 10 s at 1 ms: exchanged %.4f J, max |dE| %.3g J (first 2 s %.3g J, last 2 s "
      "%.3g J), mean dE first 2 s %.3g J, last 2 s %.3g J; closest stop %.3f rad, max speed "
      "%.3f of the limit; stop rows %d; held joints moved %.2g rad\n",
      swing, max_dev, first_max, last_max, first_mean, last_mean, margin, max_speed_ratio,
      stop_rows, held_travel);
  std::printf("  hanging pose SH1 %.4f SH2 %.4f rad, |g| there %.2g N m\n", rest(2), rest(3),
              model::Gravity(model, data, rest).segment<2>(2).norm());
  ASSERT_GT(swing, 0.1);  // it really swings
  // Never near a stop or a velocity limit (the run is the smooth case throughout).
  ASSERT_GT(margin, 0.05);
  ASSERT_LT(max_speed_ratio, 0.5);
  ASSERT_EQ(stop_rows, 0);
  // The held joints stay put (measured 1.3e-19 rad), so they exchange no work with the swing.
  ASSERT_LT(held_travel, 1e-12);
  // Measured at 1 ms: 0.110 J exchanged, max |E - E0| 3.4e-4 J (0.31 %), 2.7e-4 J in the
  // first 2 s and 3.4e-4 J in the last 2 s (the two modes' beat modulates the envelope), mean
  // E - E0 -1.1e-6 J over the first 2 s and 9.2e-5 J over the last 2 s. Bounds about 2x those:
  // 0.6 % of the exchanged energy at any time, the last seconds' envelope at most 2x the first
  // seconds', their means within 0.2 % of the exchanged energy. For scale, explicit Euler at
  // the same step gains a factor 1 + (w dt)^2 per step, exp(0.01 w^2) in 10 s: 9 % or more for
  // any pendulum frequency w >= 3 rad/s (an arm-sized pendulum), so losing the semi-implicit
  // update (or any energy leak of the stepping) fails by far.
  EXPECT_LT(max_dev, 0.006 * swing);
  EXPECT_LT(last_max, 2.0 * first_max);
  EXPECT_LT(std::abs(last_mean - first_mean), 0.002 * swing);
}

/// Runs the exoskeleton without gravity, every joint at rest in kRaised, a constant torque
/// `tau` on joint `j` for `seconds`; returns the joint's travel [rad] and the largest speed of
/// any joint during the run [rad/s].
std::pair<double, double> RunTorque(const SceneParams& p, int j, double tau, double seconds) {
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  EXPECT_TRUE(world.SetExoState(kRaised, std::array<double, 9>{}));
  const double q0 = world.drive(j).position_rad();
  double max_speed = 0.0;
  for (int k = 0; k < static_cast<int>(seconds / p.world.sub_step_s); ++k) {
    world.drive(j).SetTorqueCommand(tau);
    world.Step(1);
    for (int i = 0; i < 9; ++i)
      max_speed = std::max(max_speed, std::abs(world.drive(i).velocity_rad_s()));
  }
  return {world.drive(j).position_rad() - q0, max_speed};
}

TEST(FrictionTest, HoldsBelowBreakawayAndMovesAbove) {
  SceneParams p;
  p.world.gravity = btVector3(0, 0, 0);  // the applied torque is the only load
  for (int j : {1, 5, 8}) {              // SC2, EL2, WR3: large, middle and small units
    const JointDriveParams d = DefaultJointDriveParams(
        test::ExoUrdf()
            ->getJoint(SimWorld(*test::ExoUrdf(), nullptr, p).exo().joint_name(j))
            ->limits->effort);
    const double fs = d.friction.stiction_nm;
    const auto [hold, hold_speed] = RunTorque(p, j, 0.99 * fs, 2.0);
    const auto [move, move_speed] = RunTorque(p, j, 1.01 * fs, 1.0);
    std::printf(
        "joint %d, f_s %.3f N m: 0.99 f_s for 2 s -> travel %.3g rad, max speed %.3g "
        "rad/s; 1.01 f_s for 1 s -> travel %.3g rad, max speed %.3g rad/s\n",
        j, fs, hold, hold_speed, move, move_speed);
    // Held at 1 % below breakaway: the stick constraint is one row of the joint constraint
    // solver's exact pivoting solve, so the joint stays put to round-off (measured 0 rad over
    // 2 s and at most 3.5e-18, 2.8e-17, 5.6e-17 rad/s on SC2, EL2, WR3). 1e-9 rad (1/3800 of
    // an encoder count, 2 pi / (16384 x 100) = 3.8e-6 rad) and 1e-9 rad/s sit orders of
    // magnitude above round-off yet fail any slip or creep a looser friction row would let
    // through.
    EXPECT_LT(std::abs(hold), 1e-9);
    EXPECT_LT(hold_speed, 1e-9);
    // 1 % above breakaway the joint must break away within 1 s in the torque's direction (the
    // Stribeck drop from f_s to f_c then speeds it up). Measured 7.4 mrad (SC2, the heaviest
    // unit), 557 mrad (EL2), 311 mrad (WR3); 2 mrad is a quarter of the smallest, over 500
    // encoder counts, and a bracket that held at 1.01 f_s would give 0.
    EXPECT_GT(move, 2e-3);
  }
  // Frictionless reference: the same below-breakaway torque moves the joint.
  SceneParams off = p;
  off.world.friction = false;
  EXPECT_GT(RunTorque(off, 5, 0.9 * 0.03 * 18.0, 0.5).first, 0.01);
}

TEST(FrictionTest, DryFrictionFollowsTheStribeckCurve) {
  FrictionParams f{1.5, 1.0, 0.1, 0.05};
  EXPECT_DOUBLE_EQ(DryFriction(f, 0.0), 1.5);
  EXPECT_NEAR(DryFriction(f, 0.05), 1.0 + 0.5 * std::exp(-1.0), 1e-15);
  EXPECT_NEAR(DryFriction(f, -1.0), 1.0, 1e-12);  // 20 v_s: the exponential is e^-400
}

TEST(FrictionTest, SlidingJointFeelsCoulombFrictionAndSticksAgain) {
  // EL2 driven at constant torque well above breakaway, no gravity: once sliding fast (v >>
  // v_s), the motor must brake with f_c exactly (its impulse limit); dry_friction_nm() reads
  // it back with the sign opposing the motion.
  SceneParams p;
  p.world.gravity = btVector3(0, 0, 0);
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  EXPECT_TRUE(world.SetExoState(kRaised, std::array<double, 9>{}));
  JointDriveModel& el2 = world.drive(5);
  const double fc = el2.params().friction.coulomb_nm;
  for (int k = 0; k < 300; ++k) {
    el2.SetTorqueCommand(4.0 * el2.params().friction.stiction_nm);
    world.Step(1);
  }
  ASSERT_GT(el2.velocity_rad_s(), 20 * el2.params().friction.stribeck_velocity);
  // Stribeck term at v > 20 v_s is below e^-400: exactly f_c, applied as an explicit torque
  // while sliding this fast (the friction motor is out of the solver).
  EXPECT_NEAR(el2.dry_friction_nm(), -fc, 1e-9 * fc);
  EXPECT_FALSE(el2.motor_active());
  // Command off: friction and viscosity brake the joint to rest, the motor comes back below
  // 2 v_s and holds it (speed under 1e-3 rad/s, 0.06 deg/s: no slip).
  el2.SetTorqueCommand(0.0);
  world.Step(2000);
  EXPECT_TRUE(el2.motor_active());
  EXPECT_LT(std::abs(el2.velocity_rad_s()), 1e-3);
  const double stuck = el2.position_rad();
  world.Step(500);
  EXPECT_LT(std::abs(el2.position_rad() - stuck), 3.8e-6);  // one encoder count
}

TEST(JointDriveTest, TorqueLimitAndEncoder) {
  btMultiBody dummy(1, 0.0, btVector3(0, 0, 0), true, false);
  dummy.setupRevolute(0, 1.0, btVector3(0.01, 0.01, 0.01), -1, btQuaternion::getIdentity(),
                      btVector3(0, 0, 1), btVector3(0, 0, 0), btVector3(0.1, 0, 0));
  dummy.finalizeMultiDof();
  JointDriveParams p;
  p.torque_limit_nm = 8.3;
  p.counts_per_rev = 16384;
  p.gear_ratio = 50.0;
  JointDriveModel drive(dummy, 0, "test", p);
  EXPECT_FALSE(drive.SetTorqueCommand(-8.3));
  EXPECT_DOUBLE_EQ(drive.command_nm(), -8.3);
  EXPECT_TRUE(drive.SetTorqueCommand(12.0));
  EXPECT_DOUBLE_EQ(drive.command_nm(), 8.3);
  EXPECT_TRUE(drive.SetTorqueCommand(std::nan("")));
  EXPECT_DOUBLE_EQ(drive.command_nm(), 0.0);
  // 1 rad at 16384 counts x 50 = 819200 counts per 2 pi rad: 130379.7 -> 130380 counts.
  dummy.setJointPos(0, 1.0);
  dummy.setJointVel(0, -0.5);
  EXPECT_EQ(drive.EncoderCounts(), 130380);
  EXPECT_EQ(drive.EncoderVelocityCounts(), -65190);  // -65189.86
  EXPECT_NEAR(drive.rad_per_count(), 2 * M_PI / 819200.0, 1e-18);
  p.friction.stiction_nm = 0.1;
  p.friction.coulomb_nm = 0.2;  // static below Coulomb: a configuration error
  EXPECT_THROW(JointDriveModel(dummy, 0, "bad", p), std::runtime_error);
}

TEST(SimWorldTest, HardStopHoldsTheJointAtItsLimit) {
  // EL2 (flexion, -5..155 deg) driven against its lower stop with its full torque, no gravity:
  // it must stop at the limit. The stop is speculative (JointConstraintSolver): the joint lands
  // on the limit instead of passing it by a step's travel, so only round-off may remain.
  SceneParams p = Frictionless();
  p.world.gravity = btVector3(0, 0, 0);
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  EXPECT_TRUE(world.SetExoState(std::array<double, 9>{}, std::array<double, 9>{}));
  const double lower = test::ExoUrdf()->getJoint("EL2")->limits->lower;
  double lowest = 0.0;
  for (int k = 0; k < 1000; ++k) {
    world.drive(5).SetTorqueCommand(-18.0);
    world.Step(1);
    lowest = std::min(lowest, world.drive(5).position_rad());
  }
  std::printf("EL2 against its stop at %.4f rad: lowest %.4f rad, final %.4f rad\n", lower, lowest,
              world.drive(5).position_rad());
  EXPECT_GT(lowest, lower - 1e-12);
  EXPECT_NEAR(world.drive(5).position_rad(), lower, 1e-12);
}

// A pose to start from must lie within the hard stops (the stop would throw the joint back at
// once, the very first sub-step) and be finite; a refused one leaves the world as it was.
TEST(SimWorldTest, SetExoStateRefusesAPosePastAStopOrNotFinite) {
  SimWorld world(*test::ExoUrdf(), nullptr, Frictionless());
  const int el2 = world.exo().JointIndex("EL2");
  const double lower = test::ExoUrdf()->getJoint("EL2")->limits->lower;
  const double upper = test::ExoUrdf()->getJoint("EL2")->limits->upper;
  std::array<double, 9> q{};
  const std::array<double, 9> qd{};
  q[static_cast<std::size_t>(el2)] = upper;  // at the limit: accepted
  ASSERT_TRUE(world.SetExoState(q, qd));
  EXPECT_DOUBLE_EQ(world.drive(el2).position_rad(), upper);
  q[static_cast<std::size_t>(el2)] = upper + 1e-6;  // a micro-radian past it
  EXPECT_FALSE(world.SetExoState(q, qd));
  q[static_cast<std::size_t>(el2)] = lower - 0.1;
  EXPECT_FALSE(world.SetExoState(q, qd));
  q[static_cast<std::size_t>(el2)] = std::nan("");
  EXPECT_FALSE(world.SetExoState(q, qd));
  q[static_cast<std::size_t>(el2)] = 0.5;
  std::array<double, 9> bad_qd{};
  bad_qd[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(world.SetExoState(q, bad_qd));
  EXPECT_DOUBLE_EQ(world.drive(el2).position_rad(), upper) << "a refused pose changed the world";
  // Without hard stops the URDF limits do not bind.
  SceneParams free = Frictionless();
  free.world.joint_limits = false;
  SimWorld unlimited(*test::ExoUrdf(), nullptr, free);
  q[static_cast<std::size_t>(el2)] = upper + 0.1;
  EXPECT_TRUE(unlimited.SetExoState(q, qd));
}

class CountingSource : public ArmTorqueSource {
 public:
  void ComputeArmTorques(const SimWorld& world, double time_s, double dt_s,
                         std::span<double> tau_nm) noexcept override {
    times.push_back(time_s);
    last_dt = dt_s;
    EXPECT_DOUBLE_EQ(time_s, world.time_s());
    // Hold the elbow against gravity with a stiff PD about 0.5 rad.
    const UrdfMultiBody& arm = world.arm();
    const int j = arm.JointIndex("elbow_flexion");
    const btMultiBody& mb = arm.multibody();
    const double q = mb.getJointPos(arm.joint_link(j));
    const double v = mb.getJointVel(arm.joint_link(j));
    tau_nm[static_cast<std::size_t>(j)] = 200.0 * (0.5 - q) - 5.0 * v;
  }
  std::vector<double> times;
  double last_dt = 0.0;
};

TEST(SimWorldTest, ArmTorqueSourceIsCalledEverySubStep) {
  SceneParams p;
  p.world.sub_step_s = 5e-4;
  p.straps.clear();  // the arm alone responds to the hook
  SimWorld world(*test::ExoUrdf(), test::ArmUrdf(1).get(), p);
  CountingSource source;
  source.times.reserve(4000);
  world.SetArmTorqueSource(&source);
  world.Step(4000);  // 2 s
  ASSERT_EQ(source.times.size(), 4000U);
  EXPECT_DOUBLE_EQ(source.times[1], 5e-4);
  EXPECT_DOUBLE_EQ(source.last_dt, 5e-4);
  const int j = world.arm().JointIndex("elbow_flexion");
  // PD with 200 N m/rad against the forearm + hand weight (~1.45 kg at ~0.17 m: ~2.4 N m at
  // most) settles within 2.4 / 200 = 0.012 rad of 0.5 rad.
  EXPECT_NEAR(world.arm().multibody().getJointPos(world.arm().joint_link(j)), 0.5, 0.015);
  EXPECT_NE(world.arm_torques()[static_cast<std::size_t>(j)], 0.0);
}

TEST(SimWorldTest, RejectsBadParameters) {
  SceneParams p;
  p.world.sub_step_s = 0.0;
  EXPECT_THROW(SimWorld(*test::ExoUrdf(), nullptr, p), std::runtime_error);
  p = SceneParams{};
  p.drives.resize(3);
  EXPECT_THROW(SimWorld(*test::ExoUrdf(), nullptr, p), std::runtime_error);
  p = SceneParams{};
  p.straps[1].cuff_link = "cuff_xx";
  EXPECT_THROW(SimWorld(*test::ExoUrdf(), test::ArmUrdf(1).get(), p), std::runtime_error);
}

}  // namespace
}  // namespace exo::sim
