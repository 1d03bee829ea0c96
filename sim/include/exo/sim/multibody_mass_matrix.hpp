#pragma once
/// @file
/// The joint-space mass matrix of a Bullet btMultiBody, by the project's one composite-rigid-body
/// implementation (exo/model/composite_rigid_body.hpp), fed from Bullet's own link parameters
/// and cached joint transforms.
///
/// Why not exo::model's MassMatrix() on a Model built from the same URDF: the matrix must be the
/// one of the body Bullet integrates, at the pose Bullet holds, and exo::model's Model<N> is a
/// different description of it:
///   - Bullet's link frames sit at the link's centre of mass on its principal axes, with
///     principal moments from a Jacobi diagonalisation (multibody_builder.cpp, tolerance 1e-14)
///     and, with merged fixed links, a composite inertia the builder sums itself; the Model keeps
///     the URDF's full inertia tensors in the joint frames and lumps fixed links its own way.
///     The same bodies, but parameters that differ in the last digits (the merged-vs-plain and
///     model-vs-Bullet cross-checks agree to ~1e-13, not exactly);
///   - Bullet may keep fixed links as links without a dof (MultiBodyOptions without
///     merge_fixed_links), the Model has one body per movable joint, in depth-first URDF order,
///     not necessarily Bullet's dof order;
///   - the Model recomputes forward kinematics from q (sines and cosines); Bullet already holds
///     the joint transforms it integrates with (m_cachedRotParentToThis, m_cachedRVector);
///   - Model<N> fixes N at compile time and is built from a URDF, which JointConstraintSolver
///     does not get (SimWorld builds it from the btMultiBody alone).
/// So exo::model's MassMatrix() and this function share the algorithm
/// (model::CompositeRigidBodyMassMatrix()) and each supplies its own kinematics and parameters.

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include "exo/sim/box_constrained_solver.hpp"

namespace exo::sim {

/// Most Bullet links (movable and fixed) MultiBodyMassMatrix() handles.
inline constexpr int kMaxMassMatrixLinks = 2 * kMaxSolverDofs;

/// Joint-space mass matrix M(q) [kg m^2] of a fixed-base btMultiBody with revolute and fixed
/// links, from Bullet's own link parameters (masses, principal inertias, joint axes) and its
/// cached joint transforms (btMultibodyLink::m_cachedRotParentToThis, m_cachedRVector: current
/// after setJointPos or a step's position update): the composite-rigid-body algorithm
/// (Featherstone 2008, ch. 6; model::CompositeRigidBodyMassMatrix()) in a frame fixed to the
/// base, the links' spatial inertias from their centre-of-mass frames by the parallel-axis
/// theorem; rows and columns in Bullet's dof order (m_dofOffset). `m` is resized to
/// getNumDofs() (at most kMaxSolverDofs dofs and kMaxMassMatrixLinks links; larger bodies give
/// an empty matrix). Noexcept, no allocation.
void MultiBodyMassMatrix(const btMultiBody& body, DofMatrix& m) noexcept;

}  // namespace exo::sim
