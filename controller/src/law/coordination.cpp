#include "exo/controller/law/coordination.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "exo/model/kinematics.hpp"

namespace exo::controller {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::size_t Index(Cuff c) noexcept { return static_cast<std::size_t>(c); }

/// The major forces (F_y, F_z) of a cuff are finite (a NaN makes every comparison false, which
/// would otherwise read as "not below" and so as target-oriented).
bool Finite(const ClassifiedForces& forces, Cuff cuff) noexcept {
  const Wrench& m = forces.cuff[Index(cuff)].major;
  return std::isfinite(m(kFy)) && std::isfinite(m(kFz));
}

}  // namespace

double CoordinationRatio(double a_distal, double a_proximal) noexcept {
  if (!(a_distal > 0.0) || !(a_proximal > 0.0) || !std::isfinite(a_distal) ||
      !std::isfinite(a_proximal)) {
    return kNaN;
  }
  const double ratio = a_distal / a_proximal;
  return ratio < 1.0 ? 1.0 - a_proximal / a_distal : ratio - 1.0;
}

double CoordinationGain(double p, double lambda) noexcept {
  return 2.0 / std::numbers::pi * std::atan(lambda * p) + 1.0;
}

IntentionDistinction::IntentionDistinction(const FcmConfig& config) noexcept : config_(config) {
  for (std::size_t c = 0; c < kCuffs; ++c) {
    f_mc_c_norm_[c] = std::hypot(config.f_mc_c[c][0], config.f_mc_c[c][1]);
  }
}

bool IntentionDistinction::Below(const ClassifiedForces& forces, Cuff cuff) const noexcept {
  const std::size_t c = Index(cuff);
  const Wrench& m = forces.cuff[c].major;
  return std::fabs(m(kFy)) < config_.threshold[c][0] && std::fabs(m(kFz)) < config_.threshold[c][1];
}

double IntentionDistinction::Magnitude(const ClassifiedForces& forces, Cuff cuff) const noexcept {
  const std::size_t c = Index(cuff);
  const Wrench& m = forces.cuff[c].major;
  return std::hypot(m(kFy), m(kFz)) / f_mc_c_norm_[c];
}

IntentResult IntentionDistinction::Decide(bool joint, bool target, double a_distal,
                                          double a_proximal, double lambda) const noexcept {
  IntentResult r;
  r.a_distal = a_distal;
  r.a_proximal = a_proximal;
  if (joint) {
    r.intent = Intent::kJoint;  // Strategy 2: tau_c = 0
    return r;
  }
  if (!target) return r;  // neither branch: no coordination (kNone)
  const double p = CoordinationRatio(a_distal, a_proximal);
  if (!std::isfinite(p)) return r;  // undefined ratio: no coordination (kNone)
  r.intent = Intent::kTarget;
  r.p = p;
  r.k_c = CoordinationGain(p, lambda);
  return r;
}

IntentResult IntentionDistinction::Elbow(const ClassifiedForces& forces) const noexcept {
  const bool valid = Finite(forces, Cuff::kForearm) && Finite(forces, Cuff::kUpperArm);
  const bool below_e = Below(forces, Cuff::kForearm);
  const bool below_s = Below(forces, Cuff::kUpperArm);
  const bool joint = valid && (below_e || below_s);
  const bool target = valid && !below_e && !below_s;
  return Decide(joint, target, Magnitude(forces, Cuff::kForearm),
                Magnitude(forces, Cuff::kUpperArm), config_.lambda_elbow);
}

IntentResult IntentionDistinction::Wrist(const ClassifiedForces& forces) const noexcept {
  const bool valid = Finite(forces, Cuff::kHand) && Finite(forces, Cuff::kForearm) &&
                     Finite(forces, Cuff::kUpperArm);
  const bool below_w = Below(forces, Cuff::kHand);
  const bool below_es = Below(forces, Cuff::kForearm) && Below(forces, Cuff::kUpperArm);
  const bool joint = valid && (below_w || below_es);
  const bool target = valid && !below_w && !below_es;
  const double a_es = Magnitude(forces, Cuff::kForearm) + Magnitude(forces, Cuff::kUpperArm);
  return Decide(joint, target, Magnitude(forces, Cuff::kHand), a_es, config_.lambda_wrist);
}

CoordinationMechanism::CoordinationMechanism(const model::Model<kJoints>& model,
                                             const FcmConfig& config)
    : model_(&model), config_(config), idm_(config) {
  frame_ = {model.FrameIndex("ft_ua"), model.FrameIndex("ft_fa"), model.FrameIndex("ft_ha")};
  // The selection matrices of eq. tau_fcm: E_4x4 on rows 1-4, [O_1x5; E_5x5] on rows 2-6,
  // [O_1x8; E_8x8] on rows 2-9.
  range_ = {model.Range("SC1", "SH2"), model.Range("SC2", "EL2"), model.Range("SC2", "WR3")};
}

void CoordinationMechanism::Compute(const model::Data<kJoints>& data,
                                    const ClassifiedForces& forces, FcmResult& out) const noexcept {
  out.elbow = idm_.Elbow(forces);
  out.wrist = idm_.Wrist(forces);
  // F_c^s: the uncoupled component F_x^s, used directly (no conflict with a major component).
  out.f_c[0] = forces.cuff[0].coordination_uncoupled;
  // F_c^e, F_c^w: uncoupled F_x plus the coupled F_y, F_z, scaled by k_c (0 unless the IDM
  // found a target-oriented intent).
  out.f_c[1] =
      out.elbow.k_c * (forces.cuff[1].coordination_uncoupled + forces.cuff[1].coordination_coupled);
  out.f_c[2] =
      out.wrist.k_c * (forces.cuff[2].coordination_uncoupled + forces.cuff[2].coordination_coupled);
  out.tau_raw.setZero();
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const model::JointRange r = range_[c];
    Eigen::Matrix<double, 6, 8> j = Eigen::Matrix<double, 6, 8>::Zero();
    FrameJacobian(*model_, data, frame_[c], r, model::ReferenceFrame::kLocal, j.leftCols(r.count));
    out.tau_raw.segment(r.first, r.count).noalias() += j.leftCols(r.count).transpose() * out.f_c[c];
  }
  out.tau = config_.gain.cwiseProduct(out.tau_raw);
}

}  // namespace exo::controller
