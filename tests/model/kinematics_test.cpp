// Frame Jacobians against central finite differences of forward kinematics, on the exoskeleton
// and a generated human arm, for every frame, both reference frames, over random positions.

#include "exo/model/kinematics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>

#include "model_test_util.hpp"

namespace exo::model {
namespace {

using test::Model9;
using test::Vector9;

using Twist = Eigen::Matrix<double, 6, 1>;

/// Central difference of frame `frame`'s placement along joint j: [v; w] in world axes.
Twist FiniteDifferenceTwist(const Model9& model, const Vector9& q, int frame, int j, double h) {
  Data<9> data;
  Vector9 qp = q;
  Vector9 qm = q;
  qp(j) += h;
  qm(j) -= h;
  Eigen::Isometry3d plus, minus;
  ForwardKinematics(model, data, qp);
  EXPECT_EQ(FramePlacement(model, data, frame, plus), ModelStatus::kOk);
  ForwardKinematics(model, data, qm);
  EXPECT_EQ(FramePlacement(model, data, frame, minus), ModelStatus::kOk);
  Twist t;
  t.head<3>() = (plus.translation() - minus.translation()) / (2.0 * h);
  // R(q+h) R(q-h)^T = exp([w 2h]x) + O(h^3); the rotation vector of that, over 2h.
  const Eigen::AngleAxisd delta(Eigen::Matrix3d(plus.linear() * minus.linear().transpose()));
  t.tail<3>() = delta.angle() * delta.axis() / (2.0 * h);
  return t;
}

/// Largest |J - J_fd| over all frames, both references and `samples` random positions.
double MaxJacobianResidual(const Model9& model, int samples, unsigned seed) {
  test::RandomStates random(seed);
  Data<9> data;
  double worst = 0.0;
  for (int s = 0; s < samples; ++s) {
    const Vector9 q = random.Positions(model);
    for (int frame = 0; frame < model.num_frames(); ++frame) {
      ForwardKinematics(model, data, q);
      Eigen::Isometry3d pose;
      EXPECT_EQ(FramePlacement(model, data, frame, pose), ModelStatus::kOk);
      Model9::Jacobian world, local;
      EXPECT_EQ(
          FrameJacobian(model, data, frame, JointRange{0, 9}, ReferenceFrame::kWorldAligned, world),
          ModelStatus::kOk);
      EXPECT_EQ(FrameJacobian(model, data, frame, JointRange{0, 9}, ReferenceFrame::kLocal, local),
                ModelStatus::kOk);
      for (int j = 0; j < 9; ++j) {
        const Twist fd = FiniteDifferenceTwist(model, q, frame, j, 1e-6);
        Twist fd_local;
        fd_local.head<3>() = pose.linear().transpose() * fd.head<3>();
        fd_local.tail<3>() = pose.linear().transpose() * fd.tail<3>();
        worst = std::max(worst, (world.col(j) - fd).cwiseAbs().maxCoeff());
        worst = std::max(worst, (local.col(j) - fd_local).cwiseAbs().maxCoeff());
      }
    }
  }
  return worst;
}

// Tolerance: with h = 1e-6 the central difference has truncation error ~h^2 |d^3x/dq^3| (below
// 1e-11 for these sub-metre chains) and rounding error ~eps |x| / h ~ 2e-16 * 1 / 1e-6 = 2e-10.
// Measured worst residual: about 1.5e-10 (printed below); the bound is ~10x that.
constexpr double kJacobianTolerance = 2e-9;

TEST(KinematicsTest, ExoskeletonJacobiansMatchFiniteDifferences) {
  const double worst = MaxJacobianResidual(test::Exoskeleton(), 20, 11);
  std::printf("exoskeleton: max |J - J_fd| = %.3g\n", worst);
  EXPECT_LT(worst, kJacobianTolerance);
}

TEST(KinematicsTest, HumanArmJacobiansMatchFiniteDifferences) {
  const double worst = MaxJacobianResidual(test::HumanArm(3), 20, 12);
  std::printf("human arm: max |J - J_fd| = %.3g\n", worst);
  EXPECT_LT(worst, kJacobianTolerance);
}

TEST(KinematicsTest, PaperJacobiansAreColumnsOfTheBaseJacobian) {
  const Model9& model = test::Exoskeleton();
  Data<9> data;
  test::RandomStates random(5);
  ForwardKinematics(model, data, random.Positions(model));
  const int ua = model.FrameIndex("ft_ua");
  const int fa = model.FrameIndex("ft_fa");
  const int ha = model.FrameIndex("ft_ha");
  // BAS: J_SC2^UA (SC2..SH2), J_EL1^FA (EL1..EL2), J_WR1^HA (WR1..WR3); FCM: base to each.
  Eigen::Matrix<double, 6, 3> j_sc2_ua, j_wr1_ha;
  Eigen::Matrix<double, 6, 2> j_el1_fa;
  Model9::Jacobian ua_all, fa_all, ha_all;
  ASSERT_EQ(
      FrameJacobian(model, data, ua, model.Range("SC2", "SH2"), ReferenceFrame::kLocal, j_sc2_ua),
      ModelStatus::kOk);
  ASSERT_EQ(
      FrameJacobian(model, data, fa, model.Range("EL1", "EL2"), ReferenceFrame::kLocal, j_el1_fa),
      ModelStatus::kOk);
  ASSERT_EQ(
      FrameJacobian(model, data, ha, model.Range("WR1", "WR3"), ReferenceFrame::kLocal, j_wr1_ha),
      ModelStatus::kOk);
  ASSERT_EQ(FrameJacobian(model, data, ua, JointRange{0, 9}, ReferenceFrame::kLocal, ua_all),
            ModelStatus::kOk);
  ASSERT_EQ(FrameJacobian(model, data, fa, JointRange{0, 9}, ReferenceFrame::kLocal, fa_all),
            ModelStatus::kOk);
  ASSERT_EQ(FrameJacobian(model, data, ha, JointRange{0, 9}, ReferenceFrame::kLocal, ha_all),
            ModelStatus::kOk);
  EXPECT_EQ(j_sc2_ua, ua_all.middleCols<3>(1));
  EXPECT_EQ(j_el1_fa, fa_all.middleCols<2>(4));
  EXPECT_EQ(j_wr1_ha, ha_all.middleCols<3>(6));
  // 2-2-2-3 layout: UA moves with SC1..SH2 only, FA with SC1..EL2, HA with all nine.
  EXPECT_TRUE(ua_all.rightCols<5>().isZero(0.0));
  EXPECT_FALSE(ua_all.col(3).isZero(0.0));
  EXPECT_TRUE(fa_all.rightCols<3>().isZero(0.0));
  EXPECT_FALSE(fa_all.col(5).isZero(0.0));
  EXPECT_FALSE(ha_all.col(8).isZero(0.0));
}

TEST(KinematicsTest, BadArgumentsReturnAStatus) {
  const Model9& model = test::Exoskeleton();
  Data<9> data;
  ForwardKinematics(model, data, Vector9::Zero());
  Eigen::Matrix<double, 6, 3> j = Eigen::Matrix<double, 6, 3>::Constant(7.0);
  EXPECT_EQ(FrameJacobian(model, data, 0, JointRange{0, 2}, ReferenceFrame::kLocal, j),
            ModelStatus::kBadSize);
  EXPECT_EQ(j(0, 0), 7.0);  // untouched
  EXPECT_EQ(FrameJacobian(model, data, 0, JointRange{7, 3}, ReferenceFrame::kLocal, j),
            ModelStatus::kBadJointRange);
  EXPECT_TRUE(j.isZero(0.0));
  j.setConstant(7.0);
  EXPECT_EQ(
      FrameJacobian(model, data, model.num_frames(), JointRange{0, 3}, ReferenceFrame::kLocal, j),
      ModelStatus::kBadFrame);
  EXPECT_TRUE(j.isZero(0.0));
  Eigen::Isometry3d pose;
  EXPECT_EQ(FramePlacement(model, data, -1, pose), ModelStatus::kBadFrame);
}

}  // namespace
}  // namespace exo::model
