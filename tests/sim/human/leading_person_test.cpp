// The person who leads (issue 17 item 4; docs/scenarios.md "Human motor model"): in a
// target-oriented task the motor model drives the hand point towards its target with the hand
// impedance, J_h^T (K_h (p_ref - p) + D_h (pd_ref - pd)), on top of the joint impedance and the
// internal model of the person's own arm; joint-oriented tasks have no hand term; torques are
// clipped at the subject's strength. Then the closed scene: strapped into an unpowered
// exoskeleton the person drags it along the slider track, so the straps carry the intended
// hand motion.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <memory>

#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/sim/devices/human_driver.hpp"
#include "exo/sim/devices/sim_config.hpp"
#include "exo/sim/devices/sim_session.hpp"
#include "exo/sim/human/motor_model.hpp"
#include "exo/sim/sim_world.hpp"
#include "human_test_util.hpp"

namespace exo::sim::human {
namespace {

/// Hand point of `model` at q [m], arm base axes (FK, independent of the motor model's path).
Eigen::Vector3d HandAt(const Model9& model, const Vector9& q) {
  model::Data<9> data;
  model::ForwardKinematics(model, data, q);
  Eigen::Isometry3d pose;
  model::FramePlacement(model, data, model.FrameIndex("hand_end"), pose);
  return pose.translation();
}

TEST(HumanMotorModelTest, HandImpedanceIsTheTransposedHandJacobianOfTheHandForce) {
  const auto model = test::Arm(1);
  const MotorParameters params = DefaultMotorParameters(*model);
  HumanMotorModel motor(model, params);
  TaskSample ref;
  ref.q = DefaultTaskParameters(TaskKind::kSliderTrack).posture;
  ref.q(5) = 1.2;  // elbow bent: a well-conditioned hand Jacobian
  const Vector9 q = ref.q;
  const Vector9 qd = Vector9::Zero();
  const Vector9 joint_only = motor.Compute(q, qd, ref);  // no target: joints and model only
  EXPECT_TRUE(motor.hand_force().isZero());
  ref.has_target = true;
  const Eigen::Vector3d offset(0.01, -0.02, 0.005);  // target 23 mm away [m]
  ref.p = HandAt(*model, q) + offset;
  ref.pd = Eigen::Vector3d(0.1, 0.0, -0.05);  // intended hand velocity [m/s], arm at rest
  const Vector9 with_hand = motor.Compute(q, qd, ref);
  const Eigen::Vector3d force =
      params.hand_stiffness.cwiseProduct(offset) + params.hand_damping.cwiseProduct(ref.pd);
  EXPECT_TRUE(motor.hand_force().isApprox(force, 1e-12));
  // Reference Jacobian: central differences of the hand point, h = 1e-6 rad; truncation
  // O(h^2 |d3p|) ~ 1e-12 m/rad and rounding ~ 1e-16 / 1e-6 = 1e-10 m/rad, times |F| ~ 7 N:
  // below 1e-9 N m, so 1e-8 N m.
  Eigen::Matrix<double, 3, 9> jacobian;
  constexpr double kH = 1e-6;
  for (int i = 0; i < 9; ++i) {
    Vector9 plus = q;
    Vector9 minus = q;
    plus(i) += kH;
    minus(i) -= kH;
    jacobian.col(i) = (HandAt(*model, plus) - HandAt(*model, minus)) / (2.0 * kH);
  }
  const Vector9 expected = jacobian.transpose() * force;
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(with_hand(i) - joint_only(i), expected(i), 1e-8) << model->joint_name(i);
  }
  // The push reaches the shoulder and the elbow alike (target-oriented: not one joint's).
  EXPECT_GT(std::abs(expected(2)), 0.5);
  EXPECT_GT(std::abs(expected(5)), 0.5);
}

TEST(HumanMotorModelTest, WithoutHandGainsItIsTheJointTracker) {
  const auto model = test::Arm(1);
  MotorParameters joint_only = DefaultMotorParameters(*model);
  joint_only.hand_stiffness.setZero();
  joint_only.hand_damping.setZero();
  HumanMotorModel leading(model, DefaultMotorParameters(*model));
  HumanMotorModel tracker(model, joint_only);
  TaskSample ref;
  ref.q = DefaultTaskParameters(TaskKind::kElbowFlexion).posture;
  ref.qd(5) = 1.0;
  Vector9 q = ref.q;
  q(5) += 0.1;
  // A pendulum (no hand target): bit for bit the joint tracker.
  EXPECT_EQ(leading.Compute(q, Vector9::Zero(), ref), tracker.Compute(q, Vector9::Zero(), ref));
  // With a target the tracker ignores it.
  ref.has_target = true;
  ref.p = HandAt(*model, q) + Eigen::Vector3d(0.05, 0, 0);
  EXPECT_NE(leading.Compute(q, Vector9::Zero(), ref), tracker.Compute(q, Vector9::Zero(), ref));
  EXPECT_TRUE(tracker.hand_force().isZero());
  MotorParameters bad = DefaultMotorParameters(*model);
  bad.hand_stiffness.x() = -1.0;
  EXPECT_THROW(HumanMotorModel(model, bad), std::runtime_error);
}

TEST(HumanMotorModelTest, TorquesSaturateAtTheSubjectsOwnStrength) {
  // Subject 3 (config/subjects.yaml strength 0.55): every limit 0.55 x subject 1's.
  const auto strong = test::Arm(1);
  const auto weaker = test::Arm(3);
  HumanMotorModel motor(weaker, DefaultMotorParameters(*weaker));
  TaskSample far;
  far.q.setConstant(10.0);
  far.has_target = true;
  far.p = Eigen::Vector3d(5.0, 5.0, 5.0);  // and an unreachable hand target
  const Vector9& tau = motor.Compute(Vector9::Zero(), Vector9::Zero(), far);
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(weaker->effort_limit()(i), 0.55 * strong->effort_limit()(i), 1e-9) << i;
    EXPECT_DOUBLE_EQ(std::abs(tau(i)), weaker->effort_limit()(i)) << i;
  }
  EXPECT_DOUBLE_EQ(weaker->effort_limit()(5), 38.5);  // elbow: 0.55 x 70 N m
}

TEST(HumanArmDriverTest, LeadInRampsTheHandIntentInWithoutAStep) {
  const Scenario& scenario = FindScenario(test::AllScenarios(), "slider_track");
  const auto exo_urdf =
      model::LoadConfiguredExoskeleton(test::SourcePath("config/exoskeleton.yaml"));
  const auto arm_urdf = test::ArmUrdf(1);
  const auto model = test::Arm(1);
  SceneParams scene;
  scene.straps.clear();
  SimWorld world(*exo_urdf, arm_urdf.get(), scene);
  const devices::HumanTimeline timeline{0.5, 1.0};
  devices::HumanArmDriver driver(world, model, Task(scenario.task, model, scenario.name),
                                 DefaultMotorParameters(*model), timeline);
  TaskSample hold, lead_start, lead_mid, lead_end, task_start;
  driver.ReferenceAt(0.25, hold);
  driver.ReferenceAt(0.5, lead_start);
  driver.ReferenceAt(1.0, lead_mid);
  driver.ReferenceAt(1.5 - 1e-9, lead_end);
  driver.ReferenceAt(1.5, task_start);
  EXPECT_FALSE(hold.has_target);  // the hold is the joint tracker's, at rest
  ASSERT_TRUE(lead_start.has_target);
  EXPECT_DOUBLE_EQ(lead_start.hand_weight, 0.0);
  EXPECT_NEAR(lead_mid.hand_weight, 0.5, 1e-12);  // minimum jerk at s = 1/2
  EXPECT_NEAR(lead_end.hand_weight, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(task_start.hand_weight, 1.0);
  // The lead-in's target is the hand point of its joint reference, so at the task's start it
  // meets the task's own target to the IK's residual (its tolerance, well under 1e-6 m) and
  // both are at rest there (the task's speed ramps in from 0).
  EXPECT_LT((lead_end.p - task_start.p).norm(), 1e-6);
  EXPECT_TRUE(lead_start.p.isApprox(HandAt(*model, lead_start.q), 1e-12));
  EXPECT_LT(lead_end.pd.norm(), 1e-6);
  EXPECT_LT(task_start.pd.norm(), 1e-6);
  // A pendulum's lead-in has no hand target.
  devices::HumanArmDriver pendulum(
      world, model, Task(FindScenario(test::AllScenarios(), "elbow_flexion@1.5").task, model, "e"),
      DefaultMotorParameters(*model), timeline);
  TaskSample p;
  pendulum.ReferenceAt(1.0, p);
  EXPECT_FALSE(p.has_target);
}

/// Slider track, subject 1, strapped into the unpowered exoskeleton (drives at zero torque with
/// their friction, as exo-sim's drives before a master enables them): per cycle of the task the
/// strap forces on the three cuffs, summed (world axes), against the intended hand velocity.
struct Drag {
  double along = 0.0;     // mean of F . v_hat over the horizontal stretches [N]
  double positive = 0.0;  // fraction of those samples with F . v_hat > 0
  int samples = 0;
};

Drag DragAlongTheTrack(const MotorParameters& motor) {
  const Scenario& scenario = FindScenario(test::AllScenarios(), "slider_track");
  const devices::SimConfig config = devices::LoadSimConfig(test::SourcePath("config/sim.yaml"));
  const auto exo_urdf = model::LoadConfiguredExoskeleton(config.exoskeleton.string());
  const auto arm_urdf = test::ArmUrdf(1);
  const auto model = test::Arm(1);
  WorldParams wp;
  wp.sub_step_s = config.SubStep();
  wp.friction = config.friction;
  wp.joint_limits = config.joint_limits;
  wp.solver_iterations = config.solver_iterations;
  SimWorld world(*exo_urdf, arm_urdf.get(), devices::SceneFor(scenario, wp));
  const devices::HumanTimeline timeline{config.hold_s, config.lead_in_s};
  devices::HumanArmDriver driver(world, model, Task(scenario.task, model, scenario.name), motor,
                                 timeline);
  devices::HumanArmDriver shadow(world, model, Task(scenario.task, model, scenario.name), motor,
                                 timeline);
  world.SetArmTorqueSource(&driver);
  const auto period_s = static_cast<double>(config.cycle_period_ns) * 1e-9;
  const auto per_cycle = static_cast<int>(std::lround(period_s / wp.sub_step_s));
  Drag d;
  TaskSample ref;
  int positive = 0;
  while (!driver.Finished(world.time_s())) {
    world.Step(per_cycle);
    if (driver.TaskTime(world.time_s()) < 0.0) continue;
    shadow.ReferenceAt(world.time_s(), ref);
    // The horizontal stretches of the frontal track (top and bottom sides, the hand moving
    // right or left at the lap's speed): the exoskeleton's weight, vertical, is across them.
    if (ref.pd.norm() < 0.05 || std::abs(ref.pd.normalized().z()) > 0.3) continue;
    btVector3 f(0, 0, 0);
    for (int i = 0; i < world.num_straps(); ++i) f += world.strap(i).state().force;
    const double along = Eigen::Vector3d(f.x(), f.y(), f.z()).dot(ref.pd.normalized());
    d.along += along;
    positive += along > 0.0 ? 1 : 0;
    ++d.samples;
  }
  world.SetArmTorqueSource(nullptr);
  d.along /= d.samples;
  d.positive = static_cast<double>(positive) / d.samples;
  return d;
}

TEST(LeadingPersonTest, StrapsCarryTheIntendedHandMotionIntoAnUnpoweredExoskeleton) {
  const auto model = test::Arm(1);
  const Drag leading = DragAlongTheTrack(DefaultMotorParameters(*model));
  MotorParameters tracker = DefaultMotorParameters(*model);
  tracker.hand_stiffness.setZero();
  tracker.hand_damping.setZero();
  const Drag joint_only = DragAlongTheTrack(tracker);
  std::printf(
      "slider_track, unpowered exoskeleton, horizontal stretches: strap force along the "
      "intended hand velocity: leading person %.2f N (%.0f %% of %d cycles > 0), joint tracker "
      "%.2f N (%.0f %%)\n",
      leading.along, 100.0 * leading.positive, leading.samples, joint_only.along,
      100.0 * joint_only.positive);
  ASSERT_GT(leading.samples, 400);  // the four sides' horizontal parts: about half of 20 s
  // The person pulls the exoskeleton along the intended motion: the summed strap force on the
  // cuffs has a positive component along the intended hand velocity on average (measured
  // 4.84 N), about twice the joint tracker's (2.19 N), whose pull is only its joints' lag.
  // Cycle by cycle the sign is even (50 and 51 % > 0): the unpowered exoskeleton's drive
  // friction sticks and slips, so the pull comes in bursts, and the mean is the measure.
  EXPECT_GT(leading.along, 2.0);
  EXPECT_GT(leading.along, 1.5 * joint_only.along);
}

}  // namespace
}  // namespace exo::sim::human
