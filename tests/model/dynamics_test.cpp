// Dynamics: M(q) symmetric positive definite, RNEA = M qdd + h + g, and each term against an
// independent reference: a closed-form two-link arm, the kinetic energy from body velocities
// (Jacobians), the gradient of the potential energy, and the energy identity v^T h = v^T Mdot v/2.

#include "exo/model/dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "model_test_util.hpp"

namespace exo::model {
namespace {

using test::Model9;
using test::Vector9;

/// The exoskeleton and the five generated arms.
std::vector<const Model9*> AllModels() {
  static const std::vector<Model9> arms = [] {
    std::vector<Model9> v;
    for (int s = 1; s <= 5; ++s) v.push_back(test::HumanArm(s));
    return v;
  }();
  std::vector<const Model9*> all{&test::Exoskeleton()};
  for (const Model9& m : arms) all.push_back(&m);
  return all;
}

TEST(DynamicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  test::RandomStates random(21);
  Data<9> data;
  for (const Model9* model : AllModels()) {
    double min_eigen = 1e300;
    double max_cond = 0.0;
    for (int s = 0; s < 500; ++s) {
      const auto& m = MassMatrix(*model, data, random.Positions(*model));
      // CRBA writes each off-diagonal pair from one value: exactly symmetric.
      ASSERT_EQ((m - m.transpose()).cwiseAbs().maxCoeff(), 0.0);
      const Eigen::SelfAdjointEigenSolver<Model9::JointMatrix> eig(m);
      min_eigen = std::min(min_eigen, eig.eigenvalues()(0));
      max_cond = std::max(max_cond, eig.eigenvalues()(8) / eig.eigenvalues()(0));
    }
    std::printf("%s: min eigenvalue of M %.3g kg m^2, max condition number %.3g\n",
                model->source().c_str(), min_eigen, max_cond);
    EXPECT_GT(min_eigen, 0.0);
  }
}

TEST(DynamicsTest, RneaEqualsMassMatrixTimesAccelerationPlusBias) {
  test::RandomStates random(22);
  Data<9> data;
  double worst = 0.0;
  for (const Model9* model : AllModels()) {
    for (int s = 0; s < 300; ++s) {
      const Vector9 q = random.Positions(*model);
      const Vector9 v = random.Symmetric(9.3);  // up to the paper's peak joint speed
      const Vector9 a = random.Symmetric(50.0);
      ComputeDynamics(*model, data, q, v);
      const Vector9 composed = data.mass_matrix * a + data.coriolis + data.gravity;
      const Vector9 tau = Rnea(*model, data, q, v, a);
      worst = std::max(
          worst, (tau - composed).cwiseAbs().maxCoeff() / std::max(1.0, tau.cwiseAbs().maxCoeff()));
    }
  }
  std::printf("max |RNEA - (M a + h + g)| / max(1, |tau|) = %.3g\n", worst);
  // Two algorithms (RNEA, CRBA) agreeing to round-off: ~1e-15 relative measured; bound 1e-13.
  EXPECT_LT(worst, 1e-13);
}

TEST(DynamicsTest, ForwardDynamicsInvertsInverseDynamics) {
  test::RandomStates random(23);
  Data<9> data;
  double worst = 0.0;
  for (const Model9* model : AllModels()) {
    for (int s = 0; s < 100; ++s) {
      const Vector9 q = random.Positions(*model);
      const Vector9 v = random.Symmetric(9.3);
      const Vector9 a = random.Symmetric(50.0);
      const Vector9 tau = Rnea(*model, data, q, v, a);
      const Vector9 qdd = ForwardDynamics(*model, data, q, v, tau);
      worst = std::max(worst, (qdd - a).cwiseAbs().maxCoeff() / 50.0);
    }
  }
  std::printf("max |M^-1 (RNEA(a) - h - g) - a| / 50 = %.3g\n", worst);
  // Relative error ~ eps * cond(M); the arms' virtual links give cond(M) up to ~1e5 (printed by
  // MassMatrixIsSymmetricPositiveDefinite): measured ~1e-11, bound 1e-9.
  EXPECT_LT(worst, 1e-9);
}

/// Kinetic energy from the bodies' velocities: sum m |v_com|^2 / 2 + w^T I w / 2, the body
/// velocities from frame Jacobians (forward kinematics, not the mass matrix).
double KineticEnergyFromJacobians(const Model9& model, const Vector9& q, const Vector9& v) {
  Data<9> data;
  ForwardKinematics(model, data, q);
  double energy = 0.0;
  for (int i = 0; i < 9; ++i) {
    // The body frame is the frame of its URDF link (identity placement).
    int frame = -1;
    for (int f = 0; f < model.num_frames(); ++f) {
      const FrameParameters& p = model.frame(f);
      if (p.body == i && p.rotation.isIdentity(0.0) && p.translation.isZero(0.0)) frame = f;
    }
    EXPECT_GE(frame, 0);
    Model9::Jacobian j;
    EXPECT_EQ(FrameJacobian(model, data, frame, JointRange{0, 9}, ReferenceFrame::kWorldAligned, j),
              ModelStatus::kOk);
    const Eigen::Matrix<double, 6, 1> twist = j * v;
    const BodyParameters& b = model.body(i);
    const Eigen::Matrix3d& r = data.rotation_world[i];
    const Eigen::Vector3d w = twist.tail<3>();
    const Eigen::Vector3d v_com = twist.head<3>() + w.cross(r * b.com);
    energy +=
        0.5 * b.mass * v_com.squaredNorm() + 0.5 * w.dot(r * b.inertia_com * r.transpose() * w);
  }
  return energy;
}

TEST(DynamicsTest, MassMatrixGivesTheKineticEnergyOfTheBodies) {
  test::RandomStates random(24);
  Data<9> data;
  double worst = 0.0;
  for (const Model9* model : AllModels()) {
    for (int s = 0; s < 100; ++s) {
      const Vector9 q = random.Positions(*model);
      const Vector9 v = random.Symmetric(9.3);
      const double from_m = 0.5 * v.dot(MassMatrix(*model, data, q) * v);
      const double from_bodies = KineticEnergyFromJacobians(*model, q, v);
      worst = std::max(worst, std::abs(from_m - from_bodies) / from_bodies);
    }
  }
  std::printf("max relative |v^T M v / 2 - T_bodies| = %.3g\n", worst);
  // Same quantity by two routes, round-off only: ~1e-15 measured, bound 1e-12.
  EXPECT_LT(worst, 1e-12);
}

/// Potential energy -sum m g . c [J] at q.
double PotentialEnergy(const Model9& model, const Vector9& q) {
  Data<9> data;
  ForwardKinematics(model, data, q);
  double u = 0.0;
  for (int i = 0; i < 9; ++i) {
    const BodyParameters& b = model.body(i);
    const Eigen::Vector3d com = data.position_world[i] + data.rotation_world[i] * b.com;
    u -= b.mass * model.gravity().dot(com);
  }
  return u;
}

TEST(DynamicsTest, GravityTorquesAreTheGradientOfPotentialEnergy) {
  test::RandomStates random(25);
  Data<9> data;
  double worst = 0.0;
  for (const Model9* model : AllModels()) {
    for (int s = 0; s < 50; ++s) {
      const Vector9 q = random.Positions(*model);
      const Vector9 g = Gravity(*model, data, q);
      for (int i = 0; i < 9; ++i) {
        const double h = 1e-6;
        Vector9 qp = q, qm = q;
        qp(i) += h;
        qm(i) -= h;
        const double fd = (PotentialEnergy(*model, qp) - PotentialEnergy(*model, qm)) / (2 * h);
        worst = std::max(worst, std::abs(fd - g(i)));
      }
    }
  }
  std::printf("max |g - dU/dq| = %.3g N m\n", worst);
  // Central difference, h = 1e-6: rounding eps |U| / h ~ 2e-16 * 20 J / 1e-6 = 4e-9 N m,
  // truncation ~h^2 |U'''| ~ 1e-11. Measured ~1e-9; bound 3e-8.
  EXPECT_LT(worst, 3e-8);
}

TEST(DynamicsTest, CoriolisTermsSatisfyTheEnergyIdentity) {
  // dT/dt = v^T tau - v^T g for free motion implies v^T h = v^T Mdot v / 2 (Mdot - 2C is skew).
  test::RandomStates random(26);
  Data<9> data;
  double worst = 0.0;
  for (const Model9* model : AllModels()) {
    for (int s = 0; s < 100; ++s) {
      const Vector9 q = random.Positions(*model);
      const Vector9 v = random.Symmetric(9.3);
      const double h = 1e-6;
      const Model9::JointMatrix mp = MassMatrix(*model, data, q + h * v);
      const Model9::JointMatrix mm = MassMatrix(*model, data, q - h * v);
      const Model9::JointMatrix mdot = (mp - mm) / (2.0 * h);
      const double lhs = v.dot(Coriolis(*model, data, q, v));
      const double rhs = 0.5 * v.dot(mdot * v);
      worst = std::max(worst, std::abs(lhs - rhs) / std::max(1.0, std::abs(lhs)));
    }
  }
  std::printf("max |v^T h - v^T Mdot v / 2| (relative) = %.3g\n", worst);
  // Finite-difference Mdot: rounding eps |M| |v|^2 / h ~ 2e-16 * 0.5 * 80 / 1e-6 ~ 1e-8. Measured
  // ~1e-9; bound 1e-7.
  EXPECT_LT(worst, 1e-7);
}

TEST(DynamicsTest, TwoLinkArmMatchesTheClosedForm) {
  // Planar 2R arm, both axes along y, links along x at q = 0, gravity -z. Link i: mass m_i, COM
  // at c_i along the link, inertia I_i about the y axis through the COM; link 2 at l1.
  const double m1 = 1.3, m2 = 0.7, l1 = 0.32, c1 = 0.15, c2 = 0.11, i1 = 0.012, i2 = 0.005;
  const double gravity = 9.81;
  auto link = [](const std::string& name, double m, double c, double i) {
    return "<link name=\"" + name + "\"><inertial><origin xyz=\"" + std::to_string(c) +
           " 0 0\"/><mass value=\"" + std::to_string(m) +
           "\"/><inertia ixx=\"0.001\" ixy=\"0\" "
           "ixz=\"0\" iyy=\"" +
           std::to_string(i) + "\" iyz=\"0\" izz=\"" + std::to_string(i) + "\"/></inertial></link>";
  };
  const std::string xml =
      "<robot name=\"two_link\"><link name=\"base\"/>" + link("l1", m1, c1, i1) +
      link("l2", m2, c2, i2) +
      "<joint name=\"q1\" type=\"continuous\"><parent link=\"base\"/><child link=\"l1\"/>"
      "<axis xyz=\"0 1 0\"/></joint>"
      "<joint name=\"q2\" type=\"continuous\"><parent link=\"l1\"/><child link=\"l2\"/>"
      "<origin xyz=\"" +
      std::to_string(l1) + " 0 0\"/><axis xyz=\"0 1 0\"/></joint></robot>";
  const Model<2> model = Model<2>::FromUrdf(*LoadUrdfString(xml, "two_link"), "two_link");
  Data<2> data;
  for (const auto& [q1, q2, v1, v2] :
       {std::array<double, 4>{0.3, -1.1, 2.0, -3.5}, std::array<double, 4>{-2.0, 0.4, -0.7, 5.0},
        std::array<double, 4>{1.0, 2.5, 9.0, 1.0}}) {
    const Eigen::Vector2d q(q1, q2), v(v1, v2);
    ComputeDynamics(model, data, q, v);
    const double cq2 = std::cos(q2), sq2 = std::sin(q2);
    // A positive rotation about +y turns +x towards -z, so gravity drives q positive and the
    // holding torques are negative.
    Eigen::Matrix2d m;
    m(0, 0) = i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * cq2);
    m(0, 1) = m(1, 0) = i2 + m2 * (c2 * c2 + l1 * c2 * cq2);
    m(1, 1) = i2 + m2 * c2 * c2;
    const Eigen::Vector2d h(-m2 * l1 * c2 * sq2 * (2 * v1 * v2 + v2 * v2),
                            m2 * l1 * c2 * sq2 * v1 * v1);
    const Eigen::Vector2d g(
        -(m1 * c1 + m2 * l1) * gravity * std::cos(q1) - m2 * c2 * gravity * std::cos(q1 + q2),
        -m2 * c2 * gravity * std::cos(q1 + q2));
    // Closed form vs recursion, round-off only: 1e-14 is ~10x the residual seen.
    EXPECT_LT((data.mass_matrix - m).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((data.coriolis - h).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((data.gravity - g).cwiseAbs().maxCoeff(), 1e-13);
  }
}

}  // namespace
}  // namespace exo::model
