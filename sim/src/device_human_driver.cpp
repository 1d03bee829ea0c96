#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/model/kinematics.hpp"
#include "exo/sim/devices/human_driver.hpp"

namespace exo::sim::devices {

HumanArmDriver::HumanArmDriver(const SimWorld& world, std::shared_ptr<const human::Model9> model,
                               human::Task task, const human::MotorParameters& motor,
                               const HumanTimeline& timeline)
    : model_(std::move(model)), task_(std::move(task)), motor_(model_, motor), timeline_(timeline) {
  if (!world.has_arm()) throw std::runtime_error("human: the world has no arm");
  if (!(timeline.hold_s >= 0.0) || !(timeline.lead_in_s >= 0.0)) {
    throw std::runtime_error("human.hold_s / human.lead_in_s must be >= 0");
  }
  const UrdfMultiBody& arm = world.arm();
  for (int i = 0; i < 9; ++i) {
    const int j = arm.JointIndex(model_->joint_name(i));  // throws naming the joint
    arm_joint_[static_cast<std::size_t>(i)] = j;
    arm_link_[static_cast<std::size_t>(i)] = arm.joint_link(j);
  }
  human::Vector9 qd;
  ReadArm(world, donning_q_, qd);
  task_.Sample(0.0, start_);
  if (start_.has_target) hand_frame_ = task_.hand_frame();
}

void HumanArmDriver::ReadArm(const SimWorld& world, human::Vector9& q,
                             human::Vector9& qd) const noexcept {
  const btMultiBody& mb = world.arm().multibody();
  for (int i = 0; i < 9; ++i) {
    const int link = arm_link_[static_cast<std::size_t>(i)];
    q(i) = mb.getJointPos(link);
    qd(i) = mb.getJointVel(link);
  }
}

void HumanArmDriver::ReferenceAt(double time_s, human::TaskSample& out) noexcept {
  const double lead_start = timeline_.hold_s;
  const double task_start = timeline_.hold_s + timeline_.lead_in_s;
  if (time_s >= task_start) {
    task_.Sample(time_s - task_start, out);
    return;
  }
  out.has_target = false;
  out.p.setZero();
  out.pd.setZero();
  out.pdd.setZero();
  out.ik_residual = 0.0;
  out.hand_weight = 0.0;
  if (time_s < lead_start || timeline_.lead_in_s <= 0.0) {
    out.q = donning_q_;
    out.qd.setZero();
    out.qdd.setZero();
    return;
  }
  const double t_len = timeline_.lead_in_s;
  const double s = (time_s - lead_start) / t_len;
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double p = 10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2;
  const double dp = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / t_len;
  const double ddp = (60.0 * s - 180.0 * s2 + 120.0 * s3) / (t_len * t_len);
  const human::Vector9 delta = start_.q - donning_q_;
  out.q = donning_q_ + p * delta;
  out.qd = dp * delta;
  out.qdd = ddp * delta;
  if (hand_frame_ >= 0) {
    // The hand target of the move (pdd is not used by the motor model and stays zero).
    exo::model::ForwardKinematics(*model_, *data_, out.q);
    Eigen::Isometry3d hand = Eigen::Isometry3d::Identity();
    exo::model::FramePlacement(*model_, *data_, hand_frame_, hand);
    exo::model::FrameJacobian(*model_, *data_, hand_frame_, exo::model::JointRange{0, 9},
                              exo::model::ReferenceFrame::kWorldAligned, jacobian_);
    out.has_target = true;
    out.p = hand.translation();
    out.pd = jacobian_.topRows<3>() * out.qd;
    out.hand_weight = p;
  }
}

void HumanArmDriver::ComputeArmTorques(const SimWorld& world, double time_s, double dt_s,
                                       std::span<double> tau_nm) noexcept {
  human::Vector9 q;
  human::Vector9 qd;
  ReadArm(world, q, qd);
  ReferenceAt(time_s, sample_);
  const human::Vector9& tau = motor_.Compute(q, qd, sample_, time_s);  // noise at simulated time
  effort_.Add(tau, dt_s);
  for (int i = 0; i < 9; ++i) {
    const auto j = static_cast<std::size_t>(arm_joint_[static_cast<std::size_t>(i)]);
    if (j < tau_nm.size()) tau_nm[j] = tau(i);
  }
}

}  // namespace exo::sim::devices
