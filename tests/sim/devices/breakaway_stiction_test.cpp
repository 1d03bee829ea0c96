// The controller's breakaway assistance (exo::controller BreakawayAssistance, issue 17) against
// the simulator's stiction (exo::sim's joint constraint solver holds a joint exactly until the
// applied torque exceeds f_s): a person's torque below static friction leaves the joint stuck
// with the smoothed Stribeck compensation alone (it is zero at v = 0) and breaks it away with the
// assistance; with no push the assistance is zero and a moving joint coasts to rest.
//
// Set-up: the exoskeleton alone in exo::sim, no gravity (the torques below are the only load),
// every joint at rest; the controller at 80 Hz on the joint's true velocity: each 12.5 ms the
// drive's command is f(v) + b(v, tau_h) from the repository's controller_law.yaml, held over
// the cycle (the drives' one-cycle sample-and-hold); the person's torque tau_h acts on the joint
// as an external torque every sub-step.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "../sim_test_util.hpp"
#include "exo/controller/law/feed_forward.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim {
namespace {

constexpr double kCycle = 0.0125;  // 80 Hz
constexpr int kSubSteps = 13;      // exo-sim's 12.5 ms / 13 = 0.96 ms

struct LoopRun {
  double travel = 0.0;     ///< joint travel [rad]
  double max_speed = 0.0;  ///< largest |v| of the joint [rad/s]
  double final_speed = 0.0;
  double max_assist = 0.0;  ///< largest |b| commanded [N m]
};

/// `seconds` of the loop on joint `j` with the person's torque `tau_h` [N m] and the given
/// breakaway fraction; the joint starts at `v0` [rad/s].
LoopRun Loop(int j, double tau_h, double beta, double seconds, double v0 = 0.0) {
  controller::ControlLawConfig law =
      controller::LoadControlLawConfig(test::SourcePath("config/controller_law.yaml"));
  controller::FrictionParameters f = law.feedforward.friction[static_cast<std::size_t>(j)];
  f.breakaway_fraction = beta;
  SceneParams p;
  p.world.gravity = btVector3(0, 0, 0);
  p.world.sub_step_s = kCycle / kSubSteps;
  SimWorld world(*test::ExoUrdf(), nullptr, p);
  // The controller's friction model is the simulator's drive (LawConfigTest keeps them equal).
  EXPECT_DOUBLE_EQ(world.drive(j).params().friction.stiction_nm, f.stiction);
  std::array<double, 9> q{};
  std::array<double, 9> qd{};
  q = {0.1, 0.05, 0.5, 0.3, -0.3, 1.0, 0.2, -0.2, 0.1};
  qd[static_cast<std::size_t>(j)] = v0;
  EXPECT_TRUE(world.SetExoState(q, qd));
  JointDriveModel& drive = world.drive(j);
  const double q0 = drive.position_rad();
  world.SetExtraTorque(false, j, tau_h);
  LoopRun r;
  for (int k = 0; k < static_cast<int>(seconds / kCycle); ++k) {
    const double v = drive.velocity_rad_s();
    const double b = controller::BreakawayAssistance(f, v, tau_h);
    r.max_assist = std::max(r.max_assist, std::abs(b));
    drive.SetTorqueCommand(controller::SmoothedStribeckFriction(f, v) + b);
    world.Step(kSubSteps);
    r.max_speed = std::max(r.max_speed, std::abs(drive.velocity_rad_s()));
  }
  r.travel = drive.position_rad() - q0;
  r.final_speed = drive.velocity_rad_s();
  return r;
}

TEST(BreakawayStictionTest, APushBelowStaticFrictionBreaksAwayOnlyWithTheAssistance) {
  // EL1 (smoothing velocity 0.4 rad/s, the widest of the elbow) and WR3 (1.3 rad/s), pushed
  // with 0.6 f_s: below the static friction, above what the assistance needs (tau_h >= f_s / 2
  // with tau_on = f_s: 0.6 f_s + 0.6 f_s = 1.2 f_s > f_s).
  for (const int j : {4, 8}) {
    const double fs =
        DefaultJointDriveParams(
            test::ExoUrdf()
                ->getJoint(SimWorld(*test::ExoUrdf(), nullptr, SceneParams{}).exo().joint_name(j))
                ->limits->effort)
            .friction.stiction_nm;
    const double push = 0.6 * fs;
    const LoopRun stuck = Loop(j, push, 0.0, 1.0);
    const LoopRun freed = Loop(j, push, 1.0, 1.0);
    std::printf(
        "joint %d, f_s %.3f N m, push %.3f N m: without assistance travel %.3g rad; with "
        "it %.3g rad, max speed %.3g rad/s, max assistance %.3f N m\n",
        j, fs, push, stuck.travel, freed.travel, freed.max_speed, freed.max_assist);
    // Stuck: the stick constraint holds to round-off (FrictionTest.HoldsBelowBreakawayAndMovesAbove
    // measured 0 rad at 0.99 f_s); 1e-9 rad is 1/3800 of an encoder count.
    EXPECT_LT(std::abs(stuck.travel), 1e-9) << j;
    // Freed: in the push's direction, by more than 10 mrad (2600 encoder counts) in 1 s.
    EXPECT_GT(freed.travel, 0.01) << j;
    EXPECT_LE(freed.max_assist, fs + 1e-12) << j;  // never more than the static friction
  }
}

TEST(BreakawayStictionTest, NoPushNoAssistanceAndAMovingJointComesToRest) {
  for (const int j : {4, 8}) {
    // At rest with no push: nothing moves, the assistance is exactly zero.
    const LoopRun still = Loop(j, 0.0, 1.0, 1.0);
    EXPECT_EQ(still.max_assist, 0.0) << j;
    EXPECT_LT(std::abs(still.travel), 1e-9) << j;
    // Started at 0.5 rad/s with no push: the compensation (f(v) below the true friction, b = 0)
    // cannot sustain the motion: the joint stops within 2 s, no run-away.
    const LoopRun coast = Loop(j, 0.0, 1.0, 2.0, 0.5);
    std::printf("joint %d from 0.5 rad/s, no push: travel %.3g rad, final speed %.3g rad/s\n", j,
                coast.travel, coast.final_speed);
    EXPECT_EQ(coast.max_assist, 0.0) << j;
    EXPECT_LT(std::abs(coast.final_speed), 1e-3) << j;
    EXPECT_LE(coast.max_speed, 0.5 + 1e-6) << j;
  }
}

}  // namespace
}  // namespace exo::sim
