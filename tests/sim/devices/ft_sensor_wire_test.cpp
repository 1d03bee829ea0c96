// The emulated F/T sensors end to end, judged from the frames on the wire and decoded by the
// host's decoder (exo::hil::rft::RobotousRft::Decode, not the simulator's encoder path):
//  - saturation: a true value beyond the range reads the range limit with the axis's overload
//    bit set in status byte 13 (docs/protocol.md section 9), as a real sensor at its range
//    reports; below the range no bit; the controller's hardware layer (ExoskeletonHardware)
//    gets the bit too;
//  - wiring: in a static pose with noise 0 and bias 0, the readings SimBus sends on UA's, FA's
//    and HA's response ids are each the analytic strap wrench of that cuff in that sensor's
//    frame, computed from exo::controller's kinematics (not Bullet's), so a strap on the wrong
//    sensor id or a swapped / sign-flipped axis fails.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "../../controller/runtime/runtime_bench.hpp"
#include "../sim_test_util.hpp"
#include "capture_sink.hpp"
#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/sim/devices/sim_bus.hpp"
#include "exo/sim/devices/sim_ft_sensor.hpp"

namespace exo::sim::devices {
namespace {

using hil::CanFrame;
using hil::rft::DecodeStatus;
using hil::rft::FtReading;
using test::CaptureSink;

constexpr double kForceQuantumN = 1.0 / 50.0;      // docs/protocol.md section 2: raw / 50
constexpr double kTorqueQuantumNm = 1.0 / 2000.0;  // raw / 2000

/// The host's reading of the last two frames `sink` got (response 1 then 2), decoded with a
/// decoder built from the protocol's ids, not the device's.
FtReading DecodeLastPair(const CaptureSink& sink, const hil::rft::RftParams& host_params) {
  const hil::rft::RobotousRft host(host_params);
  hil::rft::FtDecodeState ds;
  FtReading reading;
  const std::size_t n = sink.frames.size();
  EXPECT_GE(n, 2U);
  if (n < 2) return reading;
  EXPECT_EQ(host.Decode(sink.frames[n - 2], ds, reading), DecodeStatus::kPending);
  EXPECT_EQ(host.Decode(sink.frames[n - 1], ds, reading), DecodeStatus::kReading);
  return reading;
}

// ---- identity ---------------------------------------------------------------------------------

// The identity read is answered at once with the bus map's serial, on the ids the sensor
// answers on: with UA and FA swapped (sensor_swap), FA's sensor answers on UA's ids with FA's
// serial, which is how the controller's bring-up tells the swap.
TEST(SimFtSensorTest, IdentityReadAnswersTheSerialOnTheWireIds) {
  const hil::BusMap map = hil::DefaultBusMap();
  CaptureSink sink;
  SimFtSensor ua(map.sensors[0], FtSensorParams{}, sink);
  SimFtSensor fa(map.sensors[1], FtSensorParams{}, sink);
  const hil::rft::RobotousRft host_ua(map.sensors[0].rft);
  const auto identity = [&](const hil::CanFrame& first, const hil::CanFrame& second) {
    hil::rft::FtDecodeState ds;
    FtReading r;
    host_ua.Decode(first, ds, r);
    EXPECT_EQ(host_ua.Decode(second, ds, r), DecodeStatus::kIdentity);
    return std::string(ds.identity.data(), ds.identity_length);
  };
  ASSERT_TRUE(ua.HandleFrame(host_ua.IdentityCommand()));
  EXPECT_FALSE(fa.HandleFrame(host_ua.IdentityCommand())) << "not on FA's command id";
  ASSERT_EQ(sink.frames.size(), 2U);
  EXPECT_EQ(identity(sink.frames[0], sink.frames[1]), "EXOHIL-UA-0001");
  EXPECT_EQ(ua.stats().identity_reads, 1U);
  sink.frames.clear();
  ua.SetWireProfile(&fa.profile());
  fa.SetWireProfile(&ua.profile());
  EXPECT_FALSE(ua.HandleFrame(host_ua.IdentityCommand())) << "UA's sensor now listens on FA's";
  ASSERT_TRUE(fa.HandleFrame(host_ua.IdentityCommand()));
  ASSERT_EQ(sink.frames.size(), 2U);
  EXPECT_EQ(sink.frames[0].id, 0xF1U);
  EXPECT_EQ(identity(sink.frames[0], sink.frames[1]), "EXOHIL-FA-0002");
  // A silent sensor does not answer.
  sink.frames.clear();
  fa.SetFault(SensorFault::kSilent);
  EXPECT_TRUE(fa.HandleFrame(host_ua.IdentityCommand()));
  EXPECT_TRUE(sink.frames.empty());
}

// ---- saturation on the wire -----------------------------------------------------------------

// A true Fx of 80 N on the 50 N UA sensor: the model clips it to exactly 50 N, and the wire
// carries 50.00 N (raw 2500 = 0x09C4) with overload bit 0 in byte 13 (frame 2, byte 5); the
// host decodes mask 0x01. Before the fix the same frames went out with byte 13 = 0x00.
// Negative side and a torque axis likewise; below the range, and a true value that merely
// rounds to the limit (49.995 N -> 50.00 N, not clipped), no bit.
TEST(SimFtSensorTest, SaturationSetsTheOverloadFlagOnTheWire) {
  const hil::BusMap map = hil::DefaultBusMap();
  const hil::SensorEntry& ua = map.sensors[0];
  ASSERT_EQ(ua.name, "UA");
  ASSERT_DOUBLE_EQ(ua.rft.force_range_n, 50.0);
  ASSERT_DOUBLE_EQ(ua.rft.torque_range_nm, 5.0);
  const hil::rft::RftParams host{{0xF0, 0xF1, 0xF2}, 50.0, 5.0};  // docs/protocol.md section 1
  CaptureSink sink;
  SimFtSensor sensor(ua, FtSensorParams{}, sink);  // no noise, no bias
  ASSERT_TRUE(sensor.HandleFrame(hil::rft::RobotousRft(host).StartCommand()));

  double t = 0.0;
  const auto send = [&](const Wrench& w) {
    sensor.Update(t, w);
    t += 1e-3;  // the model's rate: one new sample per Update
    sensor.OnSync();
    return DecodeLastPair(sink, host);
  };

  FtReading r = send({80.0, 0, 0, 0, 0, 0});
  ASSERT_EQ(sink.frames.size(), 2U);
  EXPECT_EQ(hil::FormatCanFrame(sink.frames[0]), "0F1#0B09C40000000000");
  EXPECT_EQ(hil::FormatCanFrame(sink.frames[1]), "0F2#0000000000010000");
  EXPECT_EQ(r.overload_mask, 0x01);
  EXPECT_EQ(r.status[0], 0x01);  // byte 13: the range flags
  EXPECT_EQ(r.status[1], 0x00);  // byte 14: the value fitted int16
  EXPECT_DOUBLE_EQ(r.wrench[0], 50.0);
  EXPECT_EQ(sensor.stats().overloads, 1U);

  r = send({-80.0, 10.0, 0, 0, 0, 7.0});
  EXPECT_EQ(r.overload_mask, 0x21);  // Fx and Tz
  EXPECT_DOUBLE_EQ(r.wrench[0], -50.0);
  EXPECT_DOUBLE_EQ(r.wrench[1], 10.0);
  EXPECT_DOUBLE_EQ(r.wrench[5], 5.0);

  for (const Wrench& below :
       {Wrench{49.98, 0, 0, 0, 0, 0}, Wrench{49.995, -49.995, 0, 0, 0, 4.99975},
        Wrench{50.0, 0, -50.0, 5.0, 0, 0}, Wrench{30.0, -12.0, 3.0, 0.5, -0.2, 0.1}}) {
    r = send(below);
    EXPECT_EQ(r.overload_mask, 0x00) << below[0] << " " << below[1] << " " << below[5];
    EXPECT_EQ(sink.frames.back().data[5], 0x00);
  }
  // 49.995 N rounds to the limit without being clipped: the value alone cannot tell.
  r = send({49.995, 0, 0, 0, 0, 0});
  EXPECT_DOUBLE_EQ(r.wrench[0], 50.0);
  EXPECT_EQ(r.overload_mask, 0x00);
  EXPECT_EQ(sensor.stats().overloads, 2U);
}

// The bit reaches the controller: ExoskeletonHardware (the controller's hardware layer, its own
// RFT decoder) against the test bench's drives and FA / HA sensors, with UA replaced by the
// simulator's SimFtSensor on the same VirtualBus, answering every SYNC.
TEST(SimFtSensorTest, ControllerHardwareSeesTheOverloadFlag) {
  controller::testing::Bench bench;
  bench.Create(0, "UA");
  const hil::BusMap map = hil::LoadBusMap(std::string(EXO_SOURCE_DIR) + "/config/can/bus_map.yaml");
  const hil::SensorEntry& ua = map.sensors[0];
  ASSERT_EQ(ua.name, "UA");
  std::unique_ptr<hil::CanChannel> channel = bench.Factory()(map.buses[0], ua.name);
  hil::canopen::ChannelSink sink(*channel);
  SimFtSensor sensor(ua, FtSensorParams{}, sink);
  bench.each_tick = [&] {
    hil::ReceivedFrame rf;
    while (channel->Receive(rf)) {
      sensor.HandleFrame(rf.frame);
      if (rf.frame.id == 0x080 && !rf.frame.extended && !rf.frame.remote) sensor.OnSync();
    }
  };
  sensor.Update(0.0, {80.0, 1.0, -2.0, 0.1, 0.2, -0.3});
  ASSERT_TRUE(bench.hw().Activate(bench)) << bench.hw().FailureReason();
  ASSERT_TRUE(sensor.streaming());
  bench.Cycle();
  controller::HardwareState st = bench.Cycle();
  ASSERT_TRUE(st.sensors[0].fresh);
  EXPECT_EQ(st.sensors[0].overload_mask, 0x01);
  EXPECT_DOUBLE_EQ(st.sensors[0].wrench(0), 50.0);
  EXPECT_DOUBLE_EQ(st.sensors[0].wrench(1), 1.0);
  // Below the range again: the next sample clears the bit.
  sensor.Update(1.0, {40.0, 1.0, -2.0, 0.1, 0.2, -0.3});
  st = bench.Cycle();
  ASSERT_TRUE(st.sensors[0].fresh);
  EXPECT_EQ(st.sensors[0].overload_mask, 0x00);
  EXPECT_DOUBLE_EQ(st.sensors[0].wrench(0), 40.0);
}

// ---- the readings of a static pose ----------------------------------------------------------

using test::Fk;
using test::InBulletOrder;
using test::Model9;
using test::Vector9;

/// One sensor as docs/protocol.md section 1 lists it (not from the bus map), with its cuff.
struct SensorOnTheWire {
  const char* strap;  // the strap (cuff) it sits behind
  const char* frame;  // exoskeleton URDF frame of the sensor
  std::uint32_t cmd;  // command id
  std::uint32_t resp1;
  std::uint32_t resp2;
};
constexpr std::array<SensorOnTheWire, 3> kSensors = {{{"UA", "ft_ua", 0xF0, 0xF1, 0xF2},
                                                      {"FA", "ft_fa", 0xE6, 0xE7, 0xE8},
                                                      {"HA", "ft_ha", 0xEC, 0xED, 0xEE}}};

// A general static pose (both chains off the donning pose, zero velocities, no gravity), a
// different donning offset on each strap, noise 0, bias 0: SimBus's answer to the first SYNC
// (the sample of the initial state, before any physics step) on each sensor's response ids
// decodes to that strap's analytic wrench in that sensor's frame. Reference, from
// exo::controller's FK of both chains (no Bullet frame, as in StrapTest): A = T_seg(q_arm)
// T_seg(0)^-1 T_cuff(0) offset, C = T_cuff(q_exo), d = R_A^T (p_C - p_A), r = log(R_A^T R_C),
// F = -R_A K_t d, T = -R_A K_r r (damping x velocity = 0), then F_s = R_s^T F,
// T_s = R_s^T (T + (p_C - p_s) x F) with R_s, p_s = FK of the sensor frame.
//
// Tolerance per axis: half a quantum (0.01 N, 0.00025 N m) -- the wire's value is the true
// value rounded to the nearest quantum (noise and bias 0, within the range), so it is never
// further than q/2 from it -- plus the two kinematics' disagreement, 1e-7 relative to the
// wrench (StrapTest's bound: FK implementations agreeing to ~1e-15 m, times stiffnesses of
// 4500 N/m and levers of 0.3 m), i.e. about 1e-5 N: far below a quantum, so a wrong strap,
// sensor id, axis or sign (the test checks below that every such mix-up changes some axis by
// more than twice the tolerance) cannot pass.
TEST(SimBusSensorTest, StaticPoseReadingsOnTheWireAreTheAnalyticStrapWrenchPerSensor) {
  const auto arm = test::ArmUrdf(1);
  const Model9 exo_model = Model9::FromUrdf(*test::ExoUrdf(), "exoskeleton");
  const Model9 arm_model = Model9::FromUrdf(*arm, "arm");
  SceneParams p;
  p.world.gravity = btVector3(0, 0, 0);
  p.world.sub_step_s = 1e-3;
  ASSERT_EQ(p.straps.size(), 3U);
  for (StrapParams& s : p.straps) {
    if (s.name == "UA") {
      s.offset_position = btVector3(0.003, -0.002, 0.004);
      s.offset_rotation = btVector3(0.04, -0.03, 0.02);
    } else if (s.name == "FA") {
      s.offset_position = btVector3(-0.002, 0.005, 0.001);
      s.offset_rotation = btVector3(-0.02, 0.05, 0.01);
    } else {
      s.offset_position = btVector3(0.001, 0.002, -0.003);
      s.offset_rotation = btVector3(0.03, 0.01, -0.04);
    }
  }
  SimWorld world(*test::ExoUrdf(), arm.get(), p);
  Vector9 q_exo, q_arm;
  // A tenth of StrapTest's pose: the cuffs a few mm off their attachments, so that every axis
  // of every sensor stays inside the range (HA's Fz -35 N of 50 N is the largest).
  q_exo << 0.002, -0.001, 0.003, 0.002, -0.002, 0.004, 0.001, -0.002, 0.001;
  q_arm << 0.001, 0.001, 0.002, -0.003, 0.001, 0.003, -0.002, 0.001, 0.002;
  EXPECT_TRUE(
      world.SetExoState(InBulletOrder(world.exo(), exo_model, q_exo), std::array<double, 9>{}));
  EXPECT_TRUE(
      world.SetArmState(InBulletOrder(world.arm(), arm_model, q_arm), std::array<double, 9>{}));

  hil::VirtualBus vbus("vcan0");
  auto host = vbus.Open();
  std::vector<std::unique_ptr<hil::CanChannel>> channels;
  channels.push_back(vbus.Open());
  const std::string can_dir = std::string(EXO_SOURCE_DIR) + "/config/can";
  SimBusParams bp;
  bp.cycle_period_ns = 10'000'000;  // 10 sub-steps of 1 ms
  bp.sensor.noise_std = {};
  bp.sensor.bias = {};
  SimBus bus(hil::LoadBusMap(can_dir + "/bus_map.yaml"), can_dir, world, std::move(channels), bp);
  ASSERT_EQ(bus.num_sensors(), 3U);

  std::int64_t now = 0;
  bus.Start(now);
  for (const SensorOnTheWire& s : kSensors) {
    ASSERT_EQ(host->Send(CanFrame::Classic(s.cmd, {0x0B, 0, 0, 0, 0, 0, 0, 0})),
              hil::SendStatus::kOk);
  }
  bus.Service(now += 100'000);
  hil::ReceivedFrame rf;
  while (host->Receive(rf)) {
  }  // boot-ups
  ASSERT_EQ(host->Send(CanFrame::Classic(0x080, {})), hil::SendStatus::kOk);
  bus.Service(now += 100'000);
  ASSERT_EQ(bus.stats().cycles, 1U);
  std::vector<CanFrame> after_sync1;
  while (host->Receive(rf)) after_sync1.push_back(rf.frame);

  std::array<Eigen::Matrix<double, 6, 1>, 3> expected;
  for (std::size_t i = 0; i < kSensors.size(); ++i) {
    const SensorOnTheWire& sw = kSensors[i];
    const int strap = world.StrapIndex(sw.strap);
    ASSERT_GE(strap, 0) << sw.strap;
    const StrapParams& s = world.strap(strap).params();
    const test::StaticStrapWrench w =
        test::AnalyticStaticStrapWrench(s, exo_model, arm_model, q_exo, q_arm);
    const Eigen::Isometry3d& c = w.cuff;
    const Eigen::Vector3d& f = w.force;
    const Eigen::Vector3d& t = w.torque;
    const Eigen::Isometry3d sensor = Fk(exo_model, q_exo, sw.frame);
    expected[i].head<3>() = sensor.rotation().transpose() * f;
    expected[i].tail<3>() =
        sensor.rotation().transpose() * (t + (c.translation() - sensor.translation()).cross(f));
  }
  const auto tolerance = [&](std::size_t i, int axis) {
    const double f = expected[i].head<3>().norm();
    const double t = expected[i].tail<3>().norm();
    return axis < 3 ? 0.5 * kForceQuantumN + 1e-7 * f
                    : 0.5 * kTorqueQuantumNm + 1e-7 * (t + 0.3 * f);
  };

  // The test can fail: every wrong wiring moves some axis by more than twice the tolerance.
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      if (i == j) continue;
      double worst = 0.0;  // sensor i's id carrying strap j's wrench
      for (int a = 0; a < 6; ++a) {
        worst = std::max(worst, std::abs(expected[i](a) - expected[j](a)) / tolerance(i, a));
      }
      EXPECT_GT(worst, 2.0) << kSensors[i].strap << " vs " << kSensors[j].strap;
    }
    for (int a = 0; a < 6; ++a) {
      const int first = a < 3 ? 0 : 3;
      EXPECT_GT(std::abs(expected[i](a)), 2.0 * tolerance(i, a))  // a sign flip shows
          << kSensors[i].strap << " axis " << a;
      for (int b = first; b < first + 3; ++b) {
        if (b == a) continue;
        EXPECT_GT(std::abs(expected[i](a) - expected[i](b)), 2.0 * tolerance(i, a))
            << kSensors[i].strap << " axes " << a << ", " << b << " swapped";
        EXPECT_GT(std::abs(expected[i](a) + expected[i](b)), 2.0 * tolerance(i, a))
            << kSensors[i].strap << " axes " << a << ", " << b << " swapped with a sign";
      }
    }
  }

  for (std::size_t i = 0; i < kSensors.size(); ++i) {
    const SensorOnTheWire& sw = kSensors[i];
    const hil::rft::RobotousRft decoder(
        hil::rft::RftParams{{sw.cmd, sw.resp1, sw.resp2}, 50.0, 5.0});
    hil::rft::FtDecodeState ds;
    FtReading reading;
    int readings = 0;
    for (const CanFrame& f : after_sync1) {
      if (decoder.Decode(f, ds, reading) == DecodeStatus::kReading) ++readings;
    }
    ASSERT_EQ(readings, 1) << sw.strap << ": one reading per SYNC";
    EXPECT_EQ(ds.dropped_orphan + ds.dropped_unpaired + ds.dropped_malformed, 0U) << sw.strap;
    EXPECT_EQ(reading.overload_mask, 0) << sw.strap;
    std::printf(
        "%s (0x%03X/0x%03X): wire [%.2f %.2f %.2f | %.4f %.4f %.4f], analytic [%.4f "
        "%.4f %.4f | %.6f %.6f %.6f]\n",
        sw.strap, sw.resp1, sw.resp2, reading.wrench[0], reading.wrench[1], reading.wrench[2],
        reading.wrench[3], reading.wrench[4], reading.wrench[5], expected[i](0), expected[i](1),
        expected[i](2), expected[i](3), expected[i](4), expected[i](5));
    for (int a = 0; a < 6; ++a) {
      EXPECT_NEAR(reading.wrench[static_cast<std::size_t>(a)], expected[i](a), tolerance(i, a))
          << sw.strap << " axis " << a;
    }
    // The load is real: well above a quantum on the wire.
    EXPECT_GT(expected[i].head<3>().norm(), 5.0) << sw.strap;
    EXPECT_GT(expected[i].tail<3>().norm(), 0.1) << sw.strap;
  }
}

}  // namespace
}  // namespace exo::sim::devices
