// SafetySupervisor: every fault reaches its safe state within the documented cycles
// (docs/safety.md), walls push back, torque and rate limits hold, a NaN never reaches the
// output, the cycle does not allocate, bad configuration throws naming the key.
#include "exo/controller/safety/supervisor.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "allocation_counter.hpp"
#include "scratch_dir.hpp"

namespace exo::controller {
namespace {

constexpr double kPeriod = 1.0 / 80.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint16_t kOperationEnabled = 0x1237;

SafetyLimits TestLimits() {
  SafetyLimits l;
  l.lower = JointVector::Constant(-1.0);
  l.upper = JointVector::Constant(1.0);
  l.velocity = JointVector::Constant(12.0);
  l.torque = JointVector::Constant(20.0);
  return l;
}

/// A healthy cycle: every frame fresh, drives enabled, sensors changing slowly.
struct Bench {
  SafetyConfig config;
  SafetySupervisor sup;
  SafetyInput in;
  SafetyOutput out;
  std::array<BusCondition, 1> buses{BusCondition::kErrorActive};
  int k = 0;

  explicit Bench(SafetyConfig c = SafetyConfig{}) : config(c), sup(c, TestLimits(), kPeriod) {
    for (auto& d : in.drives) {
      d.tpdo1_fresh = true;
      d.tpdo2_fresh = true;
      d.statusword = kOperationEnabled;
    }
    for (auto& s : in.sensors) s.fresh = true;
    in.buses = buses;
    sup.Reset();
  }
  /// Advances the sensors' readings (so that nothing is stuck) and steps once.
  SupervisorState Step() {
    ++k;
    for (int s = 0; s < kCuffs; ++s) in.sensors[s].wrench(0) = 0.01 * ((k + s) % 17);
    return sup.Step(in, out);
  }
  /// Steps until the state differs from kRunning or `max` cycles; returns the cycles taken.
  int StepsToLeaveRunning(int max) {
    for (int i = 1; i <= max; ++i) {
      if (Step() != SupervisorState::kRunning) return i;
    }
    return -1;
  }
  [[nodiscard]] bool AllDrives(DriveCommand c) const {
    for (const DriveCommand d : out.drive_command) {
      if (d != c) return false;
    }
    return true;
  }
  [[nodiscard]] bool Logged(FaultKind kind) const {
    for (std::size_t i = 0; i < sup.log().size(); ++i) {
      if (sup.log()[i].kind == kind) return true;
    }
    return false;
  }
};

TEST(SafetySupervisorTest, StartsDisabledAndRunsAfterReset) {
  SafetySupervisor sup(SafetyConfig{}, TestLimits(), kPeriod);
  EXPECT_EQ(sup.state(), SupervisorState::kDisabled);
  Bench b;
  for (int i = 0; i < 200; ++i) ASSERT_EQ(b.Step(), SupervisorState::kRunning) << i;
  EXPECT_TRUE(b.AllDrives(DriveCommand::kEnable));
  EXPECT_EQ(b.sup.log().size(), 0U);
}

TEST(SafetySupervisorTest, RunningPassesLawTorqueWithinLimits) {
  Bench b;
  b.in.tau_cmd = JointVector::LinSpaced(-1.0, 1.0);
  for (int i = 0; i < 5; ++i) b.Step();
  for (int j = 0; j < kJoints; ++j) EXPECT_DOUBLE_EQ(b.out.tau(j), b.in.tau_cmd(j));
}

// --- sensor faults -> hold, in the cycle of detection ---------------------------------------

TEST(SafetySupervisorTest, SensorNonFiniteHoldsAtOnce) {
  Bench b;
  b.Step();
  b.in.sensors[1].wrench(4) = kNaN;
  // Step() overwrites axis 0 only; axis 4 stays NaN.
  EXPECT_EQ(b.StepsToLeaveRunning(1), 1);
  EXPECT_EQ(b.sup.state(), SupervisorState::kHold);
  EXPECT_EQ(b.sup.cause(), FaultKind::kSensorNonFinite);
  EXPECT_TRUE(b.AllDrives(DriveCommand::kEnable));
  const FaultRecord& r = b.sup.log()[0];
  EXPECT_EQ(r.source, FaultSource::kSensor);
  EXPECT_EQ(r.index, 1);
  EXPECT_EQ(r.axis, 4);
}

TEST(SafetySupervisorTest, SensorOutOfRangeHoldsAtOnce) {
  for (const bool by_flag : {false, true}) {
    Bench b;
    b.Step();
    if (by_flag) {
      b.in.sensors[2].overload_mask = 0x04;  // Fz flagged
    } else {
      b.in.sensors[2].wrench(5) = -5.0;  // |Tz| at the 5 N m range
    }
    EXPECT_EQ(b.StepsToLeaveRunning(1), 1);
    EXPECT_EQ(b.sup.cause(), FaultKind::kSensorRange);
    EXPECT_EQ(b.sup.log()[0].axis, by_flag ? 2 : 5);
  }
}

TEST(SafetySupervisorTest, SensorTimeoutHoldsOnMissNPlusOne) {
  SafetyConfig c;
  c.max_missed_cycles = 3;
  Bench b(c);
  b.Step();
  b.in.sensors[0].fresh = false;
  // Misses 1..3 are tolerated (held, logged once as a missed frame); the 4th trips.
  EXPECT_EQ(b.StepsToLeaveRunning(10), 4);
  EXPECT_EQ(b.sup.cause(), FaultKind::kSensorTimeout);
  EXPECT_TRUE(b.Logged(FaultKind::kMissedFrame));
}

TEST(SafetySupervisorTest, MissedFramesOfDriveAndSensorAreLoggedApart) {
  Bench b;
  b.Step();
  b.in.drives[0].tpdo1_fresh = false;
  b.in.sensors[0].fresh = false;
  EXPECT_EQ(b.Step(), SupervisorState::kRunning);
  ASSERT_EQ(b.sup.log().size(), 2U);
  EXPECT_EQ(b.sup.log()[0].kind, FaultKind::kMissedFrame);
  EXPECT_EQ(b.sup.log()[0].source, FaultSource::kJoint);
  EXPECT_EQ(b.sup.log()[1].kind, FaultKind::kMissedFrame);
  EXPECT_EQ(b.sup.log()[1].source, FaultSource::kSensor);
  EXPECT_EQ(b.sup.log()[1].index, 0);
  b.Step();  // the second miss of the same runs: not logged again
  EXPECT_EQ(b.sup.log().size(), 2U);
}

TEST(SafetySupervisorTest, SingleMissingFramesNeverTrip) {
  Bench b;
  for (int i = 0; i < 300; ++i) {
    b.in.sensors[i % 3].fresh = (i % 5) != 0;       // one miss in five
    b.in.drives[i % 9].tpdo1_fresh = (i % 4) != 0;  // one miss in four
    ASSERT_EQ(b.Step(), SupervisorState::kRunning) << i;
    b.in.sensors[i % 3].fresh = true;
    b.in.drives[i % 9].tpdo1_fresh = true;
  }
  EXPECT_GT(b.sup.stats().sensor_missed[0], 0U);
}

TEST(SafetySupervisorTest, StuckSensorHoldsAfterStuckCycles) {
  SafetyConfig c;
  c.stuck_cycles = 20;
  Bench b(c);
  b.Step();
  // Freeze FA; UA and HA keep changing (Bench::Step changes axis 0 of each, so write FA after).
  const Wrench frozen = b.in.sensors[1].wrench;
  int cycles = 0;
  for (int i = 1; i <= 40; ++i) {
    ++b.k;
    for (int s : {0, 2}) b.in.sensors[s].wrench(0) = 0.01 * ((b.k + s) % 17);
    b.in.sensors[1].wrench = frozen;
    if (b.sup.Step(b.in, b.out) != SupervisorState::kRunning) {
      cycles = i;
      break;
    }
  }
  // The first frozen reading is the 1st identical one; the 20th trips.
  EXPECT_EQ(cycles, 20);
  EXPECT_EQ(b.sup.cause(), FaultKind::kSensorStuck);
  EXPECT_EQ(b.sup.log()[0].index, 1);
}

TEST(SafetySupervisorTest, AllSensorsStillIsNotStuck) {
  SafetyConfig c;
  c.stuck_cycles = 10;
  Bench b(c);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(b.sup.Step(b.in, b.out), SupervisorState::kRunning);
}

// --- drive and bus faults -> quick stop, in the cycle of detection ---------------------------

TEST(SafetySupervisorTest, DriveFaultsQuickStopAllDrivesAtOnce) {
  struct Case {
    const char* name;
    FaultKind kind;
    void (*inject)(Bench&);
    int cycles;  // documented in docs/safety.md
  };
  static std::array<EmcyEvent, 1> emcy{EmcyEvent{5, 0x2310, 0x03}};
  static std::array<BusCondition, 2> bus_off{BusCondition::kErrorActive, BusCondition::kBusOff};
  const Case cases[] = {
      {"statusword fault", FaultKind::kDriveFault,
       [](Bench& b) { b.in.drives[3].statusword = 0x0208; }, 1},
      {"fault reaction", FaultKind::kDriveFault,
       [](Bench& b) { b.in.drives[3].statusword = 0x020F; }, 1},
      {"left operation enabled", FaultKind::kDriveNotEnabled,
       [](Bench& b) { b.in.drives[8].statusword = 0x0240; }, 1},
      {"emcy", FaultKind::kEmergency, [](Bench& b) { b.in.emcy = emcy; }, 1},
      {"heartbeat", FaultKind::kHeartbeatLost,
       [](Bench& b) { b.in.drives[0].heartbeat_lost = true; }, 1},
      {"bus off", FaultKind::kBusOff, [](Bench& b) { b.in.buses = bus_off; }, 1},
      {"drive timeout", FaultKind::kDriveTimeout,
       [](Bench& b) { b.in.drives[6].tpdo1_fresh = false; }, 3},  // default N = 2: miss 3
      {"q NaN", FaultKind::kJointNonFinite, [](Bench& b) { b.in.q(2) = kNaN; }, 1},
      {"qd inf", FaultKind::kJointNonFinite,
       [](Bench& b) { b.in.qd(2) = std::numeric_limits<double>::infinity(); }, 1},
  };
  for (const Case& c : cases) {
    Bench b;
    b.in.tau_cmd.setConstant(2.0);
    for (int i = 0; i < 10; ++i) b.Step();
    c.inject(b);
    EXPECT_EQ(b.StepsToLeaveRunning(10), c.cycles) << c.name;
    EXPECT_EQ(b.sup.state(), SupervisorState::kQuickStop) << c.name;
    EXPECT_EQ(b.sup.cause(), c.kind) << c.name;
    EXPECT_TRUE(b.AllDrives(DriveCommand::kQuickStop)) << c.name;
    EXPECT_EQ(b.out.tau, JointVector::Zero()) << c.name;
    EXPECT_TRUE(b.Logged(c.kind)) << c.name;
  }
}

TEST(SafetySupervisorTest, EmcyRecordCarriesNodeAndCode) {
  Bench b;
  const std::array<EmcyEvent, 2> emcy{EmcyEvent{3, 0x0000, 0}, EmcyEvent{7, 0x8130, 0x11}};
  b.in.emcy = emcy;
  b.Step();
  ASSERT_EQ(b.sup.log().size(), 1U);  // the error reset (code 0) is not a fault
  EXPECT_EQ(b.sup.log()[0].source, FaultSource::kNode);
  EXPECT_EQ(b.sup.log()[0].index, 7);
  EXPECT_EQ(b.sup.log()[0].value, 0x8130);
  EXPECT_EQ(b.sup.stats().emcy_ignored, 1U);
}

TEST(SafetySupervisorTest, ErrorPassiveIsLoggedWithoutStateChange) {
  Bench b;
  b.buses[0] = BusCondition::kErrorPassive;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(b.Step(), SupervisorState::kRunning);
  ASSERT_EQ(b.sup.log().size(), 1U);  // logged once, on entry
  EXPECT_EQ(b.sup.log()[0].kind, FaultKind::kBusErrorPassive);
}

TEST(SafetySupervisorTest, QuickStopBecomesDisabledAfterQuickStopCycles) {
  SafetyConfig c;
  c.quick_stop_cycles = 10;
  Bench b(c);
  b.Step();
  b.sup.RequestShutdown();
  EXPECT_EQ(b.Step(), SupervisorState::kQuickStop);
  EXPECT_EQ(b.sup.cause(), FaultKind::kShutdownRequest);
  for (int i = 1; i < 10; ++i) ASSERT_EQ(b.Step(), SupervisorState::kQuickStop) << i;
  EXPECT_EQ(b.Step(), SupervisorState::kDisabled);  // 10 cycles after entering quick stop
  EXPECT_TRUE(b.AllDrives(DriveCommand::kDisableVoltage));
  EXPECT_EQ(Controlword(b.out.drive_command[0]), 0x0000);
  EXPECT_EQ(Controlword(DriveCommand::kQuickStop), 0x0002);
  EXPECT_EQ(Controlword(DriveCommand::kEnable), 0x000F);
}

// --- motion limits ------------------------------------------------------------------------

TEST(SafetySupervisorTest, VelocityLimitHoldsThenEscalates) {
  SafetyConfig c;
  c.hold_velocity_cycles = 5;
  Bench b(c);
  b.Step();
  b.in.qd(4) = 5.5;  // > 5 rad/s
  EXPECT_EQ(b.StepsToLeaveRunning(1), 1);
  EXPECT_EQ(b.sup.state(), SupervisorState::kHold);
  EXPECT_EQ(b.sup.cause(), FaultKind::kVelocityLimit);
  // The entry cycle counts as the first fast cycle in hold; the 5th escalates.
  for (int i = 2; i < 5; ++i) ASSERT_EQ(b.Step(), SupervisorState::kHold) << i;
  EXPECT_EQ(b.Step(), SupervisorState::kQuickStop);
  EXPECT_EQ(b.sup.cause(), FaultKind::kHoldVelocity);
}

TEST(SafetySupervisorTest, HoldIsGravityPlusDampingWithForceFeedbackOff) {
  SafetyConfig c;
  c.torque_rate_limit_nm_per_s =
      1e4;  // the largest allowed: 125 N m per 80 Hz cycle  // rate limit out of the way here
  Bench b(c);
  b.in.tau_cmd.setConstant(7.0);  // force feedback the hold must drop
  b.in.tau_gravity = JointVector::LinSpaced(-2.0, 2.0);
  b.in.qd = JointVector::Constant(0.5);
  b.Step();
  b.in.sensors[0].wrench(1) = kNaN;
  b.Step();
  ASSERT_EQ(b.sup.state(), SupervisorState::kHold);
  for (int j = 0; j < kJoints; ++j) {
    const double want = b.in.tau_gravity(j) - c.hold_damping_nm_s_per_rad(j) * 0.5;
    EXPECT_DOUBLE_EQ(b.out.tau(j), want) << j;
  }
  EXPECT_TRUE(b.AllDrives(DriveCommand::kEnable));
}

TEST(SafetySupervisorTest, WallsPushBackBeforeTheLimit) {
  SafetyConfig c;
  c.torque_rate_limit_nm_per_s = 1e4;  // the largest allowed: 125 N m per 80 Hz cycle
  Bench b(c);
  // Walls at +-(1 - 0.1) = +-0.9 rad. SC1 0.05 rad into the upper wall, moving in at 0.2 rad/s;
  // SH1 0.05 into the lower wall moving out at 0.3 rad/s (damped too); EL1 inside: no wall.
  b.in.q(0) = 0.95;
  b.in.qd(0) = 0.2;
  b.in.q(2) = -0.95;
  b.in.qd(2) = 0.3;
  b.in.q(4) = 0.85;
  b.in.tau_cmd.setConstant(1.0);
  b.Step();
  ASSERT_EQ(b.sup.state(), SupervisorState::kRunning);
  // Default walls: SC1 100 N m/rad, 3 N m s/rad; SH1 30 N m/rad, 0.8 N m s/rad.
  EXPECT_NEAR(b.out.tau(0), 1.0 - 100.0 * 0.05 - 3.0 * 0.2, 1e-12);
  EXPECT_NEAR(b.out.tau(2), 1.0 + 30.0 * 0.05 - 0.8 * 0.3, 1e-12);
  EXPECT_EQ(b.out.tau(4), 1.0);
  EXPECT_LT(b.out.tau(0), 0.0);  // pushes back against the law
  EXPECT_GT(b.sup.stats().wall_active, 0U);
  // At the hard stop (the URDF limit) and up to position_limit_tolerance_rad (0.05) beyond it:
  // still running, the wall pushing.
  b.in.q(0) = 1.04;
  b.Step();
  EXPECT_EQ(b.sup.state(), SupervisorState::kRunning);
  // Further beyond the URDF limit: implausible (calibration, encoder) -> hold (walls stay on).
  b.in.q(0) = 1.06;
  b.Step();
  EXPECT_EQ(b.sup.state(), SupervisorState::kHold);
  EXPECT_EQ(b.sup.cause(), FaultKind::kPositionLimit);
  EXPECT_LT(b.out.tau(0), -100.0 * 0.1);
}

TEST(SafetySupervisorTest, WallStopsAJointBeforeTheHardStop) {
  // Closed loop on a rigid joint, I qdd = tau, integrated in 0.5 ms sub-steps; the command of
  // cycle k acts during cycle k+1 (the drives apply it at the next SYNC). SC2 (default wall
  // 100 N m/rad, 3 N m s/rad; I = 0.19 kg m^2, its effective inertia) starts at 0.85 rad,
  // 1.5 rad/s towards its upper limit (1 rad, wall at 0.9 rad) while the law pushes on with
  // 0.5 N m: it enters the wall at v = sqrt(1.5^2 + 2 x 2.6 x 0.05) = 1.58 rad/s. Energy
  // estimate without damper, delay and rate limit: 0.5 K x^2 = 0.5 I v^2 + 0.5 x, x = 0.074
  // rad; the one-cycle delay and the 2.5 N m per cycle rate limit let it go a little further
  // (0.079 rad in a separate simulation), still inside the 0.1 rad margin. Then it rests at the
  // equilibrium 0.9 + 0.5/100 = 0.905 rad. Without the wall it passes 1 rad. (With damping only
  // inward this loop bounced past the URDF limit within 6 s: the damper acts both ways.)
  for (const bool wall : {true, false}) {
    SafetyConfig c;
    if (!wall) c.wall_stiffness_nm_per_rad.setZero();
    if (!wall) c.wall_damping_nm_s_per_rad.setZero();
    Bench b(c);
    const int j = 1;
    const double inertia = 0.19;
    double q = 0.85, qd = 1.5, tau_applied = 0.0, q_max = q;
    b.in.tau_cmd.setZero();
    b.in.tau_cmd(j) = 0.5;
    for (int k = 0; k < 1600 && q < 1.0; ++k) {
      b.in.q(j) = q;
      b.in.qd(j) = qd;
      ASSERT_EQ(b.Step(), SupervisorState::kRunning) << k;
      for (int sub = 0; sub < 25; ++sub) {
        qd += tau_applied / inertia * 0.0005;
        q += qd * 0.0005;
        q_max = std::max(q_max, q);
      }
      tau_applied = b.out.tau(j);
    }
    if (wall) {
      EXPECT_LT(q_max, 0.9 + 0.085);
      EXPECT_GT(q_max, 0.9 + 0.05);
      EXPECT_NEAR(q, 0.905, 0.002);
    } else {
      EXPECT_GE(q_max, 1.0);
    }
  }
}

TEST(SafetySupervisorTest, RefusesGainsUnstableForTheInertia) {
  // WR3's effective inertia 0.0009 kg m^2 at 12.5 ms: D T / I >= 1 from D = 0.072 N m s/rad.
  SafetyLimits l = TestLimits();
  l.inertia = JointVector::Constant(0.0009);
  EXPECT_THROW(SafetySupervisor(SafetyConfig{}, l, kPeriod), SafetyConfigError);  // SC1 100
  l.inertia =
      (JointVector() << 0.27, 0.19, 0.061, 0.13, 0.0069, 0.012, 0.0036, 0.0031, 0.0009).finished();
  EXPECT_NO_THROW(SafetySupervisor(SafetyConfig{}, l, kPeriod));  // the defaults fit
  SafetyConfig c;
  c.hold_damping_nm_s_per_rad(8) = 0.1;  // the first defaults' value: D T / I = 1.4
  try {
    SafetySupervisor s(c, l, kPeriod);
    ADD_FAILURE();
  } catch (const SafetyConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("safety.hold_damping_nm_s_per_rad[8 WR3]"),
              std::string::npos)
        << e.what();
  }
  c = {};
  c.wall_stiffness_nm_per_rad(4) = 50.0;  // EL1: (D T + K T^2) / I = 1.28
  try {
    SafetySupervisor s(c, l, kPeriod);
    ADD_FAILURE();
  } catch (const SafetyConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("safety.wall_stiffness_nm_per_rad[4 EL1]"),
              std::string::npos)
        << e.what();
  }
}

TEST(SafetySupervisorTest, TorqueLimitAndRateLimitHold) {
  SafetyConfig c;
  c.torque_limit_nm = JointVector::Zero();
  c.torque_limit_nm(8) = 3.0;  // WR3 tighter than the limits' 20 N m
  Bench b(c);
  EXPECT_DOUBLE_EQ(b.sup.rate_step_nm(), 200.0 * kPeriod);  // 2.5 N m per cycle
  b.in.tau_cmd.setConstant(50.0);
  JointVector prev = JointVector::Zero();
  for (int i = 0; i < 20; ++i) {
    b.Step();
    for (int j = 0; j < kJoints; ++j) {
      EXPECT_LE(std::abs(b.out.tau(j) - prev(j)), 2.5 + 1e-12) << i << " " << j;
      EXPECT_LE(std::abs(b.out.tau(j)), j == 8 ? 3.0 : 20.0);
    }
    prev = b.out.tau;
  }
  EXPECT_DOUBLE_EQ(b.out.tau(0), 20.0);  // reached the limit after 8 cycles
  EXPECT_DOUBLE_EQ(b.out.tau(8), 3.0);
  // A step down is rate limited too.
  b.in.tau_cmd.setConstant(-50.0);
  b.Step();
  EXPECT_DOUBLE_EQ(b.out.tau(0), 17.5);
  EXPECT_GT(b.sup.stats().rate_limited, 0U);
  EXPECT_GT(b.sup.stats().torque_clamped, 0U);
}

// --- NaN, latching, reset, log ---------------------------------------------------------------

TEST(SafetySupervisorTest, NanNeverReachesTheOutput) {
  // Every input that can carry a NaN, alone and together.
  for (int which = 0; which < 6; ++which) {
    Bench b;
    b.in.tau_cmd.setConstant(1.0);
    b.Step();
    switch (which) {
      case 0: b.in.tau_cmd(3) = kNaN; break;
      case 1: b.in.tau_gravity(3) = kNaN; break;
      case 2: b.in.q(3) = kNaN; break;
      case 3: b.in.qd(3) = kNaN; break;
      case 4: b.in.sensors[0].wrench(2) = kNaN; break;
      default:
        b.in.tau_cmd.setConstant(kNaN);
        b.in.tau_gravity.setConstant(kNaN);
        b.in.q.setConstant(kNaN);
        b.in.qd.setConstant(kNaN);
    }
    for (int i = 0; i < 5; ++i) {
      b.Step();
      EXPECT_TRUE(b.out.tau.allFinite()) << which << " " << i;
    }
    if (which == 1) {
      // Gravity alone is not needed while running; with a sensor fault, hold would need it.
      EXPECT_EQ(b.sup.state(), SupervisorState::kRunning);
      b.in.sensors[1].fresh = false;
      for (int i = 0; i < 3; ++i) b.Step();
      EXPECT_EQ(b.sup.state(), SupervisorState::kQuickStop);
      EXPECT_EQ(b.sup.cause(), FaultKind::kGravityNonFinite);
      EXPECT_TRUE(b.out.tau.allFinite());
    } else if (which == 0 || which == 4) {
      EXPECT_EQ(b.sup.state(), SupervisorState::kHold) << which;
    } else {
      EXPECT_EQ(b.sup.state(), SupervisorState::kQuickStop) << which;
    }
  }
}

TEST(SafetySupervisorTest, StateLatchesUntilResetAndReTripsIfStillPresent) {
  Bench b;
  b.Step();
  b.in.sensors[0].fresh = false;
  for (int i = 0; i < 3; ++i) b.Step();
  ASSERT_EQ(b.sup.state(), SupervisorState::kHold);
  b.in.sensors[0].fresh = true;  // condition gone: still latched
  for (int i = 0; i < 10; ++i) EXPECT_EQ(b.Step(), SupervisorState::kHold);
  b.sup.Reset();
  EXPECT_EQ(b.Step(), SupervisorState::kRunning);
  // A drive fault still present at reset trips again and is logged again.
  b.in.drives[2].statusword = 0x0208;
  b.Step();
  ASSERT_EQ(b.sup.state(), SupervisorState::kQuickStop);
  const std::size_t logged = b.sup.log().size();
  b.sup.Reset();
  EXPECT_EQ(b.Step(), SupervisorState::kQuickStop);
  EXPECT_EQ(b.sup.log().size(), logged + 1);
}

TEST(SafetySupervisorTest, FaultLogRingOverwritesOldestAndCounts) {
  FaultRing<4> ring;
  for (int i = 0; i < 6; ++i) {
    FaultRecord r;
    r.cycle = static_cast<std::uint64_t>(i);
    ring.Push(r);
  }
  EXPECT_EQ(ring.size(), 4U);
  EXPECT_EQ(ring.overwritten(), 2U);
  EXPECT_EQ(ring.total(), 6U);
  EXPECT_EQ(ring[0].cycle, 2U);
  FaultRecord r;
  ASSERT_TRUE(ring.Pop(r));
  EXPECT_EQ(r.cycle, 2U);
  EXPECT_EQ(ring.size(), 3U);
}

TEST(SafetySupervisorTest, StepDoesNotAllocate) {
  Bench b;
  const std::array<EmcyEvent, 1> emcy{EmcyEvent{4, 0x2310, 0x03}};
  b.Step();
  const long before = exo::test::AllocationCount();
  for (int i = 0; i < 2000; ++i) {
    b.in.qd(1) = (i % 50 == 0) ? 9.0 : 0.1;
    b.in.q(0) = 0.95;
    b.in.sensors[2].fresh = (i % 3) != 0;
    b.in.emcy = (i % 100 == 0) ? std::span<const EmcyEvent>(emcy) : std::span<const EmcyEvent>();
    b.Step();
    if (i % 200 == 0) b.sup.Reset();
    FaultRecord r;
    while (b.sup.log().Pop(r)) {
    }
  }
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
}

TEST(SafetySupervisorTest, EveryEnumHasAName) {
  for (int k = 0; k < kFaultKinds; ++k) {
    EXPECT_NE(ToString(static_cast<FaultKind>(k)), "?") << k;
  }
  for (int s = 0; s <= static_cast<int>(SupervisorState::kDisabled); ++s) {
    EXPECT_NE(ToString(static_cast<SupervisorState>(s)), "?");
  }
  EXPECT_EQ(ToString(DriveCommand::kQuickStop), "quick stop");
  EXPECT_EQ(ToString(FaultSource::kSensor), "sensor");
  EXPECT_EQ(SafeState(FaultKind::kSensorStuck), SupervisorState::kHold);
  EXPECT_EQ(SafeState(FaultKind::kBusOff), SupervisorState::kQuickStop);
}

// --- configuration ---------------------------------------------------------------------------

TEST(SafetyConfigTest, BadValuesThrowNamingTheKey) {
  auto expect_key = [](SafetyConfig c, const std::string& key) {
    try {
      SafetySupervisor s(c, TestLimits(), kPeriod);
      ADD_FAILURE() << "no throw for " << key;
    } catch (const SafetyConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  SafetyConfig c;
  c.wall_margin_rad = 0.0;
  expect_key(c, "safety.wall_margin_rad");
  c = {};
  c.wall_margin_rad = 1.5;  // more than half the 2 rad range
  expect_key(c, "safety.wall_margin_rad");
  c = {};
  c.wall_stiffness_nm_per_rad(7) = -1.0;
  expect_key(c, "safety.wall_stiffness_nm_per_rad[7 WR2]");
  c = {};
  c.hold_damping_nm_s_per_rad(0) = kNaN;
  expect_key(c, "safety.hold_damping_nm_s_per_rad[0 SC1]");
  c = {};
  c.velocity_limit_rad_s = 0.0;
  expect_key(c, "safety.velocity_limit_rad_s");
  c = {};
  c.torque_rate_limit_nm_per_s = -1.0;
  expect_key(c, "safety.torque_rate_limit_nm_per_s");
  c = {};
  c.max_missed_cycles = -1;
  expect_key(c, "safety.max_missed_cycles");
  c = {};
  c.quick_stop_cycles = 0;
  expect_key(c, "safety.quick_stop_cycles");
  c = {};
  c.force_range_n = 0.0;
  expect_key(c, "safety.force_range_n");

  SafetyLimits l = TestLimits();
  l.lower(5) = 2.0;
  EXPECT_THROW(SafetySupervisor(SafetyConfig{}, l, kPeriod), SafetyConfigError);
  l = TestLimits();
  l.torque(3) = 0.0;
  try {
    SafetySupervisor s(SafetyConfig{}, l, kPeriod);
    ADD_FAILURE();
  } catch (const SafetyConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("limits.torque[3 SH2]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SafetySupervisor(SafetyConfig{}, TestLimits(), 0.0), SafetyConfigError);
}

TEST(SafetyConfigTest, LoadsSectionAndNamesFileAndKey) {
  const auto dir = ::exo::test::ScratchDir();
  std::filesystem::create_directories(dir);
  const auto file = dir / "controller.yaml";
  {
    std::ofstream out(file);
    out << "safety:\n  wall_margin_rad: 0.05\n  hold_damping_nm_s_per_rad: 0.5\n"
        << "  wall_stiffness_nm_per_rad: [1, 2, 3, 4, 5, 6, 7, 8, 9]\n"
        << "  max_missed_cycles: 4\n";
  }
  const SafetyConfig c = LoadSafetyConfig(file);
  EXPECT_EQ(c.wall_margin_rad, 0.05);
  EXPECT_EQ(c.hold_damping_nm_s_per_rad, JointVector::Constant(0.5));
  EXPECT_EQ(c.wall_stiffness_nm_per_rad(8), 9.0);
  EXPECT_EQ(c.max_missed_cycles, 4);
  EXPECT_EQ(c.quick_stop_cycles, SafetyConfig{}.quick_stop_cycles);

  auto expect_error = [&](const std::string& yaml, const std::string& needle) {
    {
      std::ofstream out(file);
      out << yaml;
    }
    try {
      (void)LoadSafetyConfig(file);
      ADD_FAILURE() << "no throw for " << yaml;
    } catch (const SafetyConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string()), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expect_error("safety:\n  wall_margin: 0.1\n", "safety.wall_margin: unknown key");
  expect_error("safety:\n  wall_damping_nm_s_per_rad: [1, 2]\n",
               "safety.wall_damping_nm_s_per_rad: expected a number or a list of 9");
  expect_error("safety:\n  stuck_cycles: often\n", "safety.stuck_cycles");
  expect_error("safety:\n  velocity_limit_rad_s: -3\n", "safety.velocity_limit_rad_s");
  expect_error("safety: [1\n", "not valid YAML");
  // Physical ranges, with the value's line (before 2026-12-24: no range, and no line for a
  // value checked after loading; wall_margin_rad 100 was only refused after the bus opened).
  expect_error("safety:\n  velocity_limit_rad_s: 5\n  wall_margin_rad: 100\n",
               ":3: safety.wall_margin_rad: 100: expected a value in [0.005, 0.5] rad");
  expect_error("safety:\n  torque_limit_nm: [1, 2, 3, 4, 500, 6, 7, 8, 9]\n",
               ":2: safety.torque_limit_nm[4 EL1]: 500: expected a value in [0, 200] N m");
  expect_error("safety:\n\n  max_missed_cycles: 1000\n",
               ":3: safety.max_missed_cycles: 1000: expected a number of cycles in [0, 20]");
  EXPECT_THROW((void)LoadSafetyConfig(dir / "missing.yaml"), SafetyConfigError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace exo::controller
