// exo::model's MassMatrix() runs the project's one composite-rigid-body implementation
// (composite_rigid_body.hpp, world frame; the simulator feeds the same function from Bullet).
// Reference: the CRBA in body coordinates that MassMatrix() used before, kept here verbatim as an
// independent algorithm (composites transformed to the parent frame link by link, the joint
// forces carried up the chain), on the exoskeleton and the five generated arms.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "exo/model/dynamics.hpp"
#include "model_test_util.hpp"

namespace exo::model {
namespace {

using test::Model9;
using test::Vector9;

/// The former MassMatrix(): CRBA in body coordinates on the kinematics of ForwardKinematics().
Model9::JointMatrix BodyFrameCrba(const Model9& model, const Data<9>& data) {
  std::array<double, 9> mass{};
  std::array<Eigen::Vector3d, 9> first{};
  std::array<Eigen::Matrix3d, 9> inertia{};
  Model9::JointMatrix out = Model9::JointMatrix::Zero();
  for (int i = 0; i < 9; ++i) {
    const BodyParameters& b = model.body(i);
    mass[static_cast<std::size_t>(i)] = b.mass;
    first[static_cast<std::size_t>(i)] = b.first_moment;
    inertia[static_cast<std::size_t>(i)] = b.inertia_origin;
  }
  // Each subtree into its parent, about the parent origin (parallel axis):
  // I_p += R I R^T - [h']x[d]x - [d]x[h']x - m [d]x[d]x with h' = R h.
  for (int i = 8; i >= 0; --i) {
    const BodyParameters& b = model.body(i);
    if (b.parent < 0) continue;
    const auto iu = static_cast<std::size_t>(i);
    const auto pu = static_cast<std::size_t>(b.parent);
    const Eigen::Matrix3d& r = data.rotation_parent[iu];
    const double m = mass[iu];
    const Eigen::Vector3d h = r * first[iu];
    const Eigen::Matrix3d dx = detail::Cross(b.tree_translation);
    const Eigen::Matrix3d hx = detail::Cross(h);
    mass[pu] += m;
    first[pu] += h + m * b.tree_translation;
    inertia[pu] += r * inertia[iu] * r.transpose() - hx * dx - dx * hx - m * dx * dx;
  }
  for (int j = 0; j < 9; ++j) {
    const BodyParameters& bj = model.body(j);
    const auto ju = static_cast<std::size_t>(j);
    Eigen::Vector3d f = bj.axis.cross(first[ju]);
    Eigen::Vector3d n = inertia[ju] * bj.axis;
    out(j, j) = bj.axis.dot(n);
    int i = j;
    while (model.body(i).parent >= 0) {
      const BodyParameters& bi = model.body(i);
      const Eigen::Matrix3d& r = data.rotation_parent[static_cast<std::size_t>(i)];
      f = r * f;
      n = r * n + bi.tree_translation.cross(f);
      i = bi.parent;
      out(i, j) = model.body(i).axis.dot(n);
      out(j, i) = out(i, j);
    }
  }
  return out;
}

TEST(CompositeRigidBodyTest, MassMatrixAgreesWithTheBodyFrameCrba) {
  std::vector<Model9> models{test::Exoskeleton()};
  for (int s = 1; s <= 5; ++s) models.push_back(test::HumanArm(s));
  test::RandomStates random(41);
  Data<9> data;
  double worst = 0.0;
  for (const Model9& model : models) {
    for (int s = 0; s < 300; ++s) {
      const Vector9 q = random.Positions(model);
      const Model9::JointMatrix m = MassMatrix(model, data, q);
      const Model9::JointMatrix ref = BodyFrameCrba(model, data);
      worst = std::max(worst, (m - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff());
    }
  }
  std::printf("world-frame CRBA vs body-frame CRBA, 6 chains x 300 poses: max %.3g relative\n",
              worst);
  // Two algorithms on the same parameters, different round-off (parallel-axis shifts about the
  // world origin, ~1 m away, against shifts link by link). Bound 1e-13.
  EXPECT_LT(worst, 1e-13);
}

}  // namespace
}  // namespace exo::model
