#pragma once
/// @file
/// exo::controller's rigid-body model of a kinematic tree with N revolute joints: a const Model
/// (parameters, built once from a URDF) and a mutable Data (per-evaluation state and outputs),
/// as Pinocchio's Model/Data and MuJoCo's mjModel/mjData. Algorithms are free functions
/// (kinematics.hpp, dynamics.hpp) taking (const Model&, Data&, ...); they are noexcept and do not
/// allocate.
///
/// Conventions (all SI):
/// - world = the URDF root link's frame; gravity is given in it [m/s^2];
/// - body i is moved by joint i; its frame is the URDF child link frame of that joint (origin on
///   the joint axis); bodies are ordered parents first (depth-first from the root);
/// - joint vectors are indexed by body, dim N: positions q [rad], velocities v [rad/s],
///   accelerations a [rad/s^2], torques tau [N m];
/// - a twist or wrench is 6-vector [linear; angular]: [v (m/s); w (rad/s)] and
///   [F (N); T (N m)], so tau = J^T [F; T] maps a wrench at a frame to joint torques.

#include <urdf_model/model.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "exo/model/composite_rigid_body.hpp"
#include "exo/model/kinematic_tree.hpp"

namespace exo::model {

/// Coordinates a frame Jacobian is expressed in.
enum class ReferenceFrame : std::uint8_t {
  kWorldAligned,  ///< velocity of the frame origin and angular velocity, world axes
  kLocal,         ///< the same velocities, in the frame's own axes (e.g. an F/T sensor's)
};

/// Result of a real-time model call that takes indices.
enum class ModelStatus : std::uint8_t {
  kOk,             ///< computed
  kBadFrame,       ///< frame index out of range; output zeroed
  kBadJointRange,  ///< joint range out of [0, N) or empty; output zeroed
  kBadSize,        ///< output matrix is not 6 x range.count; output untouched
};

/// A contiguous run of joints, in body order: joints first .. first + count - 1.
struct JointRange {
  int first = 0;  ///< index of the first joint
  int count = 0;  ///< number of joints
};

/// Constant parameters of one body, precomputed for the algorithms.
struct BodyParameters {
  int parent = -1;                                              ///< parent body, -1 = root
  Eigen::Matrix3d tree_rotation = Eigen::Matrix3d::Identity();  ///< body frame at q=0 in parent
  Eigen::Vector3d tree_translation = Eigen::Vector3d::Zero();   ///< joint centre in parent [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();              ///< unit joint axis, body frame
  Eigen::Matrix3d axis_cross = Eigen::Matrix3d::Zero();         ///< [axis]x
  Eigen::Matrix3d axis_cross2 = Eigen::Matrix3d::Zero();        ///< [axis]x^2
  double mass = 0.0;                                            ///< [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();                ///< centre of mass, body [m]
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();       ///< mass * com [kg m]
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();        ///< about the COM [kg m^2]
  Eigen::Matrix3d inertia_origin = Eigen::Matrix3d::Zero();     ///< about the body origin [kg m^2]
  std::uint32_t ancestors = 0;  ///< bit j set when joint j moves this body (self included)
};

/// Constant parameters of one frame (a URDF link) rigidly attached to a body.
struct FrameParameters {
  std::string name;                                        ///< URDF link name
  int body = -1;                                           ///< body index, -1 = world
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< orientation in the body frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   ///< origin in the body frame [m]
};

/// Rigid-body model with exactly N movable joints. Immutable once built; copyable.
/// @tparam N number of revolute joints (the exoskeleton and the human arm have 9)
template <int N>
class Model {
 public:
  static_assert(N >= 1 && N <= 32, "the ancestor mask holds at most 32 joints");
  static constexpr int kDof = N;                    ///< number of joints
  using JointVector = Eigen::Matrix<double, N, 1>;  ///< dim N
  using JointMatrix = Eigen::Matrix<double, N, N>;  ///< N x N
  using Jacobian = Eigen::Matrix<double, 6, N>;     ///< 6 x N, rows [linear; angular]

  /// Builds from a flattened tree.
  /// @param[in] tree     BuildKinematicTree() output
  /// @param[in] source   label for error messages (the URDF file)
  /// @param[in] gravity  gravitational acceleration in the world frame [m/s^2]
  /// @throws std::runtime_error naming `source` when the tree has other than N movable joints
  Model(const KinematicTree& tree, std::string_view source,
        const Eigen::Vector3d& gravity = Eigen::Vector3d(0.0, 0.0, -9.81));

  /// Parses nothing: flattens an already loaded URDF (LoadUrdfFile()) and builds.
  /// @throws std::runtime_error as BuildKinematicTree() and the constructor
  static Model FromUrdf(const urdf::ModelInterface& urdf, std::string_view source,
                        const Eigen::Vector3d& gravity = Eigen::Vector3d(0.0, 0.0, -9.81)) {
    return Model(BuildKinematicTree(urdf, source), source, gravity);
  }

  /// Index of the joint called `name` [0, N).
  /// @throws std::runtime_error listing the joints when there is none
  [[nodiscard]] int JointIndex(std::string_view name) const;
  /// Index of the frame (URDF link) called `name`.
  /// @throws std::runtime_error when there is none
  [[nodiscard]] int FrameIndex(std::string_view name) const;
  /// The joints from `first` to `last` inclusive, e.g. Range("SC2", "SH2").
  /// @throws std::runtime_error when a name is unknown or `last` comes before `first`
  [[nodiscard]] JointRange Range(std::string_view first, std::string_view last) const;

  [[nodiscard]] const std::string& source() const { return source_; }        ///< URDF label
  [[nodiscard]] const std::string& root_link() const { return root_link_; }  ///< world frame
  [[nodiscard]] const std::string& joint_name(int i) const { return joint_names_[i]; }
  [[nodiscard]] const BodyParameters& body(int i) const { return bodies_[i]; }
  [[nodiscard]] int num_frames() const { return static_cast<int>(frames_.size()); }
  [[nodiscard]] const FrameParameters& frame(int i) const { return frames_[i]; }
  [[nodiscard]] const Eigen::Vector3d& gravity() const { return gravity_; }      ///< [m/s^2]
  [[nodiscard]] const JointVector& lower_limit() const { return lower_; }        ///< [rad]
  [[nodiscard]] const JointVector& upper_limit() const { return upper_; }        ///< [rad]
  [[nodiscard]] const JointVector& velocity_limit() const { return velocity_; }  ///< [rad/s]
  [[nodiscard]] const JointVector& effort_limit() const { return effort_; }      ///< [N m]
  /// Sum of all body masses [kg] (links fixed to the root do not count).
  [[nodiscard]] double total_mass() const { return total_mass_; }

 private:
  std::string source_;
  std::string root_link_;
  std::array<std::string, N> joint_names_;
  std::array<BodyParameters, N> bodies_;
  std::vector<FrameParameters> frames_;
  Eigen::Vector3d gravity_;
  JointVector lower_, upper_, velocity_, effort_;
  double total_mass_ = 0.0;
};

/// Mutable state of one model evaluation: kinematics of the last ForwardKinematics() call,
/// dynamics outputs, and workspace. Default-constructible; holds no heap memory.
template <int N>
struct Data {
  using JointVector = typename Model<N>::JointVector;
  using JointMatrix = typename Model<N>::JointMatrix;

  JointVector q = JointVector::Zero();  ///< positions of the last ForwardKinematics() [rad]
  /// Body i's frame expressed in its parent's frame at q (parent <- body rotation).
  std::array<Eigen::Matrix3d, N> rotation_parent{};
  std::array<Eigen::Matrix3d, N> rotation_world{};  ///< body i's orientation in world
  std::array<Eigen::Vector3d, N> position_world{};  ///< body i's origin in world [m]
  std::array<Eigen::Vector3d, N> axis_world{};      ///< joint i's unit axis in world

  JointMatrix mass_matrix = JointMatrix::Zero();  ///< M(q) [kg m^2]
  JointVector coriolis = JointVector::Zero();     ///< h(q, v) = C(q, v) v [N m]
  JointVector gravity = JointVector::Zero();      ///< g(q) [N m]
  JointVector tau = JointVector::Zero();          ///< output of Rnea() [N m]
  JointVector qdd = JointVector::Zero();          ///< output of ForwardDynamics() [rad/s^2]

  // Workspace of the recursive algorithms, body frames.
  std::array<Eigen::Vector3d, N> omega{};      ///< angular velocity [rad/s]
  std::array<Eigen::Vector3d, N> omega_dot{};  ///< angular acceleration [rad/s^2]
  std::array<Eigen::Vector3d, N> accel{};      ///< origin linear acceleration [m/s^2]
  std::array<Eigen::Vector3d, N> force{};      ///< force on the subtree [N]
  std::array<Eigen::Vector3d, N> moment{};     ///< moment about the origin [N m]
  /// CRBA table: the bodies' spatial inertias and motion subspaces in world, then their
  /// subtrees' (composite_rigid_body.hpp).
  std::array<CrbaLink, N> crba_links{};
  Eigen::LLT<JointMatrix> llt{N};  ///< factor of M for ForwardDynamics()
};

// ---------------------------------------------------------------------------------------------
// Implementation.

namespace detail {
inline Eigen::Matrix3d Cross(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}
}  // namespace detail

template <int N>
Model<N>::Model(const KinematicTree& tree, std::string_view source, const Eigen::Vector3d& gravity)
    : source_(source), root_link_(tree.root_link), gravity_(gravity) {
  if (static_cast<int>(tree.bodies.size()) != N) {
    throw std::runtime_error(std::string(source) + ": the model needs exactly " +
                             std::to_string(N) + " movable joints, the URDF has " +
                             std::to_string(tree.bodies.size()));
  }
  for (int i = 0; i < N; ++i) {
    const TreeBody& t = tree.bodies[static_cast<std::size_t>(i)];
    BodyParameters& b = bodies_[i];
    joint_names_[i] = t.joint_name;
    b.parent = t.parent;
    b.tree_rotation = t.parent_rotation;
    b.tree_translation = t.parent_translation;
    b.axis = t.axis.normalized();
    b.axis_cross = detail::Cross(b.axis);
    b.axis_cross2 = b.axis_cross * b.axis_cross;
    b.mass = t.mass;
    b.com = t.com;
    b.first_moment = t.mass * t.com;
    b.inertia_com = t.inertia;
    b.inertia_origin = t.inertia + t.mass * (t.com.dot(t.com) * Eigen::Matrix3d::Identity() -
                                             t.com * t.com.transpose());
    b.ancestors =
        (1U << static_cast<unsigned>(i)) | (b.parent >= 0 ? bodies_[b.parent].ancestors : 0U);
    lower_(i) = t.lower;
    upper_(i) = t.upper;
    velocity_(i) = t.velocity_limit;
    effort_(i) = t.effort_limit;
    total_mass_ += t.mass;
  }
  frames_.reserve(tree.frames.size());
  for (const TreeFrame& f : tree.frames) {
    frames_.push_back(FrameParameters{f.name, f.body, f.rotation, f.translation});
  }
}

template <int N>
int Model<N>::JointIndex(std::string_view name) const {
  for (int i = 0; i < N; ++i) {
    if (joint_names_[i] == name) return i;
  }
  std::string known;
  for (int i = 0; i < N; ++i) {
    if (i > 0) known += ", ";
    known += joint_names_[i];
  }
  throw std::runtime_error(source_ + ": no movable joint '" + std::string(name) +
                           "' (joints: " + known + ")");
}

template <int N>
int Model<N>::FrameIndex(std::string_view name) const {
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (frames_[i].name == name) return static_cast<int>(i);
  }
  throw std::runtime_error(source_ + ": no link '" + std::string(name) + "'");
}

template <int N>
JointRange Model<N>::Range(std::string_view first, std::string_view last) const {
  const int a = JointIndex(first);
  const int b = JointIndex(last);
  if (b < a) {
    throw std::runtime_error(source_ + ": joint range '" + std::string(first) + "'..'" +
                             std::string(last) + "' is reversed (body order)");
  }
  return JointRange{a, b - a + 1};
}

}  // namespace exo::model
