#include "exo/controller/law/acceleration_estimate.hpp"

#include "exo/model/dynamics.hpp"
#include "exo/model/kinematics.hpp"

namespace exo::controller {

StrapJointTorque::StrapJointTorque(const model::Model<kJoints>& model)
    : model_(&model),
      frame_{model.FrameIndex("ft_ua"), model.FrameIndex("ft_fa"), model.FrameIndex("ft_ha")} {}

void StrapJointTorque::Compute(const model::Data<kJoints>& data,
                               const std::array<Wrench, kCuffs>& wrench,
                               JointVector& tau_h) const noexcept {
  tau_h.setZero();
  const model::JointRange all{0, kJoints};
  for (std::size_t c = 0; c < kCuffs; ++c) {
    Eigen::Matrix<double, 6, kJoints> j;
    FrameJacobian(*model_, data, frame_[c], all, model::ReferenceFrame::kLocal, j);
    tau_h.noalias() += j.transpose() * wrench[c];
  }
}

const JointVector& EstimateAcceleration(const model::Model<kJoints>& model,
                                        model::Data<kJoints>& data, const JointVector& q,
                                        const JointVector& qd, const JointVector& tau_applied,
                                        const JointVector& tau_h,
                                        const JointVector& friction) noexcept {
  return model::ForwardDynamics(model, data, q, qd, JointVector(tau_applied + tau_h - friction));
}

}  // namespace exo::controller
