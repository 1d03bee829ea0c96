#include "exo/sim/multibody_builder.hpp"

#include <LinearMath/btMatrix3x3.h>
#include <LinearMath/btQuaternion.h>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

namespace exo::sim {
namespace {

btTransform ToBullet(const urdf::Pose& pose) {
  const btQuaternion q(pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w);
  return btTransform(q.normalized(), btVector3(pose.position.x, pose.position.y, pose.position.z));
}

/// One URDF link in Bullet terms, all at q = 0.
struct LinkSetup {
  const urdf::Link* link = nullptr;
  const urdf::Joint* joint = nullptr;  // joint from the parent (null for the root)
  int parent = -2;                     // Bullet index of the parent, -1 = base
  btTransform urdf_world;              // URDF link frame in the world
  btTransform bullet_world;            // Bullet link frame (COM, principal axes) in the world
  double mass = 0.0;
  btVector3 principal_inertia{0, 0, 0};  // [kg m^2], diagonal in the Bullet frame
};

/// COM frame with principal axes, and the principal moments, of a link with an <inertial>.
void PrincipalFrame(const urdf::Inertial& in, const btTransform& link_world, LinkSetup& setup) {
  const btTransform inertial_world = link_world * ToBullet(in.origin);
  btMatrix3x3 tensor(in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz);
  btMatrix3x3 rotation;
  rotation.setIdentity();
  // Jacobi: afterwards tensor is diagonal and old = rotation * new * rotation^T, i.e. the
  // columns of `rotation` are the principal axes in the inertial frame.
  tensor.diagonalize(rotation, 1e-14, 100);
  // Keep a proper rotation (Jacobi sweeps give one, but be sure of the handedness).
  if (rotation.determinant() < 0.0) {
    rotation.setValue(-rotation[0][0], rotation[0][1], rotation[0][2], -rotation[1][0],
                      rotation[1][1], rotation[1][2], -rotation[2][0], rotation[2][1],
                      rotation[2][2]);
  }
  setup.mass = in.mass;
  setup.principal_inertia = btVector3(tensor[0][0], tensor[1][1], tensor[2][2]);
  setup.bullet_world = inertial_world * btTransform(rotation, btVector3(0, 0, 0));
}

/// The same for a rigid body made of several URDF links (a carrier and the fixed links it
/// carries, `parts` indexes `links`): total mass, common centre of mass, and the inertia about
/// it by the parallel-axis theorem, all in world axes at q = 0, then its principal axes.
void CompositeFrame(const std::vector<LinkSetup>& links, const std::vector<std::size_t>& parts,
                    LinkSetup& setup) {
  double mass = 0.0;
  btVector3 com(0, 0, 0);
  for (const std::size_t i : parts) {
    const urdf::Inertial& in = *links[i].link->inertial;
    mass += in.mass;
    com += in.mass * (links[i].urdf_world * ToBullet(in.origin)).getOrigin();
  }
  com /= mass;
  btMatrix3x3 tensor(0, 0, 0, 0, 0, 0, 0, 0, 0);
  for (const std::size_t i : parts) {
    const urdf::Inertial& in = *links[i].link->inertial;
    const btTransform frame = links[i].urdf_world * ToBullet(in.origin);
    const btMatrix3x3 local(in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz);
    const btMatrix3x3& r = frame.getBasis();
    const btVector3 d = frame.getOrigin() - com;
    const btMatrix3x3 shift(d.dot(d) - d.x() * d.x(), -d.x() * d.y(), -d.x() * d.z(),
                            -d.y() * d.x(), d.dot(d) - d.y() * d.y(), -d.y() * d.z(),
                            -d.z() * d.x(), -d.z() * d.y(), d.dot(d) - d.z() * d.z());
    const btMatrix3x3 world = r * local * r.transpose();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) tensor[a][b] += world[a][b] + in.mass * shift[a][b];
    }
  }
  btMatrix3x3 rotation;
  rotation.setIdentity();
  tensor.diagonalize(rotation, 1e-14, 100);
  if (rotation.determinant() < 0.0) {
    rotation.setValue(-rotation[0][0], rotation[0][1], rotation[0][2], -rotation[1][0],
                      rotation[1][1], rotation[1][2], -rotation[2][0], rotation[2][1],
                      rotation[2][2]);
  }
  setup.mass = mass;
  setup.principal_inertia = btVector3(tensor[0][0], tensor[1][1], tensor[2][2]);
  setup.bullet_world = btTransform(rotation, com);
}

}  // namespace

UrdfMultiBody::UrdfMultiBody(const urdf::ModelInterface& urdf, std::string_view source,
                             const MultiBodyOptions& options) {
  const urdf::LinkConstSharedPtr root = urdf.getRoot();
  if (!root) throw std::runtime_error(std::string(source) + ": the URDF has no root link");

  // Depth-first order from the root: parents get smaller indices, as btMultiBody requires.
  std::vector<LinkSetup> links;
  LinkSetup base;
  base.link = root.get();
  base.parent = -2;
  base.urdf_world = options.base_pose;
  base.bullet_world = options.base_pose;  // fixed base: its frame is the root link frame
  links.push_back(base);
  std::vector<std::pair<const urdf::Link*, int>> stack{{root.get(), -1}};
  while (!stack.empty()) {
    const auto [link, index] = stack.back();
    stack.pop_back();
    const int slot = index + 1;  // links[0] is the base (index -1)
    const LinkSetup parent = links[static_cast<std::size_t>(slot)];
    // Push children in reverse so they come out in urdfdom's order.
    for (std::size_t k = link->child_joints.size(); k-- > 0;) {
      const urdf::Joint* joint = link->child_joints[k].get();
      const urdf::Link* child = link->child_links[k].get();
      if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS &&
          joint->type != urdf::Joint::FIXED) {
        throw std::runtime_error(std::string(source) + ": joint '" + joint->name +
                                 "': type is not supported (expected revolute, continuous or "
                                 "fixed)");
      }
      LinkSetup s;
      s.link = child;
      s.joint = joint;
      s.parent = index;
      s.urdf_world = parent.urdf_world * ToBullet(joint->parent_to_joint_origin_transform);
      s.bullet_world = s.urdf_world;
      links.push_back(s);
      stack.emplace_back(child, static_cast<int>(links.size()) - 2);
    }
  }

  // Carriers: the URDF link (slot) whose rigid body each URDF link belongs to; itself unless
  // it hangs on a fixed joint and fixed links are merged.
  const std::size_t num_urdf = links.size();
  std::vector<std::size_t> carrier(num_urdf);
  for (std::size_t i = 0; i < num_urdf; ++i) {
    const LinkSetup& s = links[i];
    const bool merged = i > 0 && options.merge_fixed_links && s.joint->type == urdf::Joint::FIXED;
    carrier[i] = merged ? carrier[static_cast<std::size_t>(s.parent) + 1] : i;
  }
  // Mass properties of each carrier: its own inertial, or the sum over everything it carries.
  for (std::size_t c = 1; c < num_urdf; ++c) {
    if (carrier[c] != c) continue;
    std::vector<std::size_t> parts;
    for (std::size_t i = c; i < num_urdf; ++i) {
      if (carrier[i] == c && links[i].link->inertial) parts.push_back(i);
    }
    if (parts.size() == 1 && parts[0] == c) {
      PrincipalFrame(*links[c].link->inertial, links[c].urdf_world, links[c]);
    } else if (!parts.empty()) {
      CompositeFrame(links, parts, links[c]);
    }
  }

  // Bullet indices of the carriers (base = -1), and ids of merged links after them.
  std::vector<int> bullet_index(num_urdf, -1);
  int num_links = 0;
  for (std::size_t i = 1; i < num_urdf; ++i) {
    if (carrier[i] == i) bullet_index[i] = num_links++;
  }
  std::vector<int> id(num_urdf, -1);
  int next_merged = num_links;
  for (std::size_t i = 1; i < num_urdf; ++i) {
    id[i] = carrier[i] == i ? bullet_index[i] : next_merged++;
  }
  const std::size_t num_ids = static_cast<std::size_t>(next_merged) + 1;

  body_ = std::make_unique<btMultiBody>(num_links, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true,
                                        /*canSleep=*/false);
  body_->setBaseWorldTransform(options.base_pose);
  link_names_.assign(num_ids, std::string());
  link_to_urdf_.assign(num_ids, btTransform::getIdentity());
  carrier_link_.assign(num_ids, -1);
  for (std::size_t i = 0; i < num_urdf; ++i) {
    const LinkSetup& s = links[i];
    const std::size_t slot = static_cast<std::size_t>(id[i]) + 1;
    const LinkSetup& body_setup = links[carrier[i]];
    link_names_[slot] = s.link->name;
    link_to_urdf_[slot] = body_setup.bullet_world.inverse() * s.urdf_world;
    carrier_link_[slot] = bullet_index[carrier[i]];
    if (i == 0 || carrier[i] != i) continue;
    const int link = bullet_index[i];
    const std::size_t parent_urdf = carrier[static_cast<std::size_t>(s.parent) + 1];
    const int parent = bullet_index[parent_urdf];
    const LinkSetup& p = links[parent_urdf];
    const btMatrix3x3& r_parent = p.bullet_world.getBasis();
    const btMatrix3x3& r_this = s.bullet_world.getBasis();
    // Rotation taking parent-frame coordinates to this frame's, at q = 0.
    btQuaternion parent_to_this;
    (r_this.transpose() * r_parent).getRotation(parent_to_this);
    const btVector3 pivot = s.urdf_world.getOrigin();  // the joint centre
    const btVector3 parent_com_to_pivot =
        r_parent.transpose() * (pivot - p.bullet_world.getOrigin());
    const btVector3 pivot_to_com = r_this.transpose() * (s.bullet_world.getOrigin() - pivot);
    if (s.joint->type == urdf::Joint::FIXED) {
      body_->setupFixed(link, s.mass, s.principal_inertia, parent, parent_to_this,
                        parent_com_to_pivot, pivot_to_com);
      continue;
    }
    btVector3 axis(s.joint->axis.x, s.joint->axis.y, s.joint->axis.z);
    axis.normalize();
    const btVector3 axis_this = r_this.transpose() * (s.urdf_world.getBasis() * axis);
    body_->setupRevolute(link, s.mass, s.principal_inertia, parent, parent_to_this, axis_this,
                         parent_com_to_pivot, pivot_to_com, /*disableParentCollision=*/true);
    joint_names_.push_back(s.joint->name);
    joint_links_.push_back(link);
  }
  body_->setLinearDamping(0.0);
  body_->setAngularDamping(0.0);
  body_->setMaxCoordinateVelocity(BT_LARGE_FLOAT);
  body_->setMaxAppliedImpulse(BT_LARGE_FLOAT);
  body_->setUseGyroTerm(true);
  body_->setCanSleep(false);
  body_->setHasSelfCollision(false);
  body_->finalizeMultiDof();
  scratch_rotations_.resize(num_links + 1);
  scratch_origins_.resize(num_links + 1);
  UpdateKinematics();
}

UrdfMultiBody::~UrdfMultiBody() = default;
UrdfMultiBody::UrdfMultiBody(UrdfMultiBody&&) noexcept = default;
UrdfMultiBody& UrdfMultiBody::operator=(UrdfMultiBody&&) noexcept = default;

int UrdfMultiBody::LinkIndex(std::string_view name) const {
  for (std::size_t i = 0; i < link_names_.size(); ++i) {
    if (link_names_[i] == name) return static_cast<int>(i) - 1;
  }
  throw std::runtime_error("exo::sim::UrdfMultiBody: no link '" + std::string(name) + "'");
}

int UrdfMultiBody::JointIndex(std::string_view name) const {
  for (std::size_t j = 0; j < joint_names_.size(); ++j) {
    if (joint_names_[j] == name) return static_cast<int>(j);
  }
  throw std::runtime_error("exo::sim::UrdfMultiBody: no movable joint '" + std::string(name) + "'");
}

void UrdfMultiBody::SetJointPositions(std::span<const double> q) noexcept {
  for (std::size_t j = 0; j < q.size() && j < joint_links_.size(); ++j) {
    body_->setJointPos(joint_links_[j], q[j]);
  }
  UpdateKinematics();
}

void UrdfMultiBody::SetJointVelocities(std::span<const double> qd) noexcept {
  for (std::size_t j = 0; j < qd.size() && j < joint_links_.size(); ++j) {
    body_->setJointVel(joint_links_[j], qd[j]);
  }
}

void UrdfMultiBody::UpdateKinematics() noexcept {
  body_->forwardKinematics(scratch_rotations_, scratch_origins_);
}

btTransform UrdfMultiBody::UrdfLinkWorldTransform(int link) const noexcept {
  const int carrier = body_link(link);
  const btTransform& body =
      carrier < 0 ? body_->getBaseWorldTransform() : body_->getLink(carrier).m_cachedWorldTransform;
  return body * link_to_urdf_[static_cast<std::size_t>(link) + 1];
}

void UrdfMultiBody::AddGravity(const btVector3& gravity) noexcept {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    body_->addLinkForce(i, body_->getLinkMass(i) * gravity);
  }
}

}  // namespace exo::sim
