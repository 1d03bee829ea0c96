// exo::sim's own dynamics pieces against Bullet: the joint-space mass matrix
// (MultiBodyMassMatrix) against Bullet's inverse-mass response, merged fixed links against the
// unmerged body, and JointConstraintSolver holding all nine joints at once.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "exo/sim/joint_constraint_solver.hpp"
#include "exo/sim/joint_drive_model.hpp"
#include "sim_test_util.hpp"

namespace exo::sim {
namespace {

/// Random joint positions inside the URDF limits [rad].
std::vector<double> RandomPose(const UrdfMultiBody& body, const urdf::ModelInterface& urdf,
                               std::mt19937& rng) {
  std::vector<double> q(static_cast<std::size_t>(body.num_joints()));
  for (int j = 0; j < body.num_joints(); ++j) {
    const auto& lim = urdf.getJoint(body.joint_name(j))->limits;
    std::uniform_real_distribution<double> u(lim->lower, lim->upper);
    q[static_cast<std::size_t>(j)] = u(rng);
  }
  return q;
}

/// Largest |M X - 1| over the columns X of Bullet's inverse mass matrix
/// (calcAccelerationDeltasMultiDof after an articulated-body pass: its response to a unit
/// generalised force is a column of M^-1).
double InverseResidual(UrdfMultiBody& body) {
  btMultiBody& mb = body.multibody();
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  mb.clearForcesAndTorques();
  mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, scratch_r, scratch_v, scratch_m,
                                                          false, false, false);
  DofMatrix m;
  MultiBodyMassMatrix(mb, m);
  const int n = mb.getNumDofs();
  EXPECT_EQ(m.rows(), n);
  std::vector<btScalar> force(static_cast<std::size_t>(n) + 6, 0.0);
  std::vector<btScalar> out(force.size(), 0.0);
  double worst = 0.0;
  for (int j = 0; j < n; ++j) {
    std::fill(force.begin(), force.end(), 0.0);
    force[6 + static_cast<std::size_t>(j)] = 1.0;
    mb.calcAccelerationDeltasMultiDof(force.data(), out.data(), scratch_r, scratch_v);
    for (int i = 0; i < n; ++i) {
      double mx = 0.0;
      for (int k = 0; k < n; ++k) mx += m(i, k) * out[6 + static_cast<std::size_t>(k)];
      worst = std::max(worst, std::abs(mx - (i == j ? 1.0 : 0.0)));
    }
  }
  return worst;
}

TEST(MultiBodyMassMatrixTest, InvertsBulletsInverseMassMatrix) {
  std::mt19937 rng(5);
  const auto arm_urdf = test::ArmUrdf(3);
  double worst = 0.0;
  for (const bool merge : {false, true}) {
    MultiBodyOptions options;
    options.merge_fixed_links = merge;
    UrdfMultiBody exo(*test::ExoUrdf(), "exoskeleton", options);
    UrdfMultiBody arm(*arm_urdf, "arm", options);
    for (int s = 0; s < 40; ++s) {
      exo.SetJointPositions(RandomPose(exo, *test::ExoUrdf(), rng));
      arm.SetJointPositions(RandomPose(arm, *arm_urdf, rng));
      worst = std::max({worst, InverseResidual(exo), InverseResidual(arm)});
    }
  }
  std::printf("M x Bullet's M^-1 - 1: max %.3g\n", worst);
  // Two independent O(n) algorithms on the same double-precision parameters; the arm's mass
  // matrix has a condition number near 1e4 (0.05 kg virtual links against the segments), so
  // round-off of M^-1 ~1e-16 x 1e4; bound 1e-9.
  EXPECT_LT(worst, 1e-9);
}

TEST(UrdfMultiBodyTest, MergedFixedLinksKeepFramesAndDynamics) {
  MultiBodyOptions merged_options;
  merged_options.merge_fixed_links = true;
  UrdfMultiBody plain(*test::ExoUrdf(), "exoskeleton");
  UrdfMultiBody merged(*test::ExoUrdf(), "exoskeleton", merged_options);
  EXPECT_EQ(plain.multibody().getNumLinks(), 15);
  EXPECT_EQ(merged.multibody().getNumLinks(), 9);  // sensors and cuffs folded in
  double mass_plain = 0.0, mass_merged = 0.0;
  for (int i = 0; i < 15; ++i) mass_plain += plain.multibody().getLinkMass(i);
  for (int i = 0; i < 9; ++i) mass_merged += merged.multibody().getLinkMass(i);
  EXPECT_NEAR(mass_merged, mass_plain, 1e-12);
  // The cuff is a frame on the WR3 / SH2 / EL2 bodies.
  const int cuff = merged.LinkIndex("cuff_ha");
  EXPECT_GE(cuff, 9);
  EXPECT_EQ(merged.body_link(cuff), merged.joint_link(merged.JointIndex("WR3")));
  std::mt19937 rng(6);
  double worst_frame = 0.0, worst_m = 0.0, worst_qdd = 0.0;
  for (int s = 0; s < 40; ++s) {
    const std::vector<double> q = RandomPose(plain, *test::ExoUrdf(), rng);
    plain.SetJointPositions(q);
    merged.SetJointPositions(q);
    for (const auto& [name, link] : test::ExoUrdf()->links_) {
      const btTransform a = plain.UrdfLinkWorldTransform(plain.LinkIndex(name));
      const btTransform b = merged.UrdfLinkWorldTransform(merged.LinkIndex(name));
      worst_frame = std::max(worst_frame, (a.getOrigin() - b.getOrigin()).length());
      for (int r = 0; r < 3; ++r) {
        worst_frame =
            std::max(worst_frame, (a.getBasis().getRow(r) - b.getBasis().getRow(r)).length());
      }
    }
    DofMatrix m_plain, m_merged;
    MultiBodyMassMatrix(plain.multibody(), m_plain);
    MultiBodyMassMatrix(merged.multibody(), m_merged);
    worst_m = std::max(worst_m, (m_plain - m_merged).cwiseAbs().maxCoeff());
    // Gravity-driven accelerations (Bullet's articulated-body pass) of both bodies.
    std::array<std::vector<double>, 2> qdd;
    int k = 0;
    for (UrdfMultiBody* body : {&plain, &merged}) {
      btMultiBody& mb = body->multibody();
      mb.clearForcesAndTorques();
      body->AddGravity(btVector3(0, 0, -9.81));
      btAlignedObjectArray<btScalar> r;
      btAlignedObjectArray<btVector3> v;
      btAlignedObjectArray<btMatrix3x3> m;
      mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, r, v, m, false, false, false);
      for (int j = 0; j < 9; ++j) {
        qdd[static_cast<std::size_t>(k)].push_back(
            r[mb.getNumDofs() + 6 + mb.getLink(body->joint_link(j)).m_dofOffset]);
      }
      mb.clearForcesAndTorques();
      ++k;
    }
    for (std::size_t j = 0; j < 9; ++j) {
      worst_qdd = std::max(worst_qdd, std::abs(qdd[0][j] - qdd[1][j]));
    }
  }
  std::printf("merged vs plain: frames %.3g, M %.3g kg m^2, gravity qdd %.3g rad/s^2\n",
              worst_frame, worst_m, worst_qdd);
  // Same rigid bodies, regrouped: only round-off (chains ~15 deep, accelerations ~100 rad/s^2).
  EXPECT_LT(worst_frame, 1e-12);
  EXPECT_LT(worst_m, 1e-12);
  EXPECT_LT(worst_qdd, 1e-9);
}

// Every joint of the exoskeleton loaded at 0.9 of its breakaway torque at once, no gravity:
// the nine friction constraints are coupled through the mass matrix and must hold together
// (each joint within one encoder count, 2 pi / (16384 x 100) = 3.8e-6 rad, over 2 s; no joint
// reaching 1e-3 rad/s), while 1.1 of breakaway on all nine moves them.
TEST(JointConstraintSolverTest, HoldsAllJointsTogetherBelowBreakaway) {
  constexpr std::array<double, 9> kPose = {0.6, 0.3, 1.2, 0.9, -0.8, 1.2, 0.5, 0.6, 0.3};
  for (const double fraction : {0.9, 1.1}) {
    SceneParams p;
    p.world.gravity = btVector3(0, 0, 0);
    SimWorld world(*test::ExoUrdf(), nullptr, p);
    EXPECT_TRUE(world.SetExoState(kPose, std::array<double, 9>{}));
    double travel = 0.0, speed = 0.0;
    for (int k = 0; k < 2000; ++k) {
      for (int j = 0; j < 9; ++j) {
        world.drive(j).SetTorqueCommand(fraction * world.drive(j).params().friction.stiction_nm);
      }
      world.Step(1);
      for (int j = 0; j < 9; ++j) {
        travel = std::max(
            travel, std::abs(world.drive(j).position_rad() - kPose[static_cast<std::size_t>(j)]));
        speed = std::max(speed, std::abs(world.drive(j).velocity_rad_s()));
      }
    }
    std::printf("all nine joints at %.1f f_s for 2 s: largest travel %.3g rad, speed %.3g rad/s\n",
                fraction, travel, speed);
    if (fraction < 1.0) {
      EXPECT_LT(travel, 3.8e-6);
      EXPECT_LT(speed, 1e-3);
    } else {
      EXPECT_GT(travel, 0.01);
    }
  }
}

/// A state for the solver comparison: every joint of both bodies at a random pose and a slow
/// random velocity (so that most drives are near rest and their friction is a row), a random
/// command up to twice breakaway (some joints held, some slipping), and a few joints placed at,
/// just past or one step short of a limit, moving towards it (stop rows).
/// Sets `body` to a random pose and slow random velocities, with a fraction `at_limits` of its
/// joints just past (up to 0.01 rad) or on the lower stop moving down, or short of the upper stop
/// by less than a 1 ms step's travel moving up; returns the positions [rad].
std::vector<double> RandomJointState(UrdfMultiBody& body, const urdf::ModelInterface& urdf,
                                     double at_limits, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> q = RandomPose(body, urdf, rng);
  std::vector<double> v(q.size());
  for (std::size_t j = 0; j < q.size(); ++j) {
    v[j] = 0.15 * (2.0 * unit(rng) - 1.0);
    const auto& lim = urdf.getJoint(body.joint_name(static_cast<int>(j)))->limits;
    const double pick = unit(rng);
    if (pick < 0.5 * at_limits) {
      q[j] = lim->lower - 0.01 * unit(rng);
      v[j] = -0.5 * unit(rng);
    } else if (pick < at_limits) {
      v[j] = 0.5 + unit(rng);
      q[j] = lim->upper - 0.5 * v[j] * 1e-3;
    }
  }
  body.SetJointPositions(q);
  body.SetJointVelocities(v);
  return q;
}

void RandomConstrainedState(SimWorld& world, const urdf::ModelInterface& arm_urdf, double at_limits,
                            std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  RandomJointState(world.exo(), *test::ExoUrdf(), at_limits, rng);
  RandomJointState(world.arm(), arm_urdf, at_limits, rng);
  world.Refresh();
  for (int j = 0; j < 9; ++j) {
    const double fs = world.drive(j).params().friction.stiction_nm;
    world.drive(j).SetTorqueCommand(2.0 * fs * (2.0 * unit(rng) - 1.0));
  }
}

// The pivoting solution against projected Gauss-Seidel (the plain iteration, converged to 1e-12
// of the impulse scale), from 600 random constrained states of the full scene (exoskeleton,
// arm, straps), one sub-step each, 30 % of the joints at or near a limit in half of them and 90 %
// in the other half (a review found the first pivoting version cycling in such states): the
// joint velocities after the step must agree, pivoting must settle every time (no
// unconverged or skipped solve), and no joint that started inside its range may end the step
// past a limit.
TEST(JointConstraintSolverTest, PivotingAgreesWithGaussSeidel) {
  const auto arm_urdf = test::ArmUrdf(1);
  SceneParams exact_params;
  SceneParams iterated_params;
  iterated_params.world.joint_solver_pivoting = false;
  iterated_params.world.solver_iterations = 10000;
  SimWorld exact(*test::ExoUrdf(), arm_urdf.get(), exact_params);
  SimWorld iterated(*test::ExoUrdf(), arm_urdf.get(), iterated_params);
  std::mt19937 rng_exact(11), rng_iterated(11);
  double worst = 0.0, worst_overshoot = 0.0;
  int rows = 0, stop_rows = 0, pivoted = 0, max_sweeps = 0;
  int solves_with_rows = 0;
  for (int s = 0; s < 600; ++s) {
    const double at_limits = s < 300 ? 0.3 : 0.9;
    RandomConstrainedState(exact, *arm_urdf, at_limits, rng_exact);
    RandomConstrainedState(iterated, *arm_urdf, at_limits, rng_iterated);
    std::array<std::vector<double>, 2> q0;
    for (int b = 0; b < 2; ++b) {
      const UrdfMultiBody& body = b == 0 ? exact.exo() : exact.arm();
      for (int j = 0; j < body.num_joints(); ++j) {
        q0[static_cast<std::size_t>(b)].push_back(body.multibody().getJointPos(body.joint_link(j)));
      }
    }
    exact.Step(1);
    iterated.Step(1);
    for (const JointConstraintSolver* solver : {&exact.exo_solver(), &exact.arm_solver()}) {
      rows += solver->last_rows();
      stop_rows += solver->last_stop_rows();
      if (solver->last_rows() > 0) ++solves_with_rows;
      if (solver->last_rows() > 0 && solver->last_sweeps() == 0) ++pivoted;
    }
    max_sweeps = std::max(
        {max_sweeps, iterated.exo_solver().last_sweeps(), iterated.arm_solver().last_sweeps()});
    for (int b = 0; b < 2; ++b) {
      const UrdfMultiBody& e = b == 0 ? exact.exo() : exact.arm();
      const UrdfMultiBody& i = b == 0 ? iterated.exo() : iterated.arm();
      const urdf::ModelInterface& urdf = b == 0 ? *test::ExoUrdf() : *arm_urdf;
      for (int j = 0; j < e.num_joints(); ++j) {
        const int link = e.joint_link(j);
        worst = std::max(
            worst, std::abs(e.multibody().getJointVel(link) - i.multibody().getJointVel(link)));
        const auto& lim = urdf.getJoint(e.joint_name(j))->limits;
        const double before = q0[static_cast<std::size_t>(b)][static_cast<std::size_t>(j)];
        const double after = e.multibody().getJointPos(link);
        if (before > lim->lower && before < lim->upper) {
          worst_overshoot = std::max({worst_overshoot, lim->lower - after, after - lim->upper});
        }
      }
    }
  }
  std::printf(
      "600 states: %d rows (%d stops), %d of %d solves exact by pivoting, Gauss-Seidel up to %d "
      "sweeps; largest velocity difference %.3g rad/s, largest overshoot %.3g rad\n",
      rows, stop_rows, pivoted, solves_with_rows, max_sweeps, worst, worst_overshoot);
  EXPECT_GT(stop_rows, 1000);  // the states do exercise the stops (and the friction rows)
  EXPECT_GT(rows - stop_rows, 2000);
  EXPECT_EQ(pivoted, solves_with_rows);
  for (const JointConstraintSolver* solver : {&exact.exo_solver(), &exact.arm_solver()}) {
    EXPECT_EQ(solver->unconverged_solves(), 0U);
    EXPECT_EQ(solver->skipped_solves(), 0U);
  }
  // Gauss-Seidel stops when no impulse changes by 1e-12 of the scale (about 1e-3 N m s) per
  // sweep; with the arm's condition number near 1e4 its residual velocity error can be
  // 1e4 times that step over the smallest inertia (~1e-3 kg m^2): ~1e-8 rad/s. Bound 1e-6.
  EXPECT_LT(worst, 1e-6);
  // Speculative stops: a joint lands on its limit, it does not pass it (round-off only).
  EXPECT_LT(worst_overshoot, 1e-12);
}

// A joint pressed onto its stop with friction on (the friction and stop rows of one joint in
// one problem): EL2 driven down onto its lower stop with its full torque stays on the limit;
// then a command of 0.9 of breakaway the other way leaves it there (friction holds), and 1.5 of
// breakaway lifts it off.
TEST(JointConstraintSolverTest, FrictionAndStopOnOneJoint) {
  SceneParams p;
  p.world.gravity = btVector3(0, 0, 0);
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  EXPECT_TRUE(world.SetExoState(std::array<double, 9>{}, std::array<double, 9>{}));
  JointDriveModel& el2 = world.drive(5);
  const double lower = test::ExoUrdf()->getJoint("EL2")->limits->lower;
  const double fs = el2.params().friction.stiction_nm;
  double lowest = 0.0;
  for (int k = 0; k < 500; ++k) {
    el2.SetTorqueCommand(-el2.params().torque_limit_nm);
    world.Step(1);
    lowest = std::min(lowest, el2.position_rad());
  }
  EXPECT_GT(lowest, lower - 1e-12);
  EXPECT_NEAR(el2.position_rad(), lower, 1e-12);
  for (int k = 0; k < 500; ++k) {
    el2.SetTorqueCommand(0.9 * fs);
    world.Step(1);
  }
  const double held = el2.position_rad() - lower;
  for (int k = 0; k < 300; ++k) {
    el2.SetTorqueCommand(1.5 * fs);
    world.Step(1);
  }
  const double lifted = el2.position_rad() - lower;
  std::printf(
      "EL2 on its stop: lowest %.3g rad past it; 0.9 f_s up for 0.5 s: %.3g rad; 1.5 f_s "
      "for 0.3 s: %.3g rad\n",
      lower - lowest, held, lifted);
  EXPECT_LT(std::abs(held), 1e-9);  // friction holds it on the stop
  EXPECT_GT(lifted, 0.01);
}

/// Bullet's own inverse mass matrix of `mb` at its current pose (columns from
/// calcAccelerationDeltasMultiDof after an articulated-body pass with dt = 0, which leaves the
/// velocities alone), inverted: M, independent of MultiBodyMassMatrix.
Eigen::MatrixXd BulletMassMatrix(btMultiBody& mb) {
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
  mb.clearForcesAndTorques();
  mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, r, v, m, false, false, false);
  const int n = mb.getNumDofs();
  Eigen::MatrixXd minv(n, n);
  std::vector<btScalar> force(static_cast<std::size_t>(n) + 6), out(force.size());
  for (int j = 0; j < n; ++j) {
    std::fill(force.begin(), force.end(), 0.0);
    force[6 + static_cast<std::size_t>(j)] = 1.0;
    mb.calcAccelerationDeltasMultiDof(force.data(), out.data(), r, v);
    for (int i = 0; i < n; ++i) minv(i, j) = out[6 + static_cast<std::size_t>(i)];
  }
  return minv.inverse();
}

// The solver's answers against the conditions themselves, without its rows: one sub-step by
// hand on the exoskeleton (drives, gravity, Bullet's articulated-body pass, Solve()), then the
// joint impulses it applied, P = M (v' - v) with Bullet's own M, must split per joint into a
// friction part (within +-F(v) dt, and at -F / +F when the joint ends faster / slower than its
// stick target), a lower-stop part >= 0 (non-zero only when the joint ends exactly at the stop's
// velocity) and an upper-stop part <= 0, where the stops' velocities follow from the limits
// (landing on the limit; erp 0.2 of a penetration); no joint may end past a limit it started
// inside; joints with neither get no impulse. 400 random states, 30 % or 90 % of the joints at
// or near a limit.
TEST(JointConstraintSolverTest, SolutionsMeetTheConditionsWithBulletsMassMatrix) {
  UrdfMultiBody exo(*test::ExoUrdf(), "exoskeleton", [] {
    MultiBodyOptions o;
    o.merge_fixed_links = true;
    return o;
  }());
  btMultiBody& mb = exo.multibody();
  const int n = exo.num_joints();
  std::vector<std::unique_ptr<JointDriveModel>> drives;
  std::vector<JointDriveModel*> drive_ptrs;
  std::vector<JointStop> stops;
  for (int j = 0; j < n; ++j) {
    const auto& lim = test::ExoUrdf()->getJoint(exo.joint_name(j))->limits;
    drives.push_back(std::make_unique<JointDriveModel>(mb, exo.joint_link(j), exo.joint_name(j),
                                                       DefaultJointDriveParams(lim->effort)));
    drive_ptrs.push_back(drives.back().get());
    stops.push_back({exo.joint_link(j), lim->lower, lim->upper});
  }
  JointConstraintSolver solver(mb, drive_ptrs, stops);
  constexpr double kDt = 1e-3;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst_split = 0.0, worst_overshoot = 0.0;
  int friction_rows = 0, stop_contacts = 0;
  for (int s = 0; s < 400; ++s) {
    const double at_limits = s < 200 ? 0.3 : 0.9;
    const std::vector<double> q = RandomJointState(exo, *test::ExoUrdf(), at_limits, rng);
    for (int j = 0; j < n; ++j) {
      const double fs = drives[static_cast<std::size_t>(j)]->params().friction.stiction_nm;
      drives[static_cast<std::size_t>(j)]->SetTorqueCommand(2.0 * fs * (2.0 * unit(rng) - 1.0));
    }
    // One sub-step by hand, as CollisionFreeMultiBodyWorld does it.
    mb.clearForcesAndTorques();
    exo.AddGravity(btVector3(0, 0, -9.81));
    for (auto& d : drives) d->BeforeSubStep(kDt);
    btAlignedObjectArray<btScalar> r;
    btAlignedObjectArray<btVector3> sv;
    btAlignedObjectArray<btMatrix3x3> sm;
    mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(kDt, r, sv, sm, false, false, false);
    // Velocities by Bullet dof (the mass matrix's order).
    const auto dof = [&](int j) { return mb.getLink(exo.joint_link(j)).m_dofOffset; };
    Eigen::VectorXd before(n), after(n);
    for (int j = 0; j < n; ++j) before(dof(j)) = mb.getJointVel(exo.joint_link(j));
    solver.Solve(kDt);
    for (int j = 0; j < n; ++j) after(dof(j)) = mb.getJointVel(exo.joint_link(j));
    const Eigen::VectorXd impulse = BulletMassMatrix(mb) * (after - before);
    for (int j = 0; j < n; ++j) {
      const auto js = static_cast<std::size_t>(j);
      const JointDriveModel& d = *drives[js];
      const double vp = after(dof(j)), p = impulse(dof(j));
      const double scale = 1e-9 * (1.0 + std::abs(p));  // impulse round-off [N m s]
      const double vtol = 1e-9;                         // velocity round-off [rad/s]
      // Friction part: an interval, or one end of it, by the end velocity.
      double lo = 0.0, hi = 0.0;
      if (d.motor_active() && d.stick_impulse_limit() > 0.0) {
        ++friction_rows;
        const double f = d.stick_impulse_limit(), target = d.stick_target_velocity();
        lo = vp > target + vtol ? -f : vp < target - vtol ? f : -f;
        hi = vp > target + vtol ? -f : vp < target - vtol ? f : f;
      }
      // Stop parts: only at the stop's velocity may they push (up from lower, down from upper).
      const double qj = q[js];
      const double lower = stops[js].lower_rad, upper = stops[js].upper_rad;
      const double lower_target = qj <= lower ? 0.2 * (lower - qj) / kDt : (lower - qj) / kDt;
      const double upper_target = qj >= upper ? 0.2 * (upper - qj) / kDt : (upper - qj) / kDt;
      if (std::abs(vp - lower_target) <= vtol * (1.0 + std::abs(lower_target))) {
        hi = std::numeric_limits<double>::infinity();
        ++stop_contacts;
      }
      if (std::abs(vp - upper_target) <= vtol * (1.0 + std::abs(upper_target))) {
        lo = -std::numeric_limits<double>::infinity();
        ++stop_contacts;
      }
      worst_split = std::max({worst_split, (lo - p) / scale, (p - hi) / scale});
      // Started past a limit: it must move back at least at erp of the penetration per step.
      if (qj <= lower) worst_overshoot = std::max(worst_overshoot, (lower_target - vp) * kDt);
      if (qj >= upper) worst_overshoot = std::max(worst_overshoot, (vp - upper_target) * kDt);
      if (qj > lower && qj < upper) {
        worst_overshoot =
            std::max({worst_overshoot, lower - (qj + vp * kDt), (qj + vp * kDt) - upper});
      }
    }
  }
  std::printf(
      "400 states: %d friction rows, %d joints on a stop; worst split violation %.3g "
      "(in round-off units), worst overshoot %.3g rad\n",
      friction_rows, stop_contacts, worst_split, worst_overshoot);
  EXPECT_GT(friction_rows, 1000);
  EXPECT_GT(stop_contacts, 500);
  // Bullet's M and the solver's agree to ~1e-13 relative; 1 unit = 1e-9 (1 + |P|) N m s.
  EXPECT_LE(worst_split, 1.0);
  EXPECT_LT(worst_overshoot, 1e-12);
  EXPECT_EQ(solver.unconverged_solves(), 0U);
  EXPECT_EQ(solver.skipped_solves(), 0U);
}

TEST(JointConstraintSolverTest, RejectsBadConfiguration) {
  UrdfMultiBody exo(*test::ExoUrdf(), "exoskeleton");
  btMultiBody& mb = exo.multibody();
  const int el2 = exo.joint_link(exo.JointIndex("EL2"));
  const auto message = [&](std::vector<JointStop> stops, JointSolverParams params = {}) {
    try {
      JointConstraintSolver solver(mb, {}, std::move(stops), params);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{el2, -0.1, 0.0}, {el2, 0.0, 1.0}}).find("two stops on link"),
            std::string::npos);
  EXPECT_NE(message({{el2, 1.0, 0.5}}).find("lower < upper"), std::string::npos);
  EXPECT_NE(message({{-1, 0.0, 1.0}}).find("not a revolute joint"), std::string::npos);
  JointSolverParams bad;
  bad.stop_erp = 0.0;
  EXPECT_NE(message({}, bad).find("stop_erp"), std::string::npos);
  EXPECT_EQ(message({{el2, -0.1, 2.0}}), "");
}

}  // namespace
}  // namespace exo::sim
