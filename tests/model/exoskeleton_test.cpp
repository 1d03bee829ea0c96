// urdf/exoskeleton.urdf against the seed paper and the human arm: the 2-2-2-3 joint layout and
// sensor frames, joint limits covering the human range of motion, velocity limits above the
// paper's measured 9.319 rad/s, effort limits above the device's own gravity torques.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "exo/model/dynamics.hpp"
#include "exo/model/kinematics.hpp"
#include "model_test_util.hpp"

namespace exo::model {
namespace {

using test::Model9;
using test::Vector9;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

TEST(ExoskeletonTest, HasThePaperJointLayoutAndSensorFrames) {
  const Model9& exo = test::Exoskeleton();
  const char* names[] = {"SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3"};
  for (int i = 0; i < 9; ++i) EXPECT_EQ(exo.joint_name(i), names[i]);
  // Serial chain: each joint's parent is the previous one.
  for (int i = 0; i < 9; ++i) EXPECT_EQ(exo.body(i).parent, i - 1);
  // UA sensor after SH2 (before the EL1 rotation), FA after EL2, HA after WR3; cuffs on them.
  EXPECT_EQ(exo.frame(exo.FrameIndex("ft_ua")).body, exo.JointIndex("SH2"));
  EXPECT_EQ(exo.frame(exo.FrameIndex("ft_fa")).body, exo.JointIndex("EL2"));
  EXPECT_EQ(exo.frame(exo.FrameIndex("ft_ha")).body, exo.JointIndex("WR3"));
  for (const char* cuff : {"cuff_ua", "cuff_fa", "cuff_ha"}) {
    EXPECT_GE(exo.FrameIndex(cuff), 0);
  }
}

TEST(ExoskeletonTest, SensorFramesPointAlongTheSegmentsWithCuffsOnTheLimbAxis) {
  const Model9& exo = test::Exoskeleton();
  Data<9> data;
  ForwardKinematics(exo, data, Vector9::Zero());
  // Zero pose: arm hanging. Sensor x distal (-z), y anterior (+x), z lateral (-y, right arm).
  const std::array<std::pair<const char*, const char*>, 3> pairs{
      {{"ft_ua", "cuff_ua"}, {"ft_fa", "cuff_fa"}, {"ft_ha", "cuff_ha"}}};
  const int shoulder = exo.JointIndex("EL1");  // joint centre on the upper-arm axis
  for (const auto& [sensor, cuff] : pairs) {
    Eigen::Isometry3d s, c;
    ASSERT_EQ(FramePlacement(exo, data, exo.FrameIndex(sensor), s), ModelStatus::kOk);
    ASSERT_EQ(FramePlacement(exo, data, exo.FrameIndex(cuff), c), ModelStatus::kOk);
    EXPECT_TRUE(s.linear().col(0).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12)) << sensor;
    EXPECT_TRUE(s.linear().col(1).isApprox(Eigen::Vector3d::UnitX(), 1e-12)) << sensor;
    EXPECT_TRUE(s.linear().col(2).isApprox(-Eigen::Vector3d::UnitY(), 1e-12)) << sensor;
    EXPECT_TRUE(c.linear().isApprox(s.linear(), 1e-12)) << cuff;
    // The limb axis in the zero pose is the vertical through the shoulder centre.
    const Eigen::Vector3d axis_point = data.position_world[shoulder];
    EXPECT_NEAR(c.translation().x(), axis_point.x(), 1e-12) << cuff;
    EXPECT_NEAR(c.translation().y(), axis_point.y(), 1e-12) << cuff;
    EXPECT_LT(s.translation().y(), axis_point.y() - 0.05) << sensor << " is lateral";
  }
}

TEST(ExoskeletonTest, VelocityLimitsAllowThePapersPeakJointSpeed) {
  // Seed paper, table "Max speed": 9.319 rad/s (EL1, volunteer #1, punching).
  const Model9& exo = test::Exoskeleton();
  for (int i = 0; i < 9; ++i) EXPECT_GT(exo.velocity_limit()(i), 9.319) << exo.joint_name(i);
}

TEST(ExoskeletonTest, EffortLimitsHoldTheExoskeletonAgainstGravity) {
  const Model9& exo = test::Exoskeleton();
  Data<9> data;
  test::RandomStates random(41);
  Vector9 worst = Vector9::Zero();
  for (int s = 0; s < 20000; ++s) {
    worst = worst.cwiseMax(Gravity(exo, data, random.Positions(exo)).cwiseAbs());
  }
  for (int i = 0; i < 9; ++i) {
    std::printf("%s: max |g| %.2f N m of effort limit %.1f N m\n", exo.joint_name(i).c_str(),
                worst(i), exo.effort_limit()(i));
    // Holding itself must leave at least a third of the torque for assistance and dynamics.
    EXPECT_LT(worst(i), 2.0 / 3.0 * exo.effort_limit()(i)) << exo.joint_name(i);
  }
}

/// World axis of joint `name` in the zero pose.
Eigen::Vector3d ZeroPoseAxis(const Model9& model, const std::string& name) {
  Data<9> data;
  ForwardKinematics(model, data, Vector9::Zero());
  return data.axis_world[model.JointIndex(name)];
}

TEST(ExoskeletonTest, OneToOneJointsShareTheHumanAxesAndCoverTheirRange) {
  const Model9& exo = test::Exoskeleton();
  const Model9 arm = test::HumanArm(1);
  const std::array<std::pair<const char*, const char*>, 7> pairs{{
      {"SC1", "sc_elevation"},
      {"SC2", "sc_protraction"},
      {"EL1", "shoulder_rotation"},
      {"EL2", "elbow_flexion"},
      {"WR1", "forearm_pronation"},
      {"WR2", "wrist_flexion"},
      {"WR3", "wrist_deviation"},
  }};
  Data<9> exo_data, arm_data;
  ForwardKinematics(exo, exo_data, Vector9::Zero());
  ForwardKinematics(arm, arm_data, Vector9::Zero());
  for (const auto& [e, h] : pairs) {
    const int ei = exo.JointIndex(e);
    const int hi = arm.JointIndex(h);
    EXPECT_TRUE(exo_data.axis_world[ei].isApprox(arm_data.axis_world[hi], 1e-12)) << e;
    // config/exoskeleton.yaml is set for volunteer #1: joint centres within 1 mm (the human
    // clavicle is 0.095 x 1.75 = 0.16625 m, the exoskeleton's shoulder width 0.166 m).
    EXPECT_LT((exo_data.position_world[ei] - arm_data.position_world[hi]).norm(), 1e-3) << e;
    if (std::string(e) != "EL1") {  // EL1 is checked with the shoulder gimbal below
      EXPECT_LE(exo.lower_limit()(ei), arm.lower_limit()(hi)) << e;
      EXPECT_GE(exo.upper_limit()(ei), arm.upper_limit()(hi)) << e;
    }
  }
}

Eigen::Matrix3d Rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// The two solutions of R = Rot(d, t1) Rot(s, t2) Rot(z, t3) for a gimbal with s normal to d
/// and to z (the exoskeleton's SH1, SH2, EL1 in the zero pose).
std::array<Eigen::Vector3d, 2> GimbalSolutions(const Eigen::Vector3d& d, const Eigen::Vector3d& s,
                                               const Eigen::Vector3d& z, const Eigen::Matrix3d& r) {
  const Eigen::Vector3d w = r * z;
  // d . Rot(s, t2) z = cos(t2) d.z + sin(t2) d.(s x z) must equal d . w.
  const double alpha = std::atan2(d.dot(s.cross(z)), d.dot(z));
  const double amplitude = std::hypot(d.dot(s.cross(z)), d.dot(z));
  const double c = std::clamp(d.dot(w) / amplitude, -1.0, 1.0);
  std::array<Eigen::Vector3d, 2> out;
  for (int branch = 0; branch < 2; ++branch) {
    const double t2 = alpha + (branch == 0 ? 1.0 : -1.0) * std::acos(c);
    const Eigen::Vector3d v = Rot(s, t2) * z;
    const double t1 = std::atan2(d.dot(v.cross(w)), v.dot(w) - d.dot(v) * d.dot(w));
    const Eigen::Matrix3d rest = (Rot(d, t1) * Rot(s, t2)).transpose() * r;
    // `rest` is a rotation about z = UnitZ (asserted by the caller).
    const double t3 = std::atan2(rest(1, 0), rest(0, 0));
    out[static_cast<std::size_t>(branch)] = Eigen::Vector3d(t1, t2, t3);
  }
  return out;
}

TEST(ExoskeletonTest, ShoulderGimbalFollowsTheHumanShoulderMotions) {
  // Human motions (AAOS ranges): flexion 0..180, extension 0..60, abduction 0..180, adduction
  // 0..30, horizontal flexion 0..130 and extension 0..45 at 90 degrees abduction, internal and
  // external rotation 70/90 at rest, at 90 abduction and at 90 flexion. Each path of human
  // upper-arm orientations is followed continuously by SH1, SH2, EL1; the solution must stay in
  // the URDF limits and reproduce the human orientation through the exoskeleton's own FK.
  const Model9& exo = test::Exoskeleton();
  const Model9 arm = test::HumanArm(1);
  const Eigen::Vector3d d = ZeroPoseAxis(exo, "SH1");
  const Eigen::Vector3d s = ZeroPoseAxis(exo, "SH2");
  const Eigen::Vector3d z = ZeroPoseAxis(exo, "EL1");
  ASSERT_NEAR(s.dot(d), 0.0, 1e-12);
  ASSERT_NEAR(s.dot(z), 0.0, 1e-12);
  ASSERT_TRUE(z.isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  const int fl = arm.JointIndex("shoulder_flexion");
  const int ab = arm.JointIndex("shoulder_abduction");
  const int ro = arm.JointIndex("shoulder_rotation");
  const int upper_arm = arm.FrameIndex("upper_arm");
  Data<9> arm_data;
  // Human upper-arm orientation for shoulder angles (flexion, abduction, rotation) [deg].
  auto human = [&](double f, double a, double r) {
    Vector9 q = Vector9::Zero();
    q(fl) = f * kDeg;
    q(ab) = a * kDeg;
    q(ro) = r * kDeg;
    ForwardKinematics(arm, arm_data, q);
    Eigen::Isometry3d pose;
    EXPECT_EQ(FramePlacement(arm, arm_data, upper_arm, pose), ModelStatus::kOk);
    return Eigen::Matrix3d(pose.linear());
  };
  const Eigen::Matrix3d abducted = human(0, 90, 0);
  using Path = std::function<Eigen::Matrix3d(double)>;  // t in [0, 1]
  struct Motion {
    const char* name;
    Path path;
    const char* start;  // motion whose end this one starts from ("" = zero pose)
  };
  const std::vector<Motion> motions = {
      {"flexion", [&](double t) { return human(180 * t, 0, 0); }, ""},
      {"extension", [&](double t) { return human(-60 * t, 0, 0); }, ""},
      {"abduction", [&](double t) { return human(0, 180 * t, 0); }, ""},
      {"adduction", [&](double t) { return human(0, -30 * t, 0); }, ""},
      {"to 90 abduction", [&](double t) { return human(0, 90 * t, 0); }, ""},
      {"horizontal flexion",
       [&](double t) {
         return Eigen::Matrix3d(Rot(Eigen::Vector3d::UnitZ(), 130 * kDeg * t) * abducted);
       },
       "to 90 abduction"},
      {"horizontal extension",
       [&](double t) {
         return Eigen::Matrix3d(Rot(Eigen::Vector3d::UnitZ(), -45 * kDeg * t) * abducted);
       },
       "to 90 abduction"},
      {"internal rotation", [&](double t) { return human(0, 0, 70 * t); }, ""},
      {"external rotation", [&](double t) { return human(0, 0, -90 * t); }, ""},
      {"internal rotation abducted", [&](double t) { return human(0, 90, 70 * t); },
       "to 90 abduction"},
      {"external rotation abducted", [&](double t) { return human(0, 90, -90 * t); },
       "to 90 abduction"},
      {"to 90 flexion", [&](double t) { return human(90 * t, 0, 0); }, ""},
      {"internal rotation flexed", [&](double t) { return human(90, 0, 70 * t); }, "to 90 flexion"},
      {"external rotation flexed", [&](double t) { return human(90, 0, -90 * t); },
       "to 90 flexion"},
  };
  const int sh1 = exo.JointIndex("SH1");
  const int sh2 = exo.JointIndex("SH2");
  const int el1 = exo.JointIndex("EL1");
  const int exo_upper_arm = exo.FrameIndex("el1_link");
  Data<9> exo_data;
  std::vector<std::pair<std::string, Eigen::Vector3d>> ends;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  for (const Motion& m : motions) {
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (const auto& [name, end] : ends) {
      if (name == m.start) t = end;
    }
    for (int k = 0; k <= 180; ++k) {
      const Eigen::Matrix3d target = m.path(k / 180.0);
      // Of the two branches (each angle unwrapped next to the previous step), the closest.
      Eigen::Vector3d best = t;
      double best_distance = 1e300;
      for (Eigen::Vector3d candidate : GimbalSolutions(d, s, z, target)) {
        for (int i = 0; i < 3; ++i) {
          candidate(i) += 2 * kPi * std::round((t(i) - candidate(i)) / (2 * kPi));
        }
        if ((candidate - t).norm() < best_distance) {
          best_distance = (candidate - t).norm();
          best = candidate;
        }
      }
      t = best;
      Vector9 q = Vector9::Zero();
      q(sh1) = t(0);
      q(sh2) = t(1);
      q(el1) = t(2);
      ForwardKinematics(exo, exo_data, q);
      Eigen::Isometry3d pose;
      ASSERT_EQ(FramePlacement(exo, exo_data, exo_upper_arm, pose), ModelStatus::kOk);
      // Exact solution through an independent route (closed form vs FK): 1e-9 allows for
      // acos near +-1 at the ends of the paths.
      ASSERT_LT((pose.linear() - target).cwiseAbs().maxCoeff(), 1e-9) << m.name << " step " << k;
      for (int i = 0; i < 3; ++i) {
        const int joint = (i == 0 ? sh1 : i == 1 ? sh2 : el1);
        EXPECT_GE(t(i), exo.lower_limit()(joint)) << m.name << " step " << k;
        EXPECT_LE(t(i), exo.upper_limit()(joint)) << m.name << " step " << k;
      }
      lo = lo.cwiseMin(t);
      hi = hi.cwiseMax(t);
    }
    ends.emplace_back(m.name, t);
  }
  std::printf("shoulder motions need SH1 %.0f..%.0f, SH2 %.0f..%.0f, EL1 %.0f..%.0f deg\n",
              lo(0) / kDeg, hi(0) / kDeg, lo(1) / kDeg, hi(1) / kDeg, lo(2) / kDeg, hi(2) / kDeg);
}

}  // namespace
}  // namespace exo::model
