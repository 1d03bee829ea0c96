// The independent reference: the same URDF loaded into Bullet (double-precision btMultiBody,
// Featherstone's articulated-body algorithm) by exo::sim's builder must give the same forward
// kinematics, link velocities, mass matrix (its inverse), forward and inverse dynamics as
// exo::controller's model (RNEA + CRBA), over random states of the exoskeleton and the five
// generated arms.

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "exo/model/dynamics.hpp"
#include "exo/sim/multibody_builder.hpp"
#include "model_test_util.hpp"

namespace exo::model {
namespace {

using sim::UrdfMultiBody;
using test::Model9;
using test::Vector9;

struct Pair {
  std::string name;
  std::shared_ptr<urdf::ModelInterface> urdf;
  Model9 model;
  std::unique_ptr<UrdfMultiBody> bullet;
  std::vector<int> to_bullet;  // exo joint i -> Bullet joint index
};

std::unique_ptr<Pair> MakePair(const std::string& name,
                               const std::shared_ptr<urdf::ModelInterface>& urdf) {
  auto pair = std::make_unique<Pair>(Pair{name, urdf, Model9::FromUrdf(*urdf, name), nullptr, {}});
  pair->bullet = std::make_unique<UrdfMultiBody>(*urdf, name);
  EXPECT_EQ(pair->bullet->num_joints(), 9);
  for (int i = 0; i < 9; ++i)
    pair->to_bullet.push_back(pair->bullet->JointIndex(pair->model.joint_name(i)));
  return pair;
}

std::vector<std::unique_ptr<Pair>> AllPairs() {
  std::vector<std::unique_ptr<Pair>> pairs;
  pairs.push_back(MakePair("exoskeleton", test::ConfiguredExoskeletonUrdf()));
  for (int s = 1; s <= 5; ++s) {
    pairs.push_back(MakePair("arm " + std::to_string(s), test::ArmUrdf(s)));
  }
  return pairs;
}

std::vector<double> ToBulletOrder(const Pair& p, const Vector9& x) {
  std::vector<double> out(9);
  for (int i = 0; i < 9; ++i) out[static_cast<std::size_t>(p.to_bullet[i])] = x(i);
  return out;
}

/// Bullet's joint accelerations for state (q, v) and joint torques tau, gravity -9.81 z:
/// Featherstone's ABA (computeAccelerationsArticulatedBodyAlgorithmMultiDof with dt = 0 leaves
/// the velocities alone and returns qdd in scratch_r after the 6 base entries).
Vector9 BulletAccelerations(Pair& p, const Vector9& q, const Vector9& v, const Vector9& tau) {
  btMultiBody& body = p.bullet->multibody();
  p.bullet->SetJointPositions(ToBulletOrder(p, q));
  p.bullet->SetJointVelocities(ToBulletOrder(p, v));
  body.clearForcesAndTorques();
  p.bullet->AddGravity(btVector3(0, 0, -9.81));
  for (int i = 0; i < 9; ++i) body.addJointTorque(p.bullet->joint_link(p.to_bullet[i]), tau(i));
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, scratch_r, scratch_v, scratch_m,
                                                            false, false, false);
  Vector9 qdd;
  const int offset = body.getNumDofs() + 6;
  for (int i = 0; i < 9; ++i) {
    const int link = p.bullet->joint_link(p.to_bullet[i]);
    qdd(i) = scratch_r[offset + body.getLink(link).m_dofOffset];
  }
  return qdd;
}

Vector9 RandomTorques(test::RandomStates& random, const Model9& model) {
  Vector9 tau = random.Symmetric(1.0);
  return tau.cwiseProduct(model.effort_limit());
}

TEST(BulletCrossCheckTest, ForwardKinematicsOfEveryLinkMatches) {
  test::RandomStates random(31);
  Data<9> data;
  double worst_position = 0.0, worst_rotation = 0.0;
  for (auto& p : AllPairs()) {
    for (int s = 0; s < 50; ++s) {
      const Vector9 q = random.Positions(p->model);
      ForwardKinematics(p->model, data, q);
      p->bullet->SetJointPositions(ToBulletOrder(*p, q));
      for (int f = 0; f < p->model.num_frames(); ++f) {
        Eigen::Isometry3d ours;
        ASSERT_EQ(FramePlacement(p->model, data, f, ours), ModelStatus::kOk);
        const btTransform theirs =
            p->bullet->UrdfLinkWorldTransform(p->bullet->LinkIndex(p->model.frame(f).name));
        for (int r = 0; r < 3; ++r) {
          worst_position =
              std::max(worst_position, std::abs(ours.translation()(r) - theirs.getOrigin()[r]));
          for (int c = 0; c < 3; ++c) {
            worst_rotation =
                std::max(worst_rotation, std::abs(ours.linear()(r, c) - theirs.getBasis()[r][c]));
          }
        }
      }
    }
  }
  std::printf("FK vs Bullet: max position error %.3g m, max rotation element error %.3g\n",
              worst_position, worst_rotation);
  // Two chains of double-precision rotations ~15 deep: round-off ~1e-15; bounds 1e-12.
  EXPECT_LT(worst_position, 1e-12);
  EXPECT_LT(worst_rotation, 1e-12);
}

TEST(BulletCrossCheckTest, LinkVelocitiesMatchTheJacobians) {
  test::RandomStates random(32);
  Data<9> data;
  double worst = 0.0;
  for (auto& p : AllPairs()) {
    btMultiBody& body = p->bullet->multibody();
    std::vector<btVector3> omega(static_cast<std::size_t>(body.getNumLinks()) + 1);
    std::vector<btVector3> vel(omega.size());
    for (int s = 0; s < 50; ++s) {
      const Vector9 q = random.Positions(p->model);
      const Vector9 v = random.Symmetric(9.3);
      ForwardKinematics(p->model, data, q);
      p->bullet->SetJointPositions(ToBulletOrder(*p, q));
      p->bullet->SetJointVelocities(ToBulletOrder(*p, v));
      // Link-frame (COM, principal axes) velocities at index link + 1 (design brief trap).
      body.compTreeLinkVelocities(omega.data(), vel.data());
      for (int f = 0; f < p->model.num_frames(); ++f) {
        const int link = p->bullet->LinkIndex(p->model.frame(f).name);
        if (link < 0) continue;
        const btTransform& com_frame = body.getLink(link).m_cachedWorldTransform;
        const btVector3 w_bt = com_frame.getBasis() * omega[static_cast<std::size_t>(link) + 1];
        const btVector3 v_bt = com_frame.getBasis() * vel[static_cast<std::size_t>(link) + 1];
        Model9::Jacobian j;
        ASSERT_EQ(
            FrameJacobian(p->model, data, f, JointRange{0, 9}, ReferenceFrame::kWorldAligned, j),
            ModelStatus::kOk);
        const Eigen::Matrix<double, 6, 1> twist = j * v;
        Eigen::Isometry3d pose;
        ASSERT_EQ(FramePlacement(p->model, data, f, pose), ModelStatus::kOk);
        const Eigen::Vector3d com(com_frame.getOrigin()[0], com_frame.getOrigin()[1],
                                  com_frame.getOrigin()[2]);
        const Eigen::Vector3d v_com =
            twist.head<3>() + twist.tail<3>().cross(com - pose.translation());
        for (int r = 0; r < 3; ++r) {
          worst = std::max(worst, std::abs(twist.tail<3>()(r) - w_bt[r]));
          worst = std::max(worst, std::abs(v_com(r) - v_bt[r]));
        }
      }
    }
  }
  std::printf("link velocities vs Bullet: max error %.3g\n", worst);
  // Velocities up to ~30 rad/s and ~10 m/s, round-off ~1e-14; bound 1e-11.
  EXPECT_LT(worst, 1e-11);
}

TEST(BulletCrossCheckTest, InverseMassMatrixMatches) {
  // Bullet's calcAccelerationDeltasMultiDof maps a generalised force to accelerations with the
  // articulated inertias of the last ABA pass, bias terms excluded: its response to a unit
  // torque on joint j is column j of M^-1.
  test::RandomStates random(33);
  Data<9> data;
  double worst = 0.0;
  for (auto& p : AllPairs()) {
    btMultiBody& body = p->bullet->multibody();
    for (int s = 0; s < 30; ++s) {
      const Vector9 q = random.Positions(p->model);
      (void)BulletAccelerations(*p, q, Vector9::Zero(), Vector9::Zero());
      const Model9::JointMatrix m_inv = MassMatrix(p->model, data, q).inverse();
      btAlignedObjectArray<btScalar> scratch_r;
      btAlignedObjectArray<btVector3> scratch_v;
      std::vector<btScalar> force(static_cast<std::size_t>(body.getNumDofs()) + 6, 0.0);
      std::vector<btScalar> out(force.size(), 0.0);
      for (int j = 0; j < 9; ++j) {
        std::fill(force.begin(), force.end(), 0.0);
        const int link_j = p->bullet->joint_link(p->to_bullet[j]);
        force[6 + static_cast<std::size_t>(body.getLink(link_j).m_dofOffset)] = 1.0;
        body.calcAccelerationDeltasMultiDof(force.data(), out.data(), scratch_r, scratch_v);
        for (int i = 0; i < 9; ++i) {
          const int link_i = p->bullet->joint_link(p->to_bullet[i]);
          const double theirs = out[6 + static_cast<std::size_t>(body.getLink(link_i).m_dofOffset)];
          worst = std::max(worst, std::abs(theirs - m_inv(i, j)) / m_inv.cwiseAbs().maxCoeff());
        }
      }
    }
  }
  std::printf("M^-1 vs Bullet: max error relative to max |M^-1| %.3g\n", worst);
  // Inverting M costs ~eps cond(M) relative; cond(M) <~ 1e5 here: ~1e-11, measured below that.
  EXPECT_LT(worst, 1e-9);
}

TEST(BulletCrossCheckTest, ForwardAndInverseDynamicsMatch) {
  test::RandomStates random(34);
  Data<9> data;
  double worst_fd = 0.0, worst_id = 0.0;
  for (auto& p : AllPairs()) {
    double pair_fd = 0.0, pair_id = 0.0;
    for (int s = 0; s < 200; ++s) {
      const Vector9 q = random.Positions(p->model);
      const Vector9 v = random.Symmetric(9.3);
      const Vector9 tau = RandomTorques(random, p->model);
      const Vector9 qdd_bullet = BulletAccelerations(*p, q, v, tau);
      const Vector9 qdd_ours = ForwardDynamics(p->model, data, q, v, tau);
      pair_fd = std::max(pair_fd, (qdd_ours - qdd_bullet).cwiseAbs().maxCoeff() /
                                      std::max(1.0, qdd_bullet.cwiseAbs().maxCoeff()));
      // Inverse dynamics at Bullet's accelerations must give back the applied torques.
      const Vector9 tau_back = Rnea(p->model, data, q, v, qdd_bullet);
      pair_id = std::max(pair_id, (tau_back - tau).cwiseAbs().maxCoeff() /
                                      std::max(1.0, tau.cwiseAbs().maxCoeff()));
    }
    std::printf("%s: qdd vs Bullet %.3g (relative), RNEA(qdd_bullet) vs tau %.3g (relative)\n",
                p->name.c_str(), pair_fd, pair_id);
    worst_fd = std::max(worst_fd, pair_fd);
    worst_id = std::max(worst_id, pair_id);
  }
  // Two different algorithms (CRBA + Cholesky vs ABA) in double precision: the forward
  // dynamics error scales with cond(M) (up to ~1e5 for the arms' light virtual links), the
  // inverse dynamics residual does not. Measured ~1e-12 and ~1e-14; bounds 1e-9 and 1e-11.
  EXPECT_LT(worst_fd, 1e-9);
  EXPECT_LT(worst_id, 1e-11);
}

TEST(BulletCrossCheckTest, OneWorldStepGivesTheModelAccelerations) {
  // What the simulator does: a btMultiBodyDynamicsWorld applies gravity itself and integrates
  // one step (semi-implicit Euler: qd1 = qd0 + dt qdd(q0, qd0)). With no colliders and no
  // constraints, (qd1 - qd0) / dt is Bullet's qdd at the start state.
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher(&configuration);
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &solver, &configuration);
  world.setGravity(btVector3(0, 0, -9.81));
  auto pair = MakePair("exoskeleton", test::ConfiguredExoskeletonUrdf());
  world.addMultiBody(&pair->bullet->multibody());
  test::RandomStates random(35);
  Data<9> data;
  double worst = 0.0;
  const double dt = 1e-4;
  for (int s = 0; s < 50; ++s) {
    const Vector9 q = random.Positions(pair->model);
    const Vector9 v = random.Symmetric(9.3);
    const Vector9 tau = RandomTorques(random, pair->model);
    pair->bullet->SetJointPositions(ToBulletOrder(*pair, q));
    pair->bullet->SetJointVelocities(ToBulletOrder(*pair, v));
    for (int i = 0; i < 9; ++i) {
      pair->bullet->multibody().addJointTorque(pair->bullet->joint_link(pair->to_bullet[i]),
                                               tau(i));
    }
    world.stepSimulation(dt, 0);
    Vector9 qdd_step;
    for (int i = 0; i < 9; ++i) {
      const int link = pair->bullet->joint_link(pair->to_bullet[i]);
      qdd_step(i) = (pair->bullet->multibody().getJointVel(link) - v(i)) / dt;
    }
    const Vector9 qdd = ForwardDynamics(pair->model, data, q, v, tau);
    worst = std::max(
        worst, (qdd_step - qdd).cwiseAbs().maxCoeff() / std::max(1.0, qdd.cwiseAbs().maxCoeff()));
  }
  world.removeMultiBody(&pair->bullet->multibody());
  std::printf("one world step vs model qdd: max error %.3g (relative)\n", worst);
  // Differencing the velocity over dt = 1e-4 s loses eps |qd| / dt ~ 2e-16 * 10 / 1e-4 = 2e-11
  // rad/s^2; measured ~1e-11 relative; bound 1e-9. A damping or velocity clamp left on would
  // show here as an error of order 1e-2 or more.
  EXPECT_LT(worst, 1e-9);
}

TEST(UrdfMultiBodyTest, BuildsAFixedBaseChainWithDampingAndClampsOff) {
  const auto urdf = test::ConfiguredExoskeletonUrdf();
  const UrdfMultiBody bullet(*urdf, "exoskeleton");
  const btMultiBody& body = bullet.multibody();
  EXPECT_TRUE(body.hasFixedBase());
  EXPECT_EQ(body.getNumLinks(), 15);  // 9 moving links + 3 sensors + 3 cuffs
  EXPECT_EQ(body.getNumDofs(), 9);
  EXPECT_EQ(body.getLinearDamping(), 0.0);
  EXPECT_EQ(body.getAngularDamping(), 0.0);
  EXPECT_GE(body.getMaxCoordinateVelocity(), 1e20);
  EXPECT_GE(body.getMaxAppliedImpulse(), 1e20);
  const char* joints[] = {"SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3"};
  for (int j = 0; j < 9; ++j) EXPECT_EQ(bullet.joint_name(j), joints[j]);
  double mass = 0.0;
  for (int i = 0; i < body.getNumLinks(); ++i) mass += body.getLinkMass(i);
  double urdf_mass = 0.0;
  for (const auto& [name, link] : urdf->links_) {
    if (link->inertial) urdf_mass += link->inertial->mass;
  }
  EXPECT_DOUBLE_EQ(mass, urdf_mass);
  EXPECT_EQ(bullet.LinkIndex("base_link"), -1);
  EXPECT_THROW((void)bullet.LinkIndex("no_such_link"), std::runtime_error);
}

}  // namespace
}  // namespace exo::model
