#include "exo/controller/law/binding_alignment.hpp"

#include <cmath>
#include <numbers>

#include "exo/model/kinematics.hpp"

namespace exo::controller {

BasPairGains BasGains(double force, double f_max) noexcept {
  BasPairGains g;
  // Saturation: |F| > F_max -> F_max sgn(F) (Strategy 1, step 2).
  g.force = std::fabs(force) > f_max ? std::copysign(f_max, force) : force;
  const double angle = std::fabs(std::numbers::pi * g.force / f_max);
  g.k_f = (std::sin(angle) + 1.0) / 2.0;  // on the major force
  g.k_t = (std::cos(angle) + 1.0) / 2.0;  // on the assistant torque
  return g;
}

BindingAlignment::BindingAlignment(const model::Model<kJoints>& model, const BasConfig& config)
    : model_(&model), config_(config) {
  frame_ = {model.FrameIndex("ft_ua"), model.FrameIndex("ft_fa"), model.FrameIndex("ft_ha")};
  range_ = {model.Range("SC2", "SH2"), model.Range("EL1", "EL2"), model.Range("WR1", "WR3")};
}

void BindingAlignment::Compute(const model::Data<kJoints>& data, const ClassifiedForces& forces,
                               BasResult& out) const noexcept {
  out.tau_raw.setZero();
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const CuffComponents& in = forces.cuff[c];
    const double f_max_y = config_.f_max[c][0];
    const double f_max_z = config_.f_max[c][1];
    // Pair 0: major F_y with assistant T_z; pair 1: major F_z with assistant T_y.
    const BasPairGains gy = BasGains(in.major(kFy), f_max_y);
    const BasPairGains gz = BasGains(in.major(kFz), f_max_z);
    out.gains[c] = {gy, gz};
    Wrench& f = out.f_a[c];
    f.setZero();
    f(kFy) = gy.k_f * gy.force;  // F_y' = k_f F_y (saturated)
    f(kFz) = gz.k_f * gz.force;
    f(kTz) = gy.k_t * in.assistant(kTz);  // T_z' = k_t(F_y) T_z
    f(kTy) = gz.k_t * in.assistant(kTy);  // T_y' = k_t(F_z) T_y
    // T_x: the hand's is a major component without a pair (passes unchanged); the upper arm's
    // and forearm's are redundant (already attenuated by the classifier).
    f(kTx) = in.major(kTx) + in.redundant(kTx);
    const model::JointRange r = range_[c];
    Eigen::Matrix<double, 6, 3> j = Eigen::Matrix<double, 6, 3>::Zero();
    FrameJacobian(*model_, data, frame_[c], r, model::ReferenceFrame::kLocal, j.leftCols(r.count));
    out.tau_raw.segment(r.first, r.count).noalias() = j.leftCols(r.count).transpose() * f;
  }
  out.tau = config_.gain.cwiseProduct(out.tau_raw);
}

}  // namespace exo::controller
