#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/model/dynamics.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/sim/human/motor_model.hpp"

namespace exo::sim::human {

MotorParameters DefaultMotorParameters(const Model9& model) {
  MotorParameters p;
  // Joint stiffness of the moving arm: elbow 2-20 N m/rad during cyclic movement (Bennett et
  // al. 1992), shoulder and elbow about 10-50 N m/rad during multi-joint reaching (Gomi and
  // Kawato 1997); the shoulder girdle is held stiffer, forearm and wrist a few N m/rad.
  p.stiffness << 40, 40, 30, 30, 15, 15, 3, 3, 3;
  // Viscosity: 0.1-1 N m s/rad at the elbow (Bennett et al. 1992), scaled alike.
  p.damping << 2.0, 2.0, 1.0, 1.0, 0.5, 1.0, 0.2, 0.2, 0.2;
  // Hand impedance in target-oriented tasks, on top of the joints': the stiffness of the hand
  // measured in the horizontal plane is 300-800 N/m at rest (Mussa-Ivaldi, Hogan and Bizzi
  // 1985) and lower while moving, 100-400 N/m (Gomi and Kawato 1997); the joint gains above
  // give about 100-200 N/m at the hand, so 300 N/m more puts the total within the postural
  // range. Viscosity 5-20 N s/m (Tsuji et al. 1995): 10 N s/m.
  p.hand_stiffness = Eigen::Vector3d::Constant(300.0);
  p.hand_damping = Eigen::Vector3d::Constant(10.0);
  p.max_torque = model.effort_limit();
  p.feedforward_scale = 1.0;
  return p;
}

double MotorNoiseParams::Shape(int joint, double t) const noexcept {
  if (joint < 0 || joint >= 9 || num_sines <= 0) return 0.0;
  const auto j = static_cast<std::size_t>(joint);
  const int k_end = std::min(num_sines, kMaxSines);
  double sum = 0.0;
  for (int k = 0; k < k_end; ++k) {
    const auto i = static_cast<std::size_t>(k);
    sum += std::sin(omega[j][i] * t + phase[j][i]);
  }
  return std::sqrt(2.0 / static_cast<double>(k_end)) * sum;
}

void HumanEffort::Add(const Vector9& tau, double dt) noexcept {
  squared_torque += tau.squaredNorm() * dt;
  absolute_torque += tau.cwiseAbs().sum() * dt;
  peak_torque = std::max(peak_torque, tau.cwiseAbs().maxCoeff());
  time += dt;
}

HumanMotorModel::HumanMotorModel(std::shared_ptr<const Model9> model,
                                 const MotorParameters& parameters)
    : model_(std::move(model)), parameters_(parameters) {
  if (!model_) throw std::runtime_error("HumanMotorModel: no arm model");
  auto check = [](const Vector9& v, const char* name) {
    if (!v.allFinite() || (v.array() < 0.0).any()) {
      throw std::runtime_error(std::string("HumanMotorModel: ") + name +
                               " must be finite and >= 0 for every joint");
    }
  };
  check(parameters_.stiffness, "stiffness");
  check(parameters_.damping, "damping");
  check(parameters_.max_torque, "max_torque");
  const auto check3 = [](const Eigen::Vector3d& v, const char* name) {
    if (!v.allFinite() || (v.array() < 0.0).any()) {
      throw std::runtime_error(std::string("HumanMotorModel: ") + name +
                               " must be finite and >= 0 on every axis");
    }
  };
  check3(parameters_.hand_stiffness, "hand_stiffness");
  check3(parameters_.hand_damping, "hand_damping");
  if ((parameters_.hand_stiffness.array() > 0.0).any() ||
      (parameters_.hand_damping.array() > 0.0).any()) {
    hand_frame_ = model_->FrameIndex("hand_end");  // throws naming the model
  }
  if (!std::isfinite(parameters_.feedforward_scale) || parameters_.feedforward_scale < 0.0) {
    throw std::runtime_error("HumanMotorModel: feedforward_scale must be finite and >= 0");
  }
  const MotorNoiseParams& n = parameters_.noise;
  if (!std::isfinite(n.base_nm) || n.base_nm < 0.0 || !std::isfinite(n.signal_fraction) ||
      n.signal_fraction < 0.0) {
    throw std::runtime_error(
        "HumanMotorModel: noise base_nm and signal_fraction must be finite and >= 0");
  }
  if (n.num_sines < 0 || n.num_sines > MotorNoiseParams::kMaxSines) {
    throw std::runtime_error("HumanMotorModel: noise num_sines " + std::to_string(n.num_sines) +
                             " outside [0, " + std::to_string(MotorNoiseParams::kMaxSines) + "]");
  }
  for (std::size_t j = 0; j < 9; ++j) {
    for (std::size_t k = 0; k < static_cast<std::size_t>(n.num_sines); ++k) {
      if (!std::isfinite(n.omega[j][k]) || !std::isfinite(n.phase[j][k])) {
        throw std::runtime_error("HumanMotorModel: noise frequencies and phases must be finite");
      }
    }
  }
}

const Vector9& HumanMotorModel::Compute(const Vector9& q, const Vector9& qd, const TaskSample& ref,
                                        double time_s) noexcept {
  ++stats_.calls;
  if (!q.allFinite() || !qd.allFinite()) {
    ++stats_.bad_inputs;
    tau_.setZero();
    noise_.setZero();
    return tau_;
  }
  // One RNEA pass gives M(q) qdd_ref + h(q, qd) + g(q).
  const Vector9& feedforward = exo::model::Rnea(*model_, data_, q, qd, ref.qdd);
  tau_ = parameters_.feedforward_scale * feedforward +
         parameters_.stiffness.cwiseProduct(ref.q - q) +
         parameters_.damping.cwiseProduct(ref.qd - qd);
  hand_force_.setZero();
  if (ref.has_target && hand_frame_ >= 0) {
    // Rnea ran ForwardKinematics(q) on data_: the hand's placement and Jacobian from it.
    Eigen::Isometry3d hand = Eigen::Isometry3d::Identity();
    exo::model::FramePlacement(*model_, data_, hand_frame_, hand);
    exo::model::FrameJacobian(*model_, data_, hand_frame_, exo::model::JointRange{0, 9},
                              exo::model::ReferenceFrame::kWorldAligned, hand_jacobian_);
    const Eigen::Vector3d hand_velocity = hand_jacobian_.topRows<3>() * qd;
    hand_force_ = std::clamp(ref.hand_weight, 0.0, 1.0) *
                  (parameters_.hand_stiffness.cwiseProduct(ref.p - hand.translation()) +
                   parameters_.hand_damping.cwiseProduct(ref.pd - hand_velocity));
    tau_.noalias() += hand_jacobian_.topRows<3>().transpose() * hand_force_;
  }
  // Signal-dependent noise on the command, before the saturation (the command cannot exceed
  // the person's strength, noise included). Skipped when off, so the torques stay bit for bit
  // those of the noise-free model.
  const MotorNoiseParams& n = parameters_.noise;
  if (n.enabled()) {
    for (int j = 0; j < 9; ++j) {
      noise_(j) = (n.base_nm + n.signal_fraction * std::abs(tau_(j))) * n.Shape(j, time_s);
    }
    tau_ += noise_;
  }
  const Vector9 clipped = tau_.cwiseMax(-parameters_.max_torque).cwiseMin(parameters_.max_torque);
  if (clipped != tau_) ++stats_.saturated;
  tau_ = clipped;
  return tau_;
}

const Vector9& HumanMotorModel::Compute(const Vector9& q, const Vector9& qd, Task& task,
                                        double t) noexcept {
  task.Sample(t, sample_);
  return Compute(q, qd, sample_, t);
}

}  // namespace exo::sim::human
