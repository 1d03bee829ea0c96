// SignalChain and SensorTare: tare bias and refusals, missing-sample policy, velocity sources,
// configuration errors naming the key, no allocation per cycle.
#include "exo/controller/signals/signal_chain.hpp"

#include <gtest/gtest.h>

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

Wrench W(double fx, double fy, double fz, double tx, double ty, double tz) {
  Wrench w;
  w << fx, fy, fz, tx, ty, tz;
  return w;
}

SignalSample AllFresh(const Wrench& ua, const Wrench& fa, const Wrench& ha) {
  SignalSample s;
  for (auto& j : s.joints) {
    j.position_fresh = true;
    j.velocity_fresh = true;
  }
  s.sensors[0] = {ua, 0, true};
  s.sensors[1] = {fa, 0, true};
  s.sensors[2] = {ha, 0, true};
  return s;
}

TEST(SensorTareTest, BiasIsMeanAndIsSubtracted) {
  SignalConfig c;
  c.tare_samples = 4;
  SensorTare t(c);
  // Readings alternate +-0.1 N around the bias (spread 0.2 N < 1 N allowed).
  const Wrench bias = W(1.0, -2.0, 3.0, 0.01, -0.02, 0.03);
  const Wrench d = W(0.1, 0.1, 0.1, 0.001, 0.001, 0.001);
  EXPECT_EQ(t.Add(bias + d, 0), TareStatus::kCollecting);
  EXPECT_EQ(t.Add(bias - d, 0), TareStatus::kCollecting);
  EXPECT_EQ(t.Add(bias + d, 0), TareStatus::kCollecting);
  EXPECT_EQ(t.Add(bias - d, 0), TareStatus::kDone);
  EXPECT_EQ(t.samples(), 4);
  for (int a = 0; a < 6; ++a) EXPECT_NEAR(t.bias()(a), bias(a), 1e-15);
  const Wrench tared = t.Apply(bias + W(5, 0, 0, 0, 0, 0.5));
  EXPECT_NEAR(tared(0), 5.0, 1e-12);
  EXPECT_NEAR(tared(5), 0.5, 1e-12);
  // Done: further readings change nothing.
  EXPECT_EQ(t.Add(W(40, 40, 40, 4, 4, 4), 0), TareStatus::kDone);
  EXPECT_NEAR(t.bias()(0), bias(0), 1e-15);
}

TEST(SensorTareTest, RefusesMovedSaturatedAndNonFinite) {
  SignalConfig c;
  c.tare_samples = 10;
  {
    SensorTare t(c);
    EXPECT_EQ(t.Add(W(0, 0, 0, 0, 0, 0), 0), TareStatus::kCollecting);
    EXPECT_EQ(t.Add(W(0, 1.5, 0, 0, 0, 0), 0), TareStatus::kMoved);  // Fy spread 1.5 N > 1 N
    EXPECT_EQ(t.Add(W(0, 0, 0, 0, 0, 0), 0), TareStatus::kMoved);    // latched
    t.Restart();
    EXPECT_EQ(t.status(), TareStatus::kCollecting);
    EXPECT_EQ(t.Add(W(0, 0, 0, 0, 0, 0), 0), TareStatus::kCollecting);
    EXPECT_EQ(t.Add(W(0, 0, 0, 0, 0, 0.2), 0), TareStatus::kMoved);  // Tz spread 0.2 > 0.1
  }
  {
    SensorTare t(c);
    EXPECT_EQ(t.Add(W(0, 0, 50.0, 0, 0, 0), 0), TareStatus::kSaturated);  // at the 50 N range
  }
  {
    SensorTare t(c);
    EXPECT_EQ(t.Add(W(0, 0, 0, 0, 0, 0), 0x10), TareStatus::kSaturated);  // overload flag Ty
  }
  {
    SensorTare t(c);
    EXPECT_EQ(t.Add(W(0, 0, 0, std::numeric_limits<double>::quiet_NaN(), 0, 0), 0),
              TareStatus::kNonFinite);
  }
}

TEST(SignalChainTest, TaresThenFiltersAndFillsControlInput) {
  SignalConfig c;
  c.tare_samples = 8;
  SignalChain chain(c, kPeriod);
  ControlInput in;
  const Wrench bias = W(0.5, 0.2, -1.0, 0.01, 0.0, 0.02);
  SignalSample s = AllFresh(bias, bias, bias);
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(chain.Update(s, in), SignalStatus::kTaring) << k;
    EXPECT_EQ(in.wrench[0].norm(), 0.0);
  }
  EXPECT_EQ(chain.Update(s, in), SignalStatus::kReady);
  EXPECT_EQ(chain.tare_status(), TareStatus::kDone);
  EXPECT_NEAR(in.wrench[1].norm(), 0.0, 1e-12);  // the bias itself reads zero
  // A constant 10 N on FA Fy: after the filter has settled (2nd-order Butterworth at 10 Hz,
  // time constant 1/(zeta wc) = 22.5 ms; 80 cycles = 1 s = 44 time constants), 10 N.
  s.sensors[1].wrench = bias + W(0, 10.0, 0, 0, 0, 0);
  for (int k = 0; k < 80; ++k) chain.Update(s, in);
  EXPECT_NEAR(in.wrench[1](1), 10.0, 1e-9);
  EXPECT_NEAR(in.wrench[0].norm(), 0.0, 1e-12);
  EXPECT_EQ(in.dt, kPeriod);
}

TEST(SignalChainTest, JointMotionDuringTareIsRefused) {
  SignalConfig c;
  c.tare_samples = 20;
  SignalChain chain(c, kPeriod);
  ControlInput in;
  SignalSample s = AllFresh(Wrench::Zero(), Wrench::Zero(), Wrench::Zero());
  for (int k = 0; k < 5; ++k) chain.Update(s, in);
  s.joints[4].position_rad = 0.05;  // EL1 moved 0.05 rad > 0.02 rad
  EXPECT_EQ(chain.Update(s, in), SignalStatus::kTareFailed);
  EXPECT_EQ(chain.tare_status(), TareStatus::kMoved);
  chain.RestartTare();
  EXPECT_EQ(chain.Update(s, in), SignalStatus::kTaring);
}

TEST(SignalChainTest, DifferentiatedVelocityOfRampAndHeldSample) {
  // q = 0.5 rad/s x t on every joint. No filters (cutoffs 0): qd = 0.5 exactly, qdd = 0.
  SignalConfig c;
  c.velocity_cutoff_hz = 0.0;
  c.acceleration_cutoff_hz = 0.0;
  c.tare_samples = 1;
  SignalChain chain(c, kPeriod);
  ControlInput in;
  SignalSample s = AllFresh(Wrench::Zero(), Wrench::Zero(), Wrench::Zero());
  for (int k = 0; k < 10; ++k) {
    for (auto& j : s.joints) j.position_rad = 0.5 * k * kPeriod;
    s.joints[2].position_fresh = (k != 6);  // SH1 misses one frame
    if (k == 7) s.joints[3].position_rad = std::numeric_limits<double>::quiet_NaN();
    chain.Update(s, in);
    if (k >= 2) {
      for (int j = 0; j < kJoints; ++j) EXPECT_NEAR(in.qd(j), 0.5, 1e-9) << k << " " << j;
    }
    if (k == 6) {
      EXPECT_EQ(in.q(2), 0.5 * 5 * kPeriod);  // held
    }
    if (k == 7) {
      EXPECT_EQ(in.q(3), 0.5 * 6 * kPeriod);  // non-finite: held
    }
    EXPECT_TRUE(in.q.allFinite());
  }
  EXPECT_EQ(chain.stats().position_held[2], 1U);
  EXPECT_EQ(chain.stats().position_held[3], 1U);
}

TEST(SignalChainTest, LateFirstPositionGivesNoVelocitySpike) {
  // WR1's first TPDO1 comes in the 4th cycle, at 1.2 rad: that is the joint's start, not a
  // jump of 1.2 rad in one cycle (which would read 96 rad/s at 80 Hz).
  SignalConfig c;
  c.velocity_cutoff_hz = 0.0;
  SignalChain chain(c, kPeriod);
  ControlInput in;
  SignalSample s = AllFresh(Wrench::Zero(), Wrench::Zero(), Wrench::Zero());
  s.joints[6].position_fresh = false;
  for (int k = 0; k < 3; ++k) chain.Update(s, in);
  s.joints[6].position_fresh = true;
  s.joints[6].position_rad = 1.2;
  EXPECT_EQ(chain.Update(s, in), SignalStatus::kTaring);  // no "moved" refusal either
  EXPECT_EQ(in.qd(6), 0.0);
  EXPECT_EQ(in.q(6), 1.2);
  s.joints[6].position_rad = 1.2 + 0.01;
  chain.Update(s, in);
  EXPECT_NEAR(in.qd(6), 0.01 / kPeriod, 1e-9);
}

TEST(SignalChainTest, DriveVelocitySourceUsesVelocityActual) {
  SignalConfig c;
  c.velocity_source = VelocitySource::kDrive;
  c.velocity_cutoff_hz = 0.0;
  SignalChain chain(c, kPeriod);
  ControlInput in;
  SignalSample s = AllFresh(Wrench::Zero(), Wrench::Zero(), Wrench::Zero());
  for (auto& j : s.joints) j.velocity_rad_s = 1.25;  // position constant: differentiation -> 0
  chain.Update(s, in);
  chain.Update(s, in);
  EXPECT_NEAR(in.qd(0), 1.25, 1e-12);
  s.joints[0].velocity_fresh = false;
  s.joints[0].velocity_rad_s = 99.0;
  chain.Update(s, in);
  EXPECT_NEAR(in.qd(0), 1.25, 1e-12);  // held
  EXPECT_EQ(chain.stats().velocity_held[0], 1U);
}

TEST(SignalChainTest, NonFiniteSensorSampleIsHeldNotFiltered) {
  SignalConfig c;
  c.tare_samples = 1;
  SignalChain chain(c, kPeriod);
  ControlInput in;
  SignalSample s = AllFresh(Wrench::Zero(), Wrench::Zero(), Wrench::Zero());
  chain.Update(s, in);
  s.sensors[2].wrench(3) = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 5; ++k) {
    chain.Update(s, in);
    EXPECT_TRUE(in.wrench[2].allFinite());
  }
  EXPECT_EQ(chain.stats().sensor_held[2], 5U);
}

TEST(SignalChainTest, UpdateDoesNotAllocate) {
  SignalChain chain(SignalConfig{}, kPeriod);
  ControlInput in;
  SignalSample s = AllFresh(W(1, 2, 3, 0.1, 0.2, 0.3), Wrench::Zero(), Wrench::Zero());
  chain.Update(s, in);
  const long before = exo::test::AllocationCount();
  for (int k = 0; k < 1000; ++k) {
    s.joints[0].position_rad = 0.001 * k;
    s.sensors[0].fresh = (k % 7) != 0;
    chain.Update(s, in);
  }
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
}

TEST(SignalConfigTest, BadValuesThrowNamingTheKey) {
  auto expect_key = [](SignalConfig c, const std::string& key) {
    try {
      ValidateSignalConfig(c, kPeriod);
      ADD_FAILURE() << "no throw for " << key;
    } catch (const SignalConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("signals." + key), std::string::npos) << e.what();
    }
  };
  SignalConfig c;
  c.ft_cutoff_hz = 40.0;  // = Nyquist at 80 Hz
  expect_key(c, "ft_cutoff_hz");
  c = {};
  c.velocity_cutoff_hz = -1.0;
  expect_key(c, "velocity_cutoff_hz");
  c = {};
  c.acceleration_cutoff_hz = std::numeric_limits<double>::quiet_NaN();
  expect_key(c, "acceleration_cutoff_hz");
  c = {};
  c.tare_samples = 0;
  expect_key(c, "tare_samples");
  c = {};
  c.tare_max_force_spread_n = 0.0;
  expect_key(c, "tare_max_force_spread_n");
  c = {};
  c.torque_range_nm = -5.0;
  expect_key(c, "torque_range_nm");
  EXPECT_THROW(SignalChain(SignalConfig{}, 0.0), SignalConfigError);
  EXPECT_NO_THROW(ValidateSignalConfig(SignalConfig{}, kPeriod));
}

TEST(SignalConfigTest, LoadsSectionAndNamesFileAndKey) {
  const auto dir = ::exo::test::ScratchDir();
  std::filesystem::create_directories(dir);
  const auto file = dir / "controller.yaml";
  {
    std::ofstream out(file);
    out << "signals:\n  ft_cutoff_hz: 5\n  velocity_source: drive\n  tare_samples: 12\n"
        << "other: 1\n";
  }
  const SignalConfig c = LoadSignalConfig(file);
  EXPECT_EQ(c.ft_cutoff_hz, 5.0);
  EXPECT_EQ(c.velocity_source, VelocitySource::kDrive);
  EXPECT_EQ(c.tare_samples, 12);
  EXPECT_EQ(c.velocity_cutoff_hz, SignalConfig{}.velocity_cutoff_hz);
  const SignalConfig d = LoadSignalConfig(file, "absent");
  EXPECT_EQ(d.ft_cutoff_hz, SignalConfig{}.ft_cutoff_hz);

  auto expect_error = [&](const std::string& yaml, const std::string& needle) {
    {
      std::ofstream out(file);
      out << yaml;
    }
    try {
      (void)LoadSignalConfig(file);
      ADD_FAILURE() << "no throw for " << yaml;
    } catch (const SignalConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string()), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expect_error("signals:\n  ft_cutof_hz: 5\n", "signals.ft_cutof_hz: unknown key");
  expect_error("signals:\n  velocity_source: encoder\n", "signals.velocity_source");
  expect_error("signals:\n  tare_samples: many\n", "signals.tare_samples");
  expect_error("signals:\n  ft_cutoff_hz: [1, 2]\n", "signals.ft_cutoff_hz");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace exo::controller
