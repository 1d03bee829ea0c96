// The subject's arm in SimWorld, driven by the human motor model through the ArmTorqueSource
// hook, is stable through the whole shoulder-abduction range the human model allows across the
// Cardan singularity at 90 deg (config/subjects.yaml: virtual_link gyration, and why).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

#include "exo/sim/human/motor_model.hpp"
#include "exo/sim/human/task.hpp"
#include "sim_test_util.hpp"

namespace exo::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The motor model tracking a task, as exo-sim wires it.
class MotorSource : public ArmTorqueSource {
 public:
  MotorSource(std::shared_ptr<const test::Model9> model, const human::TaskParameters& task)
      : model_(model),
        task_(task, model, "abduction"),
        motor_(model, human::DefaultMotorParameters(*model)) {}
  void ComputeArmTorques(const SimWorld& world, double time_s, double /*dt_s*/,
                         std::span<double> tau_nm) noexcept override {
    const UrdfMultiBody& arm = world.arm();
    test::Vector9 q, qd;
    test::ReadState(arm, *model_, q, qd);
    const test::Vector9& tau = motor_.Compute(q, qd, task_, time_s);
    for (int i = 0; i < 9; ++i) {
      tau_nm[static_cast<std::size_t>(arm.JointIndex(model_->joint_name(i)))] = tau(i);
    }
    const test::Vector9 e = motor_.reference().q - q;
    if (q.allFinite()) {
      max_error = std::max(max_error, e.cwiseAbs().maxCoeff());
    } else {
      max_error = INFINITY;
    }
    max_abduction = std::max(max_abduction, q(3));
  }
  human::Task& task() { return task_; }
  double max_error = 0.0;
  double max_abduction = -INFINITY;

 private:
  std::shared_ptr<const test::Model9> model_;
  human::Task task_;
  human::HumanMotorModel motor_;
};

TEST(ArmStabilityTest, ShoulderAbductionThroughTheSingularity) {
  const auto urdf = test::ArmUrdf(1);
  auto model = std::make_shared<const test::Model9>(test::Model9::FromUrdf(*urdf, "arm 1"));
  ASSERT_EQ(model->joint_name(3), "shoulder_abduction");
  for (double peak_speed : {0.5, 2.0, 3.5}) {
    // 10 .. 150 deg: through 90 deg twice per cycle, two cycles.
    human::TaskParameters task = human::DefaultTaskParameters(human::TaskKind::kShoulderAbduction);
    task.peak_speed = peak_speed;
    task.num_joints = 1;
    task.pendulum[0] = {3, 80.0 * kDeg, 70.0 * kDeg};
    task.duration = 2.0 * human::PendulumPeriod(task);
    SceneParams p;
    p.straps.clear();  // the arm alone responds to the hook; the exoskeleton hangs beside it
    SimWorld world(*test::ExoUrdf(), urdf.get(), p);
    MotorSource source(model, task);
    human::TaskSample start;
    source.task().Sample(0.0, start);
    std::array<double, 9> q0{}, qd0{};
    for (int i = 0; i < 9; ++i) {
      const auto j = static_cast<std::size_t>(world.arm().JointIndex(model->joint_name(i)));
      q0[j] = start.q(i);
      qd0[j] = start.qd(i);
    }
    EXPECT_TRUE(world.SetArmState(q0, qd0));
    world.SetArmTorqueSource(&source);
    world.Step(static_cast<int>(std::lround(task.duration / p.world.sub_step_s)));
    std::printf("abduction 10..150 deg at %.1f rad/s: reached %.1f deg, max joint error %.4f deg\n",
                peak_speed, source.max_abduction / kDeg, source.max_error / kDeg);
    // It crossed the singularity (reached at least 149 deg) and tracked: the motor model's
    // exact feed-forward leaves Bullet's integration error, measured 0.03 deg at 3.5 rad/s;
    // 0.5 deg is the human suite's joint bound. With 0.02 m virtual-link gyration the same run
    // diverged between 77 and 86 deg.
    EXPECT_GT(source.max_abduction, 149.0 * kDeg);
    EXPECT_LT(source.max_error, 0.5 * kDeg);
  }
}

}  // namespace
}  // namespace exo::sim
