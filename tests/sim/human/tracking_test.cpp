// The human arm without the exoskeleton tracks every scenario of config/scenarios/ over
// exo-sim's whole timeline (hold, lead-in, task): SimWorld and devices::HumanArmDriver wired as
// devices::SimSession wires them from config/sim.yaml, without straps (Track() below). The
// motor-model tests at the end use the arm alone in a stock Bullet world (ArmWorld, 1 ms steps,
// torques applied with addJointTorque).

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/sim/devices/human_driver.hpp"
#include "exo/sim/devices/sim_config.hpp"
#include "exo/sim/devices/sim_session.hpp"
#include "exo/sim/human/motor_model.hpp"
#include "exo/sim/multibody_builder.hpp"
#include "exo/sim/sim_world.hpp"
#include "human_test_util.hpp"

namespace exo::sim::human {
namespace {

constexpr double kDt = 1e-3;  // the simulator's default physics step [s]
constexpr double kDeg = std::numbers::pi / 180.0;

/// The arm alone in a Bullet world.
class ArmWorld {
 public:
  explicit ArmWorld(int subject)
      : world_(&dispatcher_, &broadphase_, &solver_, &configuration_),
        body_(*test::ArmUrdf(subject), "human arm") {
    world_.setGravity(btVector3(0, 0, -9.81));
    world_.addMultiBody(&body_.multibody());
    const Model9& model = *test::Arm(subject);
    for (int i = 0; i < 9; ++i) link_[i] = body_.joint_link(body_.JointIndex(model.joint_name(i)));
  }
  ~ArmWorld() { world_.removeMultiBody(&body_.multibody()); }
  ArmWorld(const ArmWorld&) = delete;
  ArmWorld& operator=(const ArmWorld&) = delete;

  void SetState(const Vector9& q, const Vector9& qd) {
    for (int i = 0; i < 9; ++i) {
      body_.multibody().setJointPos(link_[i], q(i));
      body_.multibody().setJointVel(link_[i], qd(i));
    }
    body_.UpdateKinematics();
  }
  void GetState(Vector9& q, Vector9& qd) const {
    for (int i = 0; i < 9; ++i) {
      q(i) = body_.multibody().getJointPos(link_[i]);
      qd(i) = body_.multibody().getJointVel(link_[i]);
    }
  }
  void Step(const Vector9& tau, const Vector9& external = Vector9::Zero()) {
    for (int i = 0; i < 9; ++i) body_.multibody().addJointTorque(link_[i], tau(i) + external(i));
    world_.stepSimulation(kDt, 0);
  }

 private:
  btDefaultCollisionConfiguration configuration_;
  btCollisionDispatcher dispatcher_{&configuration_};
  btDbvtBroadphase broadphase_;
  btMultiBodyConstraintSolver solver_;
  btMultiBodyDynamicsWorld world_;
  UrdfMultiBody body_;
  int link_[9] = {};
};

struct Tracking {
  double joint_rms = 0.0;  // worst joint's RMS error over the whole timeline [rad]
  double joint_max = 0.0;  // largest |q_ref - q| of any joint at any sub-step [rad]
  double hold_max = 0.0;   // the same during the hold [rad]
  double lead_max = 0.0;   // during the lead-in [rad]
  double hand_rms = 0.0;   // RMS |p_ref - p| [m] over the task (hand tasks)
  double hand_max = 0.0;   // [m]
  double effort = 0.0;     // integral of sum tau^2 [N^2 m^2 s]
  double peak_torque = 0.0;
  double seconds = 0.0;          // simulated time covered [s]
  double torque_mismatch = 0.0;  // max |tau_driver - tau(shadow reference)| [N m]
  std::uint64_t saturated = 0;
  std::uint64_t ik_failures = 0;
};

/// exo-sim's own torque source (devices::HumanArmDriver) with the tracking errors read at each
/// call, where SimWorld::Step calls it in exo-sim: the reference for sub-step time t against the
/// arm's state at t. The driver keeps its reference private (its motor model's reference() is
/// only filled by the Task overload of Compute), so an identical shadow driver, built from the
/// same world, task and timeline and sampled at the same times, regenerates it; its motor model
/// recomputing the driver's torques from it must match them exactly (the shadow reference is the
/// one the driver used).
class RecordingDriver final : public ArmTorqueSource {
 public:
  RecordingDriver(devices::HumanArmDriver& driver, devices::HumanArmDriver& shadow,
                  std::shared_ptr<const Model9> model, const MotorParameters& motor,
                  const devices::HumanTimeline& timeline)
      : driver_(driver), shadow_(shadow), motor_(std::move(model), motor), timeline_(timeline) {}

  void ComputeArmTorques(const SimWorld& world, double time_s, double dt_s,
                         std::span<double> tau_nm) noexcept override {
    driver_.ComputeArmTorques(world, time_s, dt_s, tau_nm);
    shadow_.ReferenceAt(time_s, ref_);
    driver_.ReadArm(world, q_, qd_);
    const Vector9& tau = motor_.Compute(q_, qd_, ref_);
    for (int i = 0; i < 9; ++i) {
      const double applied = tau_nm[static_cast<std::size_t>(driver_.ArmJoint(i))];
      r_.torque_mismatch = std::max(r_.torque_mismatch, std::abs(applied - tau(i)));
    }
    const Vector9 e = ref_.q - q_;
    const double e_max = e.cwiseAbs().maxCoeff();
    sum_sq_ += e.cwiseAbs2();
    ++samples_;
    r_.joint_max = std::max(r_.joint_max, e_max);
    if (time_s < timeline_.hold_s) {
      r_.hold_max = std::max(r_.hold_max, e_max);
    } else if (driver_.TaskTime(time_s) < 0.0) {
      r_.lead_max = std::max(r_.lead_max, e_max);
    }
    if (ref_.has_target && driver_.TaskTime(time_s) >= 0.0) {  // the task's hand path
      model::ForwardKinematics(driver_.model(), data_, q_);
      Eigen::Isometry3d pose;
      model::FramePlacement(driver_.model(), data_, driver_.task().hand_frame(), pose);
      const double d = (ref_.p - pose.translation()).norm();
      hand_sq_ += d * d;
      ++hand_samples_;
      r_.hand_max = std::max(r_.hand_max, d);
    }
  }

  Tracking Result(double seconds) const {
    Tracking r = r_;
    r.joint_rms = std::sqrt(sum_sq_.maxCoeff() / static_cast<double>(samples_));
    r.hand_rms = hand_samples_ > 0 ? std::sqrt(hand_sq_ / static_cast<double>(hand_samples_)) : 0;
    r.effort = driver_.effort().squared_torque;
    r.peak_torque = driver_.effort().peak_torque;
    r.saturated = driver_.motor().stats().saturated;
    r.ik_failures = driver_.task().stats().ik_failures;
    r.seconds = seconds;
    return r;
  }

 private:
  devices::HumanArmDriver& driver_;
  devices::HumanArmDriver& shadow_;
  HumanMotorModel motor_;
  devices::HumanTimeline timeline_;
  TaskSample ref_;
  Vector9 q_, qd_;
  Vector9 sum_sq_ = Vector9::Zero();
  long samples_ = 0;
  double hand_sq_ = 0.0;
  long hand_samples_ = 0;
  model::Data<9> data_;
  Tracking r_;
};

/// The scenario run as exo-sim runs it (devices::SimSession: config/sim.yaml's physics and human
/// sections, SceneFor(scenario), SimWorld with the exoskeleton and the arm, HumanArmDriver on the
/// world's ArmTorqueSource hook, the arm starting at rest in its zero (donning) pose, whole
/// cycles of sub-steps), with one change: no straps. SimWorld always holds the exoskeleton, but
/// without straps nothing couples it to the arm (the bodies have no colliders), so the arm moves
/// as if the exoskeleton were not there; its own hard stops stay. Hold, lead-in and task.
Tracking Track(const Scenario& scenario) {
  const devices::SimConfig config = devices::LoadSimConfig(test::SourcePath("config/sim.yaml"));
  const auto exo_urdf = model::LoadConfiguredExoskeleton(config.exoskeleton.string());
  const auto arm_urdf = test::ArmUrdf(scenario.subject);
  const auto model = test::Arm(scenario.subject);
  WorldParams wp;
  wp.sub_step_s = config.SubStep();
  wp.friction = config.friction;
  wp.joint_limits = config.joint_limits;
  wp.solver_iterations = config.solver_iterations;
  SceneParams scene = devices::SceneFor(scenario, wp);
  scene.straps.clear();  // the one difference to exo-sim: the exoskeleton is not attached
  SimWorld world(*exo_urdf, arm_urdf.get(), scene);
  MotorParameters motor = DefaultMotorParameters(*model);
  motor.feedforward_scale = config.feedforward_scale;
  motor.hand_stiffness.setConstant(config.hand_stiffness);
  motor.hand_damping.setConstant(config.hand_damping);
  const devices::HumanTimeline timeline{config.hold_s, config.lead_in_s};
  devices::HumanArmDriver driver(world, model, Task(scenario.task, model, scenario.name), motor,
                                 timeline);
  devices::HumanArmDriver shadow(world, model, Task(scenario.task, model, scenario.name), motor,
                                 timeline);
  RecordingDriver recorder(driver, shadow, model, motor, timeline);
  world.SetArmTorqueSource(&recorder);
  const auto period_s = static_cast<double>(config.cycle_period_ns) * 1e-9;
  const auto per_cycle = static_cast<int>(std::lround(period_s / wp.sub_step_s));
  // Until the source has been called once at or after the end of the task (its final sample).
  while (!driver.Finished(world.time_s() - wp.sub_step_s)) world.Step(per_cycle);
  world.SetArmTorqueSource(nullptr);
  return recorder.Result(world.time_s());
}

std::vector<std::string> ScenarioNames() {
  std::vector<std::string> names;
  try {
    for (const Scenario& s : test::AllScenarios()) names.push_back(s.name);
  } catch (const std::exception& e) {
    names.push_back(std::string("LOAD_ERROR: ") + e.what());
  }
  return names;
}

class HumanTrackingTest : public ::testing::TestWithParam<std::string> {};

TEST_P(HumanTrackingTest, TracksTheReferenceWithoutExoskeleton) {
  const Scenario& scenario = FindScenario(test::AllScenarios(), GetParam());
  const Tracking r = Track(scenario);
  std::printf(
      "%-22s %.2f s: joint rms %.4f max %.4f deg (hold %.2g, lead-in %.4f)  hand rms %.3f max "
      "%.3f mm  peak |tau| %.1f N m  effort %.0f N^2m^2s  saturated %llu  shadow %.1g N m\n",
      scenario.name.c_str(), r.seconds, r.joint_rms / kDeg, r.joint_max / kDeg, r.hold_max / kDeg,
      r.lead_max / kDeg, r.hand_rms * 1e3, r.hand_max * 1e3, r.peak_torque, r.effort,
      static_cast<unsigned long long>(r.saturated), r.torque_mismatch);
  // The shadow reference is the driver's own (its torques recomputed from it match exactly).
  EXPECT_EQ(r.torque_mismatch, 0.0);
  // Bounds: about 2x the worst of all 47 scenarios, measured with config/sim.yaml (13 sub-steps
  // of 0.96 ms per 12.5 ms cycle, hold 0.5 s, lead-in 1 s), so that a regression of the motor
  // model, the driver's timeline or SimWorld's arm stepping fails here instead of hiding under
  // a loose bound. What is left is semi-implicit Euler against the continuous reference,
  // O(dt qdd), largest in the punch (28.7 N m peak). Measured worst (with the hand impedance
  // of target-oriented tasks, issue 17): joint RMS 0.048 deg and max 0.146 deg (punch), lead-in
  // max 0.022 deg (punch), hold 0 (the arm rests in its zero pose, which is the reference),
  // hand RMS 0.23 mm and max 0.66 mm (punch; the joint tracker before had 0.40 / 0.61 mm in
  // fast_circle, and joint max 0.131 deg).
  // (For scale: a person follows a visual pendulum within a few degrees, and a pencil line is
  // about 1 mm wide.)
  EXPECT_LT(r.joint_rms, 0.1 * kDeg);  // 2.1x 0.048 deg
  EXPECT_LT(r.joint_max, 0.3 * kDeg);  // 2.1x 0.146 deg
  EXPECT_LT(r.lead_max, 0.05 * kDeg);  // 2.3x 0.022 deg
  // Hold: the arm starts at rest on its reference and the internal model is exact, so only
  // round-off may move it (measured exactly 0 rad in every scenario).
  EXPECT_LT(r.hold_max, 1e-9);
  if (!IsJointTask(scenario.task.kind)) {
    EXPECT_LT(r.hand_rms, 0.5e-3);  // 2.1x 0.23 mm
    EXPECT_LT(r.hand_max, 1.3e-3);  // 2.0x 0.66 mm
  }
  EXPECT_EQ(r.ik_failures, 0U);
  // The human's torques stay within the strength limits without clipping for the nominal task.
  EXPECT_EQ(r.saturated, 0U);
}

INSTANTIATE_TEST_SUITE_P(AllScenarios, HumanTrackingTest, ::testing::ValuesIn(ScenarioNames()),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                           std::string name = param.param;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(HumanMotorModelTest, ExternalTorqueShowsUpAsDeviationOverStiffness) {
  // A static posture with an unmodelled resisting torque at the elbow and the shoulder: the
  // internal model compensates gravity at the actual pose, so at rest only Kp (q_ref - q) holds
  // the load: deviation = tau_ext / Kp (the finite stiffness an exoskeleton's resistance meets).
  const auto model = test::Arm(1);
  const MotorParameters params = DefaultMotorParameters(*model);
  HumanMotorModel motor(model, params);
  ArmWorld world(1);
  TaskSample hold;
  hold.q = DefaultTaskParameters(TaskKind::kElbowFlexion).posture;
  world.SetState(hold.q, Vector9::Zero());
  Vector9 external = Vector9::Zero();
  external(5) = -2.0;  // N m against elbow flexion
  external(2) = 3.0;   // N m pushing the shoulder into flexion
  Vector9 q, qd;
  for (int k = 0; k < 8000; ++k) {  // 8 s: the slowest mode (I/Kd ~ 0.1 s) has long settled
    world.GetState(q, qd);
    world.Step(motor.Compute(q, qd, hold), external);
  }
  world.GetState(q, qd);
  const Vector9 deviation = q - hold.q;
  // Expected deviation 2/15 = 0.133 rad and 3/30 = 0.1 rad; 1e-4 rad covers the residual
  // motion after settling and Bullet's integration (measured about 1e-6 rad).
  EXPECT_NEAR(deviation(5), external(5) / params.stiffness(5), 1e-4);
  EXPECT_NEAR(deviation(2), external(2) / params.stiffness(2), 1e-4);
  EXPECT_LT(qd.cwiseAbs().maxCoeff(), 1e-4);
}

TEST(HumanMotorModelTest, TorquesSaturateAtTheStrengthLimits) {
  const auto model = test::Arm(1);
  HumanMotorModel motor(model, DefaultMotorParameters(*model));
  TaskSample far;
  far.q.setConstant(10.0);  // absurd reference: every joint wants a huge correction
  const Vector9 q = Vector9::Zero();
  const Vector9& tau = motor.Compute(q, Vector9::Zero(), far);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(std::abs(tau(i)), model->effort_limit()(i)) << i;
  EXPECT_EQ(motor.stats().saturated, 1U);
  // Strength limits from config/subjects.yaml: shoulder 60-70, elbow 70, wrist 10-12 N m.
  EXPECT_DOUBLE_EQ(model->effort_limit()(2), 70.0);
  EXPECT_DOUBLE_EQ(model->effort_limit()(5), 70.0);
  Vector9 bad = Vector9::Zero();
  bad(3) = std::nan("");
  EXPECT_TRUE(motor.Compute(bad, Vector9::Zero(), far).isZero());
  EXPECT_EQ(motor.stats().bad_inputs, 1U);
}

TEST(HumanMotorModelTest, EffortIntegratesTorque) {
  HumanEffort effort;
  Vector9 tau = Vector9::Zero();
  tau(0) = 2.0;
  tau(5) = -3.0;
  for (int k = 0; k < 1000; ++k) effort.Add(tau, 1e-3);
  EXPECT_NEAR(effort.squared_torque, 13.0, 1e-9);  // (4 + 9) N^2 m^2 x 1 s
  EXPECT_NEAR(effort.absolute_torque, 5.0, 1e-9);
  EXPECT_DOUBLE_EQ(effort.peak_torque, 3.0);
  EXPECT_NEAR(effort.time, 1.0, 1e-9);
}

}  // namespace
}  // namespace exo::sim::human
