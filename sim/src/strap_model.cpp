#include "exo/sim/strap_model.hpp"

#include <LinearMath/btQuaternion.h>

#include <cmath>
#include <stdexcept>

namespace exo::sim {
namespace {

void CheckGains(const StrapParams& p, const btVector3& v, const char* key) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i]) || v[i] < 0.0) {
      throw std::runtime_error("strap '" + p.name + "': " + key + "[" + std::to_string(i) +
                               "] = " + std::to_string(v[i]) + " (expected a finite value >= 0)");
    }
  }
}

int FindLink(const StrapParams& p, const BodyKinematics& body, const std::string& link,
             const char* key) {
  try {
    const int index = body.body().LinkIndex(link);
    if (body.body().body_link(index) < 0) {
      throw std::runtime_error("the root link is fixed to the world");
    }
    return index;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("strap '" + p.name + "': " + key + " '" + link + "': " + e.what());
  }
}

}  // namespace

StrapParams DefaultStrapParams(const std::string& name) {
  StrapParams p;
  p.name = name;
  if (name == "UA") {
    p.human_link = "upper_arm";
    p.cuff_link = "cuff_ua";
    p.damping_angular = btVector3(0.02, 0.1, 0.1);
  } else if (name == "FA") {
    p.human_link = "forearm";
    p.cuff_link = "cuff_fa";
    p.damping_angular = btVector3(0.01, 0.05, 0.05);
  } else if (name == "HA") {
    p.human_link = "hand";
    p.cuff_link = "cuff_ha";
    p.damping_angular = btVector3(0.005, 0.02, 0.02);
  } else {
    throw std::runtime_error("no default strap '" + name + "' (expected UA, FA or HA)");
  }
  return p;
}

btVector3 RotationVector(const btMatrix3x3& rotation) noexcept {
  btQuaternion q;
  rotation.getRotation(q);
  if (q.getW() < 0.0) q = -q;  // angle in [0, pi]
  const btVector3 v(q.getX(), q.getY(), q.getZ());
  const double s = v.length();
  if (s < 1e-12) return 2.0 * v;  // small angle: r = 2 v to first order (exact to O(|v|^3))
  return v * (2.0 * std::atan2(s, q.getW()) / s);
}

btMatrix3x3 RotationFromVector(const btVector3& rotation_vector) noexcept {
  const double angle = rotation_vector.length();
  if (angle < 1e-300) return btMatrix3x3::getIdentity();
  return btMatrix3x3(btQuaternion(rotation_vector / angle, angle));
}

StrapModel::StrapModel(const StrapParams& params, const BodyKinematics& human,
                       const BodyKinematics& exo)
    : params_(params) {
  CheckGains(params_, params_.stiffness_linear, "stiffness_linear");
  CheckGains(params_, params_.damping_linear, "damping_linear");
  CheckGains(params_, params_.stiffness_angular, "stiffness_angular");
  CheckGains(params_, params_.damping_angular, "damping_angular");
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(params_.offset_position[i]) || !std::isfinite(params_.offset_rotation[i])) {
      throw std::runtime_error("strap '" + params_.name + "': donning offset is not finite");
    }
  }
  human_frame_ = FindLink(params_, human, params_.human_link, "human_link");
  cuff_frame_ = FindLink(params_, exo, params_.cuff_link, "cuff_link");
  human_link_ = human.body().body_link(human_frame_);
  cuff_link_ = exo.body().body_link(cuff_frame_);
  const btTransform segment = human.UrdfFrame(human_frame_);
  const btTransform cuff = exo.UrdfFrame(cuff_frame_);
  const btTransform offset(RotationFromVector(params_.offset_rotation), params_.offset_position);
  segment_to_attachment_ = segment.inverse() * cuff * offset;
  Compute(human, exo);
}

double StrapEngagement::Factor(double time_s) const noexcept {
  if (!(time_s >= attach_s)) return 0.0;
  if (!(engage_s > 0.0)) return 1.0;
  const double x = (time_s - attach_s) / engage_s;
  if (x >= 1.0) return 1.0;
  return x * x * (3.0 - 2.0 * x);
}

void StrapEngagement::Validate() const {
  if (!std::isfinite(attach_s) || attach_s < 0.0 || attach_s > 3600.0) {
    throw std::runtime_error("straps.attach_s = " + std::to_string(attach_s) +
                             " (expected a time in [0, 3600] s)");
  }
  if (!std::isfinite(engage_s) || engage_s < 0.0 || engage_s > 10.0) {
    throw std::runtime_error("straps.engage_s = " + std::to_string(engage_s) +
                             " (expected a duration in [0, 10] s)");
  }
}

void StrapModel::Seat(const BodyKinematics& human, const BodyKinematics& exo) noexcept {
  const btTransform offset(RotationFromVector(params_.offset_rotation), params_.offset_position);
  segment_to_attachment_ =
      human.UrdfFrame(human_frame_).inverse() * exo.UrdfFrame(cuff_frame_) * offset;
}

void StrapModel::Compute(const BodyKinematics& human, const BodyKinematics& exo,
                         double engagement) noexcept {
  const btTransform attachment = human.UrdfFrame(human_frame_) * segment_to_attachment_;
  const btTransform cuff = exo.UrdfFrame(cuff_frame_);
  const btMatrix3x3& ra = attachment.getBasis();
  const btMatrix3x3 ra_t = ra.transpose();
  const btVector3& p = cuff.getOrigin();
  const LinkMotion& h = human.link(human_link_);
  const LinkMotion& c = exo.link(cuff_link_);
  const btVector3 d = ra_t * (p - attachment.getOrigin());
  const btVector3 r = RotationVector(ra_t * cuff.getBasis());
  const btVector3 v_rel = ra_t * (c.PointVelocity(p) - h.PointVelocity(p));
  const btVector3 w_rel = ra_t * (c.angular - h.angular);
  const btVector3 f_a =
      engagement * (-(params_.stiffness_linear * d) - params_.damping_linear * v_rel);
  const btVector3 t_a =
      engagement * (-(params_.stiffness_angular * r) - params_.damping_angular * w_rel);
  state_.force = ra * f_a;
  state_.torque = ra * t_a;
  state_.point = p;
  state_.displacement = d;
  state_.rotation = r;
  state_.attachment = attachment;
}

void StrapModel::Apply(const BodyKinematics& human, const BodyKinematics& exo) const noexcept {
  const btVector3& f = state_.force;
  const btVector3& p = state_.point;
  const btVector3 arm_cuff = p - exo.link(cuff_link_).com_pose.getOrigin();
  const btVector3 arm_human = p - human.link(human_link_).com_pose.getOrigin();
  btMultiBody& e = exo.body().multibody();
  btMultiBody& hb = human.body().multibody();
  e.addLinkForce(cuff_link_, f);
  e.addLinkTorque(cuff_link_, state_.torque + arm_cuff.cross(f));
  hb.addLinkForce(human_link_, -f);
  hb.addLinkTorque(human_link_, -state_.torque - arm_human.cross(f));
}

}  // namespace exo::sim
