// Tasks: exact peak speeds, derivatives against finite differences, the rounded square's
// geometry and lap time, the IK against the forward kinematics.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "exo/model/kinematics.hpp"
#include "human_test_util.hpp"

namespace exo::sim::human {
namespace {

TEST(TaskTest, JointIndicesFollowTheGeneratedArm) {
  const auto arm = test::Arm(1);
  EXPECT_EQ(arm->joint_name(2), "shoulder_flexion");
  EXPECT_EQ(arm->joint_name(3), "shoulder_abduction");
  EXPECT_EQ(arm->joint_name(4), "shoulder_rotation");
  EXPECT_EQ(arm->joint_name(5), "elbow_flexion");
}

TEST(TaskTest, PendulumPeakSpeedIsExactAndDerivativesMatchDifferences) {
  for (const Scenario& s : test::AllScenarios()) {
    if (!IsJointTask(s.task.kind)) continue;
    Task task(s.task, test::Arm(s.subject), s.name);
    TaskSample a, b, c;
    double peak = 0.0;
    // delta = 1e-5 s: central-difference truncation delta^2 |q'''| / 6 <= 1e-10 * 160 / 6 (|q'''|
    // = a w^3 <= 0.87 rad x 6.7^3 s^-3), rounding 1e-16 / 1e-5; 1e-7 covers both.
    const double delta = 1e-5;
    for (double t = delta; t < task.duration() - delta; t += 0.0137) {
      task.Sample(t - delta, a);
      task.Sample(t, b);
      task.Sample(t + delta, c);
      EXPECT_LT(((c.q - a.q) / (2 * delta) - b.qd).cwiseAbs().maxCoeff(), 1e-7) << s.name;
      EXPECT_LT(((c.qd - a.qd) / (2 * delta) - b.qdd).cwiseAbs().maxCoeff(), 1e-5) << s.name;
      peak = std::max(peak, b.qd.cwiseAbs().maxCoeff());
    }
    EXPECT_LE(peak, s.task.peak_speed * (1 + 1e-12)) << s.name;
    // At a quarter period every moving joint is at exactly the peak speed.
    task.Sample(0.25 * PendulumPeriod(s.task), b);
    for (int k = 0; k < s.task.num_joints; ++k) {
      EXPECT_NEAR(std::abs(b.qd(s.task.pendulum[static_cast<std::size_t>(k)].joint)),
                  s.task.peak_speed, 1e-12)
          << s.name;
    }
    task.Sample(0.0, b);  // starts at rest
    EXPECT_LT(b.qd.cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(TaskTest, HandReferencesAreConsistent) {
  for (const Scenario& s : test::AllScenarios()) {
    if (IsJointTask(s.task.kind)) continue;
    const auto arm = test::Arm(s.subject);
    Task task(s.task, arm, s.name);
    model::Data<9> data;
    TaskSample b;
    double worst_fk = 0, worst_vel = 0, worst_pd = 0;
    const double delta = 1e-5;
    for (double t = 0.0; t <= task.duration(); t += 0.0113) {
      Eigen::Vector3d p0, p1, v0, v1, a0, a1;
      task.SampleCartesian(t - delta, p0, v0, a0);
      task.SampleCartesian(t + delta, p1, v1, a1);
      task.Sample(t, b);
      if (t > delta && t < task.duration() - delta) {
        worst_pd = std::max(worst_pd, ((p1 - p0) / (2 * delta) - b.pd).norm());
      }
      model::ForwardKinematics(*arm, data, b.q);
      Eigen::Isometry3d pose;
      model::FramePlacement(*arm, data, task.hand_frame(), pose);
      worst_fk = std::max(worst_fk, (pose.translation() - b.p).norm());
      Eigen::Matrix<double, 6, 9> j;
      model::FrameJacobian(*arm, data, task.hand_frame(), model::JointRange{0, 9},
                           model::ReferenceFrame::kWorldAligned, j);
      worst_vel = std::max(worst_vel, (j.topRows<3>() * b.qd - b.pd).norm());
      for (int i = 0; i < 9; ++i) {
        EXPECT_GE(b.q(i), arm->lower_limit()(i));
        EXPECT_LE(b.q(i), arm->upper_limit()(i));
      }
    }
    std::printf("%-14s IK |FK(q)-p| %.2g m, |J qd - pd| %.2g m/s, |dp/dt - pd| %.2g m/s\n",
                s.name.c_str(), worst_fk, worst_vel, worst_pd);
    EXPECT_LT(worst_fk, 1e-9) << s.name;  // IK converges to 1e-10 m
    // qd_ref is a 1 ms central difference of the IK: error h^2 |q'''| / 6, |q'''| up to ~1e4
    // rad/s^3 in the punch, times a 0.6 m lever: ~1e-3 m/s; 5e-3 bounds it.
    EXPECT_LT(worst_vel, 5e-3) << s.name;
    EXPECT_LT(worst_pd, 1e-6) << s.name;  // analytic pd vs differences (delta^2 p''' / 6)
    EXPECT_EQ(task.stats().ik_failures, 0U);
  }
}

TEST(TaskTest, SliderTrackIsTheRoundedSquare) {
  const Scenario& s = FindScenario(test::AllScenarios(), "slider_track");
  Task task(s.task, test::Arm(1), s.name);
  // One lap of the 40 cm square with 10 cm corners: 4 x 0.2 m + 2 pi 0.1 m.
  const double length = 0.8 + 2 * std::numbers::pi * 0.1;
  EXPECT_NEAR(ClosedPathLength(s.task), length, 1e-12);
  EXPECT_NEAR(length / ClosedPathSpeed(s.task), 20.0, 1e-9);  // one lap at full speed = 20 s
  double chord = 0.0, lo_u = 1, hi_u = -1, lo_v = 1, hi_v = -1;
  Eigen::Vector3d prev, p, pd, pdd;
  task.SampleCartesian(0.0, prev, pd, pdd);
  for (double t = 1e-3; t <= task.duration() + 1e-9; t += 1e-3) {
    task.SampleCartesian(t, p, pd, pdd);
    chord += (p - prev).norm();
    prev = p;
    // Frontal plane: x constant. A rounded square is the set of points at distance r from the
    // inner 0.2 m square: check it independently of the generator's arcs and segments.
    EXPECT_NEAR(p.x(), s.task.center.x(), 1e-12);
    const double u = -(p.y() - s.task.center.y());
    const double v = p.z() - s.task.center.z();
    const double du = std::max(0.0, std::abs(u) - 0.1);
    const double dv = std::max(0.0, std::abs(v) - 0.1);
    EXPECT_NEAR(std::hypot(du, dv), 0.1, 1e-12);
    lo_u = std::min(lo_u, u), hi_u = std::max(hi_u, u), lo_v = std::min(lo_v, v),
    hi_v = std::max(hi_v, v);
    if (t > 1.0 && t < 20.0) {
      EXPECT_NEAR(pd.norm(), ClosedPathSpeed(s.task), 1e-12);
    }
  }
  EXPECT_NEAR(hi_u - lo_u, 0.40, 1e-6);
  EXPECT_NEAR(hi_v - lo_v, 0.40, 1e-6);
  EXPECT_NEAR(chord, length, 1e-6);  // exactly one lap (chords: 1e-3 s x 0.07 m/s steps)
  EXPECT_LT((p - task.parameters().center - Eigen::Vector3d(0, 0, -0.2)).norm(), 1e-9);
  EXPECT_LT(pd.norm(), 1e-12);  // ends at rest where it started
}

TEST(ArmIkTest, ReproducesReachableTargetsAndReportsUnreachable) {
  const auto arm = test::Arm(1);
  ArmIk ik(arm, arm->FrameIndex("hand_end"));
  const Vector9 posture = DefaultTaskParameters(TaskKind::kSliderTrack).posture;
  model::Data<9> data;
  int solved = 0;
  for (int k = 0; k < 50; ++k) {
    Vector9 q = posture;
    q(2) += 0.5 * std::sin(1.3 * k);
    q(3) += 0.3 * std::cos(0.7 * k);
    q(4) += 0.4 * std::sin(0.9 * k + 1);
    q(5) += 0.5 * std::cos(1.1 * k);
    model::ForwardKinematics(*arm, data, q);
    Eigen::Isometry3d pose;
    model::FramePlacement(*arm, data, ik.frame(), pose);
    Vector9 solution;
    const IkResult r = ik.Solve(pose.translation(), posture, posture, solution);
    model::ForwardKinematics(*arm, data, solution);
    Eigen::Isometry3d reached;
    model::FramePlacement(*arm, data, ik.frame(), reached);
    EXPECT_TRUE(r.converged) << k;
    EXPECT_LT((reached.translation() - pose.translation()).norm(), 1e-9) << k;
    solved += r.converged ? 1 : 0;
  }
  EXPECT_EQ(solved, 50);
  Vector9 q;
  const IkResult far = ik.Solve(Eigen::Vector3d(2.0, 0, 0), posture, posture, q);
  EXPECT_FALSE(far.converged);
  EXPECT_GT(far.residual, 1.0);
  TaskParameters p = DefaultTaskParameters(TaskKind::kSliderTrack);
  p.center = Eigen::Vector3d(1.5, 0, 0);
  EXPECT_THROW(Task(p, arm, "far track"), std::runtime_error);
}

}  // namespace
}  // namespace exo::sim::human
