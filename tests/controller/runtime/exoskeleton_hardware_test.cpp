// ExoskeletonHardware against nine emulated CiA 402 drives (config/devices/cst_drive.eds, the
// default bus map) and three emulated Robotous RFT sensors on an in-process VirtualBus, on a
// simulated clock: the bring-up and each way it must refuse, the scaling of read() and write()
// against the numbers of docs/protocol.md section 2, missing frames, and the safe state.
#include "exo/controller/runtime/exoskeleton_hardware.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "runtime_bench.hpp"

namespace exo::controller {
namespace {

using testing::Bench;
using testing::kMs;
using testing::kPi;
using testing::SourceDir;

TEST(ExoskeletonHardwareTest, ActivatesEveryDriveAndSensor) {
  Bench b;
  b.Create();
  ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_EQ(b.Drive(n).drive->state(), hil::cia402::State::kOperationEnabled) << int{n};
    EXPECT_EQ(b.Drive(n).drive->machine().ModeDisplay(), 10) << int{n};  // CST
  }
  for (std::size_t s = 0; s < 3; ++s) EXPECT_TRUE(b.Sensor(s).streaming) << s;
  EXPECT_TRUE(b.hw().Active());
}

TEST(ExoskeletonHardwareTest, ReadsJointAndSensorValuesInSiUnits) {
  Bench b;
  b.Create();
  ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
  // docs/protocol.md section 2: 16384 counts x gear 100 = 1 638 400 counts per joint turn.
  b.Drive(5).plant.position_counts = 409'600;                   // a quarter turn: pi/2 rad
  b.Drive(5).plant.velocity_counts_s = -163'840;                // -0.1 turn/s: -0.2 pi rad/s
  b.Sensor(0).wrench = {1.0, -2.5, 49.98, 0.5, -1.25, 4.9995};  // the golden RFT reading
  b.Cycle();  // the plant's values are sampled at the next SYNC
  const HardwareState st = b.Cycle();
  ASSERT_TRUE(st.complete);
  const DriveState& el1 = st.drives[4];
  EXPECT_EQ(el1.node, 5);
  EXPECT_TRUE(el1.tpdo1_fresh);
  EXPECT_TRUE(el1.tpdo2_fresh);
  // Both are exact in double: the counts are multiples of a 2^-k fraction of a turn.
  EXPECT_DOUBLE_EQ(el1.position_rad, kPi / 2);
  EXPECT_DOUBLE_EQ(el1.velocity_rad_s, -0.2 * kPi);
  EXPECT_EQ(el1.statusword & 0x6F, 0x27);  // Operation enabled
  EXPECT_FALSE(el1.heartbeat_lost);
  // RFT quantisation: 1/50 N and 1/2000 N m steps; these values are on the grid.
  const Wrench& w = st.sensors[0].wrench;
  EXPECT_NEAR(w(0), 1.0, 1e-12);
  EXPECT_NEAR(w(1), -2.5, 1e-12);
  EXPECT_NEAR(w(2), 49.98, 1e-12);
  EXPECT_NEAR(w(3), 0.5, 1e-12);
  EXPECT_NEAR(w(4), -1.25, 1e-12);
  EXPECT_NEAR(w(5), 4.9995, 1e-12);
  EXPECT_TRUE(st.sensors[0].fresh);
  EXPECT_EQ(st.sensors[0].overload_mask, 0);
}

TEST(ExoskeletonHardwareTest, WritesTorqueAsRoundedClampedPerMilleOfRatedTorqueAtTheMotor) {
  Bench b;
  b.Create();
  ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
  HardwareCommand cmd;
  cmd.controlword.fill(0x000F);
  // Joint N m per 1000 per mille = rated [N m] x gear 100: SC1 30, EL1 20, WR1 5.
  cmd.torque_nm(0) = -7.5;     // SC1: -250
  cmd.torque_nm(4) = 10.0;     // EL1: 500
  cmd.torque_nm(5) = 25.0;     // EL2: 1250 -> clamped to 0x6072 = 1000
  cmd.torque_nm(6) = 0.0123;   // WR1: 2.46 -> 2
  cmd.torque_nm(7) = -0.0138;  // WR2: -2.76 -> -3
  b.hw().Write(cmd);
  b.Cycle();  // the drives latch the RPDO at this SYNC
  EXPECT_EQ(b.Drive(1).plant.last.torque_per_mille, -250);
  EXPECT_EQ(b.Drive(5).plant.last.torque_per_mille, 500);
  EXPECT_EQ(b.Drive(6).plant.last.torque_per_mille, 1000);
  EXPECT_EQ(b.Drive(7).plant.last.torque_per_mille, 2);
  EXPECT_EQ(b.Drive(8).plant.last.torque_per_mille, -3);
  EXPECT_EQ(b.Drive(9).plant.last.torque_per_mille, 0);
  EXPECT_EQ(b.hw().Stats().clamped[5], 1U);
  EXPECT_EQ(b.hw().Stats().clamped[4], 0U);
  EXPECT_DOUBLE_EQ(b.hw().PerMille(4, 10.0), 500.0);

  // A non-finite torque goes out as 0 and is counted.
  cmd.torque_nm(4) = std::nan("");
  b.hw().Write(cmd);
  b.Cycle();
  EXPECT_EQ(b.Drive(5).plant.last.torque_per_mille, 0);
  EXPECT_EQ(b.hw().Stats().non_finite, 1U);
}

TEST(ExoskeletonHardwareTest, CountsMissingFramesAndGoesOn) {
  Bench b;
  b.Create();
  ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
  ASSERT_TRUE(b.Cycle().complete);
  b.Drive(3).silent = true;  // SH1 hears nothing: no SYNC, so no TPDO1/TPDO2
  const HardwareState s1 = b.Cycle();
  const HardwareState s2 = b.Cycle();
  EXPECT_FALSE(s1.complete);
  EXPECT_FALSE(s1.drives[2].tpdo1_fresh);
  EXPECT_FALSE(s1.drives[2].tpdo2_fresh);
  EXPECT_EQ(s1.drives[2].tpdo1_missed_in_row, 1U);
  EXPECT_EQ(s2.drives[2].tpdo1_missed_in_row, 2U);
  EXPECT_TRUE(s2.drives[3].tpdo1_fresh);  // the others go on
  EXPECT_TRUE(s2.sensors[1].fresh);
  b.Drive(3).silent = false;
  const HardwareState s3 = b.Cycle();
  EXPECT_TRUE(s3.complete);
  EXPECT_TRUE(s3.drives[2].tpdo1_fresh);
  EXPECT_EQ(s3.drives[2].tpdo1_missed_in_row, 0U);
  EXPECT_EQ(s3.drives[2].tpdo1_missed, 2U);
  EXPECT_EQ(s3.drives[2].tpdo2_missed, 2U);
  EXPECT_EQ(s3.drives[3].tpdo1_missed, 0U);
}

// Issue 13 (docs/safety.md SR-5): a drive that boots up during the cycles (it reset) is
// reported once in DriveState::new_boots; the bring-up's own boot-ups are not.
TEST(ExoskeletonHardwareTest, ReportsABootUpDuringTheCyclesOnce) {
  Bench b;
  b.Create();
  ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
  const HardwareState s0 = b.Cycle();
  for (const DriveState& d : s0.drives) EXPECT_EQ(d.new_boots, 0U) << int{d.node};
  // SH2 (node 4) resets: the NMT reset node a power cycle amounts to; boot-up 704#00.
  b.Drive(4).drive->HandleFrame(hil::CanFrame::Classic(0x000, {0x81, 0x04}), b.Now());
  const HardwareState s1 = b.Cycle();
  EXPECT_EQ(s1.drives[3].new_boots, 1U);
  EXPECT_FALSE(s1.drives[3].tpdo1_fresh);  // pre-operational: no PDOs any more
  EXPECT_EQ(s1.drives[2].new_boots, 0U);
  EXPECT_EQ(b.Cycle().drives[3].new_boots, 0U);  // reported once
}

TEST(ExoskeletonHardwareTest, RefusesWhenADriveDoesNotBoot) {
  Bench b;
  b.Create(/*absent_node=*/5);
  EXPECT_FALSE(b.hw().Activate(b));
  EXPECT_EQ(b.hw().FailedNode(), 5);
  EXPECT_NE(b.hw().FailureReason().find("node 5 (EL1): no boot-up"), std::string::npos)
      << b.hw().FailureReason();
  EXPECT_FALSE(b.AnyEnabled());
  EXPECT_FALSE(b.hw().Active());
}

TEST(ExoskeletonHardwareTest, RefusesADriveWithTheWrongDeviceType) {
  Bench b;
  b.Create();
  // A CiA 401 I/O module at node 7 (its firmware sets 0x1000 after every reset).
  b.each_tick = [&] { b.Drive(7).drive->od().Set<std::uint32_t>(0x1000, 0, 0x00020191); };
  EXPECT_FALSE(b.hw().Activate(b));
  EXPECT_EQ(b.hw().FailedNode(), 7);
  EXPECT_NE(b.hw().FailureReason().find("node 7 (WR1)"), std::string::npos)
      << b.hw().FailureReason();
  EXPECT_NE(b.hw().FailureReason().find("device type 0x00020191 is not a CiA 402 drive"),
            std::string::npos)
      << b.hw().FailureReason();
  EXPECT_FALSE(b.AnyEnabled());
}

TEST(ExoskeletonHardwareTest, RefusesADriveThatFaultsDuringEnableAndDisablesTheOthers) {
  Bench b;
  b.Create();
  bool injected = false;
  b.each_tick = [&] {
    if (!injected && b.Drive(4).drive->state() == hil::cia402::State::kSwitchedOn) {
      b.Drive(4).drive->Fault(0x2310);  // over-current on the way to Operation enabled
      injected = true;
    }
  };
  EXPECT_FALSE(b.hw().Activate(b));
  EXPECT_TRUE(injected);
  EXPECT_EQ(b.hw().FailedNode(), 4);
  EXPECT_NE(b.hw().FailureReason().find("node 4 (SH2)"), std::string::npos)
      << b.hw().FailureReason();
  EXPECT_NE(b.hw().FailureReason().find("in Fault"), std::string::npos) << b.hw().FailureReason();
  EXPECT_NE(b.hw().FailureReason().find("0x2310"), std::string::npos) << b.hw().FailureReason();
  // Drives that had already reached Operation enabled were disabled again.
  for (int i = 0; i < 20; ++i) b.Wait(b.hw(), kMs);
  EXPECT_FALSE(b.AnyEnabled());
}

// An EMCY during the bring-up is judged by Activate() itself, whichever way the start goes (the
// sensors streaming before the drives are enabled, as here, or after): a non-zero code refuses,
// a zero code (error reset) is consumed, and none is left for the first cycle's Read(), where
// the supervisor would trip on it.
TEST(ExoskeletonHardwareTest, RefusesAnEmcyDuringTheBringupAndLeavesNoneForTheFirstCycle) {
  {
    Bench b;
    b.Create();
    bool sent = false;
    b.each_tick = [&] {
      if (!sent && b.Drive(5).drive->state() == hil::cia402::State::kSwitchedOn) {
        b.Drive(5).drive->node().SignalError(0x4210, 0x09);  // temperature warning, no fault
        sent = true;
      }
    };
    EXPECT_FALSE(b.hw().Activate(b));
    EXPECT_TRUE(sent);
    EXPECT_EQ(b.hw().FailedNode(), 5);
    EXPECT_NE(b.hw().FailureReason().find("node 5 (EL1): EMCY 0x4210"), std::string::npos)
        << b.hw().FailureReason();
    for (int i = 0; i < 20; ++i) b.Wait(b.hw(), kMs);
    EXPECT_FALSE(b.AnyEnabled());
  }
  {
    Bench b;
    b.Create();
    bool sent = false;
    b.each_tick = [&] {
      if (!sent && b.Drive(5).drive->state() == hil::cia402::State::kSwitchedOn) {
        b.Drive(5).drive->node().SignalError(0x0000, 0x00);  // error reset
        sent = true;
      }
    };
    ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
    EXPECT_TRUE(sent);
    HardwareState st;
    b.hw().Read(st);
    EXPECT_EQ(st.drives[4].new_emcy, 0U) << "the bring-up's EMCY reached the first cycle";
    EXPECT_GE(st.drives[4].emcy_count, 1U);
  }
}

TEST(ExoskeletonHardwareTest, RefusesWhenASensorDoesNotAnswerAndDisablesTheDrives) {
  Bench b;
  b.Create(0, /*absent_sensor=*/"FA");
  EXPECT_FALSE(b.hw().Activate(b));
  EXPECT_EQ(b.hw().FailedNode(), 0);
  EXPECT_NE(b.hw().FailureReason().find("sensor FA (ids 0x0E6/0x0E7/0x0E8): no answer to the "
                                        "identity read (serial number) within 500 ms"),
            std::string::npos)
      << b.hw().FailureReason();
  for (int i = 0; i < 20; ++i) b.Wait(b.hw(), kMs);
  EXPECT_FALSE(b.AnyEnabled());
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_EQ(b.Drive(n).drive->state(), hil::cia402::State::kSwitchOnDisabled) << int{n};
  }
}

TEST(ExoskeletonHardwareTest, RefusesASensorThatSendsNoReading) {
  Bench b;
  b.Create();
  b.Sensor(1).send_readings = false;  // FA answers its identity read, then never streams
  EXPECT_FALSE(b.hw().Activate(b));
  EXPECT_NE(b.hw().FailureReason().find("sensor FA (command id 0x0E6"), std::string::npos)
      << b.hw().FailureReason();
  EXPECT_NE(b.hw().FailureReason().find("no reading within 20 cycles"), std::string::npos)
      << b.hw().FailureReason();
  for (int i = 0; i < 20; ++i) b.Wait(b.hw(), kMs);
  EXPECT_FALSE(b.AnyEnabled());
}

// A swapped cable: the sensor on UA's ids is FA's (its serial number), and FA's is UA's. The
// readings would be plausible forces in the wrong frames: refused before any drive moves.
TEST(ExoskeletonHardwareTest, RefusesSwappedSensorsByTheirSerialNumbers) {
  Bench b;
  b.Create();
  std::swap(b.Sensor(0).serial, b.Sensor(1).serial);
  EXPECT_FALSE(b.hw().Activate(b));
  EXPECT_EQ(b.hw().FailureReason(),
            "sensor UA (ids 0x0F0/0x0F1/0x0F2): answers with serial number 'EXOHIL-FA-0002' (the "
            "bus map's FA), the bus map expects 'EXOHIL-UA-0001': a swapped sensor cable or a "
            "sensor on the wrong ids");
  for (int i = 0; i < 20; ++i) b.Wait(b.hw(), kMs);
  EXPECT_FALSE(b.AnyEnabled());
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_NE(b.Drive(n).drive->state(), hil::cia402::State::kOperationEnabled) << int{n};
  }
  // Two ids answered with one serial (a bus map without serials cannot tell a swap, but a
  // duplicate it can).
  Bench d;
  d.Create();
  d.Sensor(2).serial = d.Sensor(0).serial;
  EXPECT_FALSE(d.hw().Activate(d));
  EXPECT_NE(d.hw().FailureReason().find("sensor HA (ids 0x0EC/0x0ED/0x0EE): answers with serial "
                                        "number 'EXOHIL-UA-0001' (the bus map's UA)"),
            std::string::npos)
      << d.hw().FailureReason();
}

TEST(ExoskeletonHardwareTest, DeactivateQuickStopsThenDisablesEveryDriveAndStopsTheSensors) {
  Bench b;
  b.Create();
  ASSERT_TRUE(b.hw().Activate(b)) << b.hw().FailureReason();
  HardwareCommand cmd;
  cmd.controlword.fill(0x000F);
  cmd.torque_nm.fill(1.0);
  b.hw().Write(cmd);
  b.Cycle();
  ASSERT_TRUE(b.AnyEnabled());
  const DeactivateResult r = b.hw().Deactivate(b);
  EXPECT_TRUE(r.confirmed) << r.detail;
  EXPECT_GT(r.cycles, 0);
  for (int i = 0; i < 5; ++i) b.Wait(b.hw(), kMs);
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_EQ(b.Drive(n).drive->state(), hil::cia402::State::kSwitchOnDisabled) << int{n};
    EXPECT_EQ(b.Drive(n).drive->node().State(), hil::canopen::NmtState::kPreOperational);
    EXPECT_EQ(b.Drive(n).drive->od().Get<std::uint16_t>(0x6040, 0), 0x0000);
    EXPECT_EQ(b.Drive(n).drive->od().Get<std::int16_t>(0x6071, 0), 0);
  }
  for (std::size_t s = 0; s < 3; ++s) EXPECT_FALSE(b.Sensor(s).streaming) << s;
  EXPECT_FALSE(b.hw().Active());
}

TEST(ExoskeletonHardwareTest, ConfigureNamesTheBusMapForAMissingJoint) {
  // The controller needs all nine joints: a map without WR3 is refused at configuration.
  const std::filesystem::path dir = ::testing::TempDir();
  const std::filesystem::path map = dir / "bus_map_no_wr3.yaml";
  {
    std::ifstream in(SourceDir() / "config/can/bus_map.yaml");
    std::ofstream out(map);
    std::string line;
    while (std::getline(in, line)) {
      if (line.find("joint: WR3") != std::string::npos) continue;
      const auto eds = line.find("../devices/cst_drive.eds");
      if (eds != std::string::npos) {
        line.replace(eds, 24, (SourceDir() / "config/devices/cst_drive.eds").string());
      }
      out << line << '\n';
    }
  }
  HardwareOptions o;
  o.bus_map = map;
  hil::VirtualBus bus("vcan0");
  ExoskeletonHardware hw(o, [&](const hil::BusEntry&, const std::string&) { return bus.Open(); });
  try {
    hw.Configure();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bus_map_no_wr3.yaml: drives: no drive for joint WR3"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace exo::controller
