#include "exo/sim/body_kinematics.hpp"

#include <algorithm>

namespace exo::sim {

BodyKinematics::BodyKinematics(UrdfMultiBody& body) : body_(&body) {
  // getNumLinks() is never negative, but clang-analyzer cannot know it and follows a path with a
  // negative size into btAlignedObjectArray::resize (a false "null m_data" report in Bullet's
  // header, where a NOLINT cannot go): the std::max states the invariant.
  const int n = std::max(body.multibody().getNumLinks(), 0) + 1;
  omega_.resize(n, btVector3(0, 0, 0));
  vel_.resize(n, btVector3(0, 0, 0));
  motion_.resize(n, LinkMotion{});
  Refresh();
}

void BodyKinematics::Refresh() noexcept {
  btMultiBody& mb = body_->multibody();
  body_->UpdateKinematics();
  mb.compTreeLinkVelocities(&omega_[0], &vel_[0]);
  motion_[0].com_pose = mb.getBaseWorldTransform();
  motion_[0].linear.setZero();
  motion_[0].angular.setZero();
  for (int i = 0; i < mb.getNumLinks(); ++i) {
    LinkMotion& m = motion_[i + 1];
    m.com_pose = mb.getLink(i).m_cachedWorldTransform;
    const btMatrix3x3& r = m.com_pose.getBasis();
    m.linear = r * vel_[i + 1];
    m.angular = r * omega_[i + 1];
  }
}

}  // namespace exo::sim
