// StrapModel and FtSensorModel: in a static pose each strap's wrench is stiffness x donning
// offset per axis, computed again from exo::controller's forward kinematics of both chains
// (independent of Bullet's frames); the two bodies get equal and opposite wrenches; the F/T
// sensor reads that wrench in its own frame; the sensor's signal chain (bias, seeded noise,
// quantisation, saturation with overload bits, sample-and-hold) against closed forms.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/model/kinematics.hpp"
#include "exo/sim/ft_sensor_model.hpp"
#include "sim_test_util.hpp"

namespace exo::sim {
namespace {

using test::Fk;
using test::InBulletOrder;
using test::Model9;
using test::Vector9;

SceneParams StaticScene() {
  SceneParams p;
  p.world.gravity = btVector3(0, 0, 0);
  return p;
}

// Donning pose (the common zero pose), one offset component at a time on every strap: the
// cuff sits at the nominal attachment, so d = -o and F = K_t o along that axis of A (in A's
// axes), nothing else; a rotation offset r0 about one axis gives T = K_r r0. Tolerance 1e-9 of the
// value: the only arithmetic is Bullet's forward kinematics of the same frames (round-off) and
// Rodrigues / quaternion log.
TEST(StrapTest, StaticForceIsStiffnessTimesDonningOffsetPerAxis) {
  const auto arm = test::ArmUrdf(1);
  for (int axis = 0; axis < 3; ++axis) {
    for (bool rotation : {false, true}) {
      SceneParams p = StaticScene();
      const double amount = rotation ? 0.05 : 0.004;  // 0.05 rad, 4 mm
      for (StrapParams& s : p.straps) {
        btVector3 o(0, 0, 0);
        o[axis] = amount;
        (rotation ? s.offset_rotation : s.offset_position) = o;
      }
      SimWorld world(*test::ExoUrdf(), arm.get(), p);
      for (int i = 0; i < world.num_straps(); ++i) {
        const StrapParams& s = world.strap(i).params();
        const StrapState& st = world.strap(i).state();
        const btVector3 k = rotation ? s.stiffness_angular : s.stiffness_linear;
        // In A's axes (the cuff frame's at the donning pose: x along the segment, y anterior,
        // z lateral, so not the world's).
        const btMatrix3x3 ra_t = st.attachment.getBasis().transpose();
        const btVector3 got = ra_t * (rotation ? st.torque : st.force);
        const btVector3 other = ra_t * (rotation ? st.force : st.torque);
        for (int c = 0; c < 3; ++c) {
          const double expected = c == axis ? k[c] * amount : 0.0;
          EXPECT_NEAR(got[c], expected, 1e-9 * k[axis] * amount)
              << s.name << (rotation ? " torque" : " force") << " axis " << axis << " comp " << c;
          EXPECT_NEAR(other[c], 0.0, 1e-9 * k[axis] * amount) << s.name;
        }
        EXPECT_NEAR(rotation ? st.rotation[axis] : st.displacement[axis], -amount, 1e-12);
      }
    }
  }
}

// A general static pose with a combined offset: the expected wrench is computed from
// exo::controller's FK of both chains, with no Bullet frame: A = T_seg(q_arm) T_seg(0)^-1
// T_cuff(0) offset (the strap is built at the zero pose), C = T_cuff(q_exo), d = R_A^T (p_C -
// p_A), r = log(R_A^T R_C), F = -R_A K_t d, T = -R_A K_r r. The F/T sensor's reading is then
// F_s = R_s^T F, T_s = R_s^T (T + (p_C - p_s) x F) with R_s, p_s from the exo model's FK.
// Tolerance 1e-7 relative: two FK implementations that agree to ~1e-15 m, scaled by the
// stiffnesses (4500 N/m x 0.3 m lever) and the log near the offsets used.
TEST(StrapTest, WrenchAndSensorReadingMatchIndependentKinematics) {
  const auto arm = test::ArmUrdf(1);
  const Model9 exo_model = Model9::FromUrdf(*test::ExoUrdf(), "exoskeleton");
  const Model9 arm_model = Model9::FromUrdf(*arm, "arm");
  SceneParams p = StaticScene();
  p.straps[0].offset_position = btVector3(0.003, -0.002, 0.004);
  p.straps[0].offset_rotation = btVector3(0.04, -0.03, 0.02);
  p.straps[1].offset_position = btVector3(-0.002, 0.005, 0.001);
  p.straps[1].offset_rotation = btVector3(-0.02, 0.05, 0.01);
  p.straps[2].offset_position = btVector3(0.001, 0.002, -0.003);
  p.straps[2].offset_rotation = btVector3(0.03, 0.01, -0.04);
  SimWorld world(*test::ExoUrdf(), arm.get(), p);
  // A nearby pose of both chains (the cuffs a few mm/deg off their attachments).
  Vector9 q_exo, q_arm;
  q_exo << 0.02, -0.01, 0.03, 0.02, -0.02, 0.04, 0.01, -0.02, 0.01;
  q_arm << 0.01, 0.01, 0.02, -0.03, 0.01, 0.03, -0.02, 0.01, 0.02;
  EXPECT_TRUE(
      world.SetExoState(InBulletOrder(world.exo(), exo_model, q_exo), std::array<double, 9>{}));
  EXPECT_TRUE(
      world.SetArmState(InBulletOrder(world.arm(), arm_model, q_arm), std::array<double, 9>{}));
  const char* sensors[3] = {"ft_ua", "ft_fa", "ft_ha"};
  for (int i = 0; i < 3; ++i) {
    const StrapParams& s = world.strap(i).params();
    const StrapState& st = world.strap(i).state();
    const test::StaticStrapWrench w =
        test::AnalyticStaticStrapWrench(s, exo_model, arm_model, q_exo, q_arm);
    const Eigen::Isometry3d& c = w.cuff;
    const Eigen::Vector3d& f = w.force;
    const Eigen::Vector3d& t = w.torque;
    const double f_tol = 1e-7 * f.norm(), t_tol = 1e-7 * t.norm();
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(st.force[k], f(k), f_tol) << s.name << " F" << k;
      EXPECT_NEAR(st.torque[k], t(k), t_tol) << s.name << " T" << k;
      EXPECT_NEAR(st.point[k], c.translation()(k), 1e-12) << s.name;
    }
    // The sensor: the same wrench in its frame.
    const Eigen::Isometry3d sensor = Fk(exo_model, q_exo, sensors[i]);
    const Eigen::Vector3d fs = sensor.rotation().transpose() * f;
    const Eigen::Vector3d ts =
        sensor.rotation().transpose() * (t + (c.translation() - sensor.translation()).cross(f));
    const int link = world.exo().LinkIndex(sensors[i]);
    const Wrench got =
        WrenchInSensorFrame(world.exo_kinematics().UrdfFrame(link), st.point, st.force, st.torque);
    std::printf("%s: |F| %.3f N, |T| %.4f N m; sensor [%.3f %.3f %.3f | %.4f %.4f %.4f]\n",
                s.name.c_str(), f.norm(), t.norm(), got[0], got[1], got[2], got[3], got[4], got[5]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(got[static_cast<std::size_t>(k)], fs(k), f_tol) << sensors[i];
      EXPECT_NEAR(got[static_cast<std::size_t>(k + 3)], ts(k), t_tol + 1e-7 * f.norm() * 0.1)
          << sensors[i];
    }
    // The load is real: several newtons and tenths of a newton metre.
    EXPECT_GT(f.norm(), 5.0);
    EXPECT_GT(t.norm(), 0.1);
  }
}

// Momentum: Apply() puts +W on the cuff link and -W on the human link (each as a force at its
// COM plus a torque); summed about the world origin the two must cancel (forces and moments),
// read back from Bullet's accumulated link forces. Tolerance: round-off of |F| x 1 m lever.
TEST(StrapTest, BodiesGetEqualAndOppositeWrenches) {
  const auto arm = test::ArmUrdf(1);
  SceneParams p = StaticScene();
  for (StrapParams& s : p.straps) {
    s.offset_position = btVector3(0.003, -0.004, 0.002);
    s.offset_rotation = btVector3(0.03, 0.02, -0.05);
  }
  SimWorld world(*test::ExoUrdf(), arm.get(), p);
  btMultiBody& e = world.exo().multibody();
  btMultiBody& h = world.arm().multibody();
  for (int i = 0; i < world.num_straps(); ++i) {
    e.clearForcesAndTorques();
    h.clearForcesAndTorques();
    const StrapModel& s = world.strap(i);
    s.Apply(world.arm_kinematics(), world.exo_kinematics());
    btVector3 force(0, 0, 0), moment(0, 0, 0);
    const auto add = [&](btMultiBody& mb, const BodyKinematics& kin) {
      for (int l = 0; l < mb.getNumLinks(); ++l) {
        force += mb.getLinkForce(l);
        moment += mb.getLinkTorque(l) + kin.link(l).com_pose.getOrigin().cross(mb.getLinkForce(l));
      }
    };
    add(e, world.exo_kinematics());
    add(h, world.arm_kinematics());
    // The cuff side alone carries the strap wrench: F and, about the origin, T + p_C x F.
    const StrapState& st = s.state();
    EXPECT_NEAR((e.getLinkForce(s.cuff_link()) - st.force).length(), 0.0, 1e-12);
    const double tol = 1e-12 * (st.force.length() + st.torque.length());
    EXPECT_LT(force.length(), tol) << s.params().name;
    EXPECT_LT(moment.length(), tol) << s.params().name;
    EXPECT_GT(st.force.length(), 5.0);
  }
  e.clearForcesAndTorques();
  h.clearForcesAndTorques();
}

// The strap pulls: with both bodies free (no gravity, no friction, no human torques), a
// translational donning offset makes the cuff move towards where it is worn, so the strap's
// displacement shrinks from its initial -o (a sign error in Apply() would make it grow). Over
// 20 ms both bodies' tissue-level spring (4.5 N/mm against kilograms) closes a good part of it.
TEST(StrapTest, FreeBodiesAreDrawnTogether) {
  const auto arm = test::ArmUrdf(1);
  SceneParams p = StaticScene();
  p.world.friction = false;
  for (StrapParams& s : p.straps) s.offset_position = btVector3(0.0, 0.004, 0.0);
  SimWorld world(*test::ExoUrdf(), arm.get(), p);
  std::vector<double> before;
  for (int i = 0; i < 3; ++i) before.push_back(world.strap(i).state().displacement.length());
  world.Step(20);
  for (int i = 0; i < 3; ++i) {
    const double after = world.strap(i).state().displacement.length();
    std::printf("strap %s: |d| %.4f mm -> %.4f mm in 20 ms\n", world.strap(i).params().name.c_str(),
                1e3 * before[static_cast<std::size_t>(i)], 1e3 * after);
    EXPECT_LT(after, 0.9 * before[static_cast<std::size_t>(i)]);
  }
}

FtSensorParams Quiet() {
  FtSensorParams p;
  p.name = "test";
  return p;
}

// Bias and quantisation: the reading is round((true + bias) / quantum) * quantum per axis.
TEST(StrapEngagementTest, FactorIsZeroBeforeAttachAndASmoothstepUpToOne) {
  const StrapEngagement e{.attach_s = 0.35, .engage_s = 0.1};
  EXPECT_EQ(e.Factor(0.0), 0.0);
  EXPECT_EQ(e.Factor(0.3499), 0.0);
  EXPECT_EQ(e.Factor(0.35), 0.0);
  EXPECT_NEAR(e.Factor(0.40), 0.5, 1e-12);       // 3/4 - 2/8 at x = 1/2 (0.4 - 0.35 rounds)
  EXPECT_NEAR(e.Factor(0.375), 0.15625, 1e-12);  // x = 1/4: 3/16 - 2/64
  EXPECT_EQ(e.Factor(0.45), 1.0);
  EXPECT_EQ(e.Factor(100.0), 1.0);
  // Continuous with zero slope at both ends: steps of 1e-6 s change it by O(1e-12) there,
  // and by at most 1.5 dt / engage_s (the largest slope, at x = 1/2) anywhere.
  EXPECT_LT(e.Factor(0.35 + 1e-6), 1e-9);
  EXPECT_GT(e.Factor(0.45 - 1e-6), 1.0 - 1e-9);
  for (int k = 0; k < 1200; ++k) {
    const double t = 0.34 + 1e-4 * k;
    EXPECT_LE(e.Factor(t + 1e-4) - e.Factor(t), 1.5 * 1e-4 / 0.1 + 1e-12) << t;
    EXPECT_GE(e.Factor(t + 1e-4), e.Factor(t)) << t;  // monotonic
  }
  // A step at attach_s without a ramp; strapped from the start by default.
  const StrapEngagement step{.attach_s = 0.2, .engage_s = 0.0};
  EXPECT_EQ(step.Factor(0.1999), 0.0);
  EXPECT_EQ(step.Factor(0.2), 1.0);
  EXPECT_EQ(StrapEngagement{}.Factor(0.0), 1.0);
  EXPECT_THROW((StrapEngagement{.attach_s = -1.0, .engage_s = 0.1}.Validate()), std::runtime_error);
  EXPECT_THROW((StrapEngagement{.attach_s = 0.0, .engage_s = 11.0}.Validate()), std::runtime_error);
}

TEST(StrapEngagementTest, StrapsCarryNothingBeforeAttachAndTheFullWrenchAfterTheRamp) {
  // The donning offsets of StaticForceIsStiffnessTimesDonningOffsetPerAxis (4 mm on y: F_y =
  // K_y 4 mm = 18 N once engaged), both bodies held at the donning pose (zero velocities, no
  // gravity): the strap wrench is exactly zero before attach_s, factor(t) of the full one
  // during the ramp (the same displacement, so the same full wrench), and whole after it.
  const auto arm = test::ArmUrdf(1);
  SceneParams p = StaticScene();
  for (StrapParams& s : p.straps) s.offset_position = btVector3(0, 0.004, 0);
  p.engagement = StrapEngagement{.attach_s = 0.05, .engage_s = 0.02};
  SceneParams full = StaticScene();
  for (StrapParams& s : full.straps) s.offset_position = btVector3(0, 0.004, 0);
  SimWorld reference(*test::ExoUrdf(), arm.get(), full);
  SimWorld world(*test::ExoUrdf(), arm.get(), p);
  const std::array<double, 9> zero{};
  for (int k = 0; k <= 100; ++k) {  // 1 ms steps to 0.1 s, the bodies re-held every step
    const double t = world.time_s();
    for (int i = 0; i < world.num_straps(); ++i) {
      const btVector3 f = world.strap(i).state().force;
      const btVector3 f_full = reference.strap(i).state().force;
      ASSERT_GT(f_full.length(), 17.0);
      if (t < 0.05) {
        EXPECT_EQ(f.length(), 0.0) << t;
        EXPECT_EQ(world.strap(i).state().torque.length(), 0.0) << t;
      } else {
        EXPECT_NEAR((f - p.engagement.Factor(t) * f_full).length(), 0.0, 1e-9 * f_full.length())
            << t;
      }
    }
    world.Step(1);
    EXPECT_TRUE(world.SetExoState(zero, zero));
    EXPECT_TRUE(world.SetArmState(zero, zero));
  }
  EXPECT_EQ(p.engagement.Factor(world.time_s()), 1.0);
}

TEST(FtSensorTest, BiasAndQuantisation) {
  FtSensorParams p = Quiet();
  p.bias = {0.5, -0.25, 0.013, 0.002, -0.0013, 0.0};
  FtSensorModel sensor(p);
  const Wrench truth = {1.234567, -3.0109, 0.0, 0.12345, 0.0, -0.00074};
  ASSERT_TRUE(sensor.Update(0.0, truth));
  // Expected, by hand: 1.734567 -> 86.73 quanta of 0.02 -> 87 -> 1.74; -3.2609 -> -163.045 ->
  // -163 -> -3.26; 0.013 -> 0.65 -> 1 -> 0.02; 0.12545 / 0.0005 = 250.9 -> 251 -> 0.1255;
  // -0.0013 -> -2.6 -> -3 -> -0.0015; -0.00074 -> -1.48 -> -1 -> -0.0005.
  const Wrench expected = {1.74, -3.26, 0.02, 0.1255, -0.0015, -0.0005};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(sensor.output().wrench[i], expected[i], 1e-12) << i;
  }
  EXPECT_EQ(sensor.output().overload_mask, 0);
  EXPECT_EQ(sensor.output().count, 1U);
}

// Saturation: |x| > range clips to +-range and sets overload bit i; NaN gives 0 and its bit.
TEST(FtSensorTest, SaturationSetsOverloadBits) {
  FtSensorModel sensor(Quiet());
  sensor.Update(0.0, {60.0, -50.0, -75.5, 4.9999, -5.2, std::nan("")});
  const FtSample& s = sensor.output();
  EXPECT_DOUBLE_EQ(s.wrench[0], 50.0);
  EXPECT_DOUBLE_EQ(s.wrench[1], -50.0);  // exactly at the range: not an overload
  EXPECT_DOUBLE_EQ(s.wrench[2], -50.0);
  EXPECT_NEAR(s.wrench[3], 5.0, 1e-12);  // 4.9999 quantises to 5.0000, not clipped
  EXPECT_DOUBLE_EQ(s.wrench[4], -5.0);
  EXPECT_DOUBLE_EQ(s.wrench[5], 0.0);
  EXPECT_EQ(s.overload_mask, 0b110101);
}

// Sample-and-hold: at 500 Hz with 1 ms updates every other update samples; in between the
// output holds even though the input changes. A late update skips the missed instants.
TEST(FtSensorTest, SampleAndHoldAtItsRate) {
  FtSensorParams p = Quiet();
  p.rate_hz = 500.0;
  FtSensorModel sensor(p);
  int taken = 0;
  for (int k = 0; k < 10; ++k) {
    const double t = 1e-3 * k;
    const bool sampled = sensor.Update(t, {static_cast<double>(k), 0, 0, 0, 0, 0});
    EXPECT_EQ(sampled, k % 2 == 0) << k;
    taken += sampled ? 1 : 0;
    // The held value is the input of the last even k.
    EXPECT_DOUBLE_EQ(sensor.output().wrench[0], static_cast<double>(k - k % 2)) << k;
    EXPECT_DOUBLE_EQ(sensor.output().time_s, 1e-3 * (k - k % 2));
  }
  EXPECT_EQ(taken, 5);
  EXPECT_EQ(sensor.output().count, 5U);
  // Late by 7 ms (instants 10, 12, 14 ms missed): sample at 16.5 ms, next due at 18 ms.
  EXPECT_TRUE(sensor.Update(16.5e-3, {1, 0, 0, 0, 0, 0}));
  EXPECT_FALSE(sensor.Update(17.9e-3, {2, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(sensor.Update(18e-3, {3, 0, 0, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(sensor.output().wrench[0], 3.0);
}

// Noise: per-axis Gaussian with the configured std, seeded. Over n = 20000 samples of a zero
// wrench the sample mean must be within 5 sigma / sqrt(n) of 0 and the sample std within 5
// standard errors (sigma / sqrt(2 n)) of sigma plus quantisation (variance q^2 / 12, under
// 0.1 % of sigma^2 here). Axes with std 0 stay exactly 0.
TEST(FtSensorTest, SeededNoiseStatistics) {
  FtSensorParams p = Quiet();
  p.noise_std = {0.5, 0.2, 0.0, 0.01, 0.004, 0.0};
  p.seed = 42;
  FtSensorModel sensor(p);
  constexpr int kN = 20000;
  std::array<double, 6> sum{}, sum_sq{};
  for (int k = 0; k < kN; ++k) {
    ASSERT_TRUE(sensor.Update(1e-3 * k, Wrench{}));
    for (std::size_t i = 0; i < 6; ++i) {
      sum[i] += sensor.output().wrench[i];
      sum_sq[i] += sensor.output().wrench[i] * sensor.output().wrench[i];
    }
  }
  for (std::size_t i = 0; i < 6; ++i) {
    const double sigma = p.noise_std[i];
    const double mean = sum[i] / kN;
    const double std_dev = std::sqrt(sum_sq[i] / kN - mean * mean);
    std::printf("axis %zu: sigma %.4g, mean %.3g, std %.4g\n", i, sigma, mean, std_dev);
    if (sigma == 0.0) {
      EXPECT_EQ(sum_sq[i], 0.0);
      continue;
    }
    const double q = i < 3 ? p.force_resolution_n : p.torque_resolution_nm;
    const double expected_std = std::sqrt(sigma * sigma + q * q / 12.0);
    EXPECT_LT(std::abs(mean), 5.0 * sigma / std::sqrt(kN)) << i;
    EXPECT_LT(std::abs(std_dev - expected_std), 5.0 * sigma / std::sqrt(2.0 * kN)) << i;
  }
}

// Same seed, same samples; another seed, other samples.
TEST(FtSensorTest, SameSeedSameSamples) {
  FtSensorParams p = Quiet();
  p.noise_std = {0.3, 0.3, 0.3, 0.005, 0.005, 0.005};
  p.seed = 7;
  FtSensorModel a(p), b(p);
  p.seed = 8;
  FtSensorModel c(p);
  int differ = 0;
  for (int k = 0; k < 1000; ++k) {
    const Wrench w = {std::sin(k * 0.01), 1.0, -2.0, 0.1, 0.0, -0.05};
    a.Update(1e-3 * k, w);
    b.Update(1e-3 * k, w);
    c.Update(1e-3 * k, w);
    ASSERT_EQ(a.output().wrench, b.output().wrench) << k;
    differ += a.output().wrench != c.output().wrench ? 1 : 0;
  }
  EXPECT_GT(differ, 990);  // all but a chance coincidence on every axis
}

TEST(FtSensorTest, RejectsBadParameters) {
  FtSensorParams p = Quiet();
  p.noise_std[2] = -0.1;
  EXPECT_THROW(FtSensorModel{p}, std::runtime_error);
  p = Quiet();
  p.force_resolution_n = 0.0;
  EXPECT_THROW(FtSensorModel{p}, std::runtime_error);
  p = Quiet();
  p.rate_hz = std::nan("");
  EXPECT_THROW(FtSensorModel{p}, std::runtime_error);
  p = Quiet();
  p.bias[5] = INFINITY;
  EXPECT_THROW(FtSensorModel{p}, std::runtime_error);
}

}  // namespace
}  // namespace exo::sim
