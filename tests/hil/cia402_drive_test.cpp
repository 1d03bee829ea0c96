// A Cia402Drive built from config/devices/cst_drive.eds, driven over a VirtualBus the way a
// master drives it (SDO and RPDO controlwords, SYNC, NMT, heartbeat) through every CiA 402
// transition; the statusword is checked after each one from the wire (TPDO1 or SDO upload)
// against the values of canopen-facts.md.
#include <gtest/gtest.h>

#include <deque>

#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/nmt.hpp"
#include "exo/hil/canopen/sdo.hpp"
#include "exo/hil/cia402/drive.hpp"
#include "exo/hil/cia402/pdo_codec.hpp"
#include "exo/hil/virtual_bus.hpp"

namespace exo::hil::cia402 {
namespace {

using canopen::SdoAbortCode;

constexpr std::uint8_t kNode = 3;
constexpr std::uint8_t kMasterNode = 100;  // heartbeat producer id of the master
constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint16_t kSync = 0x0100;  // statusword bit 8 after the first SYNC

std::filesystem::path DriveEds() {
  return std::filesystem::path(EXO_SOURCE_DIR) / "config" / "devices" / "cst_drive.eds";
}

// A motor whose velocity the test sets; records the commands it was given.
class TestPlant final : public DrivePlant {
 public:
  void OnSync(const PlantCommand& c, PlantState& s) noexcept override {
    last = c;
    s.velocity_counts_s = velocity;
    s.position_counts += velocity / 100;
    s.torque_per_mille = c.torque_per_mille;
  }
  PlantCommand last;
  std::int32_t velocity = 0;
};

class Cia402DriveTest : public ::testing::Test {
 protected:
  Cia402DriveTest()
      : bus_("vbus0"),
        drive_ch_(bus_.Open()),
        master_ch_(bus_.Open()),
        drive_sink_(*drive_ch_),
        master_sink_(*master_ch_),
        drive_(DriveEds(), kNode, drive_sink_),
        sdo_(kNode, master_sink_) {
    drive_.SetPlant(&plant_);
  }

  // Moves frames to the drive and polls it; frames the drive sent land in seen_.
  void Pump() {
    ReceivedFrame rf;
    while (drive_ch_->Receive(rf)) drive_.HandleFrame(rf.frame, now_);
    drive_.Poll(now_);
    while (master_ch_->Receive(rf)) {
      seen_.push_back(rf.frame);
      sdo_.HandleFrame(rf.frame, now_);
    }
  }
  void Advance(std::int64_t ns) {
    for (std::int64_t t = 0; t < ns; t += kMs) {
      now_ += kMs;
      Pump();
    }
  }
  void Send(const CanFrame& f) {
    ASSERT_EQ(master_ch_->Send(f), SendStatus::kOk);
    Pump();
  }
  template <typename T>
  SdoAbortCode Write(std::uint16_t index, std::uint8_t sub, T value) {
    sdo_.Reset();
    EXPECT_TRUE(sdo_.StartDownloadValue<T>(index, sub, value, now_));
    canopen::RunSdoToCompletion(
        sdo_, [&](std::int64_t t) { now_ = t, Pump(); }, now_, kMs, 100);
    return sdo_.AbortCode();
  }
  std::uint16_t ReadStatusword() {
    sdo_.Reset();
    EXPECT_TRUE(sdo_.StartUpload(0x6041, 0, now_));
    canopen::RunSdoToCompletion(
        sdo_, [&](std::int64_t t) { now_ = t, Pump(); }, now_, kMs, 100);
    EXPECT_EQ(sdo_.State(), canopen::SdoClientState::kDone);
    return sdo_.Value<std::uint16_t>().value_or(0xDEAD);
  }
  // Sends SYNC and returns the statusword of the TPDO1 the drive answers with.
  std::uint16_t SyncStatusword() {
    seen_.clear();
    Send(CanFrame::Classic(0x080, {}));
    for (const CanFrame& f : seen_) {
      std::array<std::int64_t, kMaxPdoEntries> v{};
      const std::uint32_t map[] = {0x60410010, 0x60640020, 0x60770010};
      if (f.id == 0x180U + kNode && UnpackPdo(map, f, v)) {
        last_torque_ = static_cast<std::int16_t>(v[2]);
        return static_cast<std::uint16_t>(v[0]);
      }
    }
    ADD_FAILURE() << "no TPDO1 after SYNC";
    return 0xDEAD;
  }
  // RPDO1 (controlword, target torque), latched at the SYNC sent next; returns its TPDO1's
  // statusword.
  std::uint16_t Rpdo(std::uint16_t controlword, std::int16_t torque = 0) {
    const std::uint32_t map[] = {0x60400010, 0x60710010};
    const std::int64_t v[] = {controlword, torque};
    CanFrame f;
    EXPECT_TRUE(PackPdo(map, v, 0x200U + kNode, f));
    Send(f);
    return SyncStatusword();
  }
  bool SawEmcy(std::uint16_t code, std::uint8_t reg) const {
    for (const CanFrame& f : seen_) {
      if (f.id == 0x080U + kNode && f.len == 8 && GetLe<std::uint16_t>(f.Payload()) == code &&
          f.data[2] == reg) {
        return true;
      }
    }
    return false;
  }
  void BootOperational() {
    drive_.Start(now_);
    Pump();
    ASSERT_EQ(Write<std::int8_t>(0x6060, 0, mode::kCst), SdoAbortCode::kNone);
    Send(canopen::NmtFrame(canopen::NmtCommand::kStart, kNode));
    ASSERT_EQ(drive_.node().State(), canopen::NmtState::kOperational);
  }
  void WalkToEnabledByRpdo() {
    Rpdo(0x06);
    Rpdo(0x07);
    ASSERT_EQ(Rpdo(0x0F), 0x1237 | kSync);
  }

  VirtualBus bus_;
  std::unique_ptr<VirtualBus::Channel> drive_ch_;
  std::unique_ptr<VirtualBus::Channel> master_ch_;
  canopen::ChannelSink drive_sink_;
  canopen::ChannelSink master_sink_;
  TestPlant plant_;
  Cia402Drive drive_;
  canopen::SdoClient sdo_;
  std::int64_t now_ = 1'000 * kMs;
  std::vector<CanFrame> seen_;
  std::int16_t last_torque_ = 0;
};

TEST_F(Cia402DriveTest, PowerOnBootsToSwitchOnDisabled) {
  EXPECT_EQ(drive_.Statusword(), 0x0200) << "transition 0: Not ready to switch on";
  drive_.Start(now_);
  Pump();
  ASSERT_FALSE(seen_.empty());
  EXPECT_EQ(seen_.front(), CanFrame::Classic(0x703, {0x00})) << "boot-up";
  EXPECT_EQ(ReadStatusword(), 0x0240) << "transition 1";
}

// The holding brake's output (PlantCommand::holding_brake, docs/simulator.md "Holding brake"):
// engaged through the CiA 402 walk, released only in Operation enabled (and Quick stop active,
// where the motor brakes), engaged again once the drive is disabled.
TEST_F(Cia402DriveTest, HoldingBrakeIsReleasedOnlyWhileThePowerStageHoldsTheJoint) {
  BootOperational();
  SyncStatusword();
  EXPECT_TRUE(plant_.last.holding_brake) << "Switch on disabled";
  Rpdo(0x06);
  EXPECT_TRUE(plant_.last.holding_brake) << "Ready to switch on";
  Rpdo(0x07);
  EXPECT_TRUE(plant_.last.holding_brake) << "Switched on";
  ASSERT_EQ(Rpdo(0x0F), 0x1237 | kSync);
  EXPECT_FALSE(plant_.last.holding_brake) << "Operation enabled";
  plant_.velocity = 50000;
  SyncStatusword();
  EXPECT_EQ(Rpdo(0x02), 0x0217 | kSync);
  EXPECT_FALSE(plant_.last.holding_brake) << "Quick stop active: the motor brakes";
  plant_.velocity = 0;
  EXPECT_EQ(SyncStatusword(), 0x0240 | kSync) << "stop complete (0x605A = 2)";
  SyncStatusword();  // the plant's command of the first cycle in Switch on disabled
  EXPECT_TRUE(plant_.last.holding_brake) << "Switch on disabled";
}

TEST_F(Cia402DriveTest, EveryTransitionBySdoAndRpdo) {
  BootOperational();
  // 2, 3, 4 by SDO controlwords, statusword by SDO upload.
  ASSERT_EQ(Write<std::uint16_t>(0x6040, 0, 0x06), SdoAbortCode::kNone);
  EXPECT_EQ(ReadStatusword(), 0x0231) << "transition 2";
  Write<std::uint16_t>(0x6040, 0, 0x07);
  EXPECT_EQ(ReadStatusword(), 0x0233) << "transition 3";
  Write<std::uint16_t>(0x6040, 0, 0x0F);
  EXPECT_EQ(ReadStatusword(), 0x1237) << "transition 4";
  // From here by RPDO, statusword from TPDO1.
  EXPECT_EQ(Rpdo(0x07), 0x0233 | kSync) << "transition 5";
  EXPECT_EQ(Rpdo(0x06), 0x0231 | kSync) << "transition 6";
  EXPECT_EQ(Rpdo(0x00), 0x0240 | kSync) << "transition 7";
  Rpdo(0x06);
  Rpdo(0x07);
  EXPECT_EQ(Rpdo(0x02), 0x0240 | kSync) << "transition 10 (quick stop from Switched on)";
  WalkToEnabledByRpdo();
  EXPECT_EQ(Rpdo(0x06), 0x0231 | kSync) << "transition 8";
  EXPECT_EQ(Rpdo(0x0F), 0x1237 | kSync) << "transitions 3+4";
  EXPECT_EQ(Rpdo(0x00), 0x0240 | kSync) << "transition 9";

  WalkToEnabledByRpdo();
  plant_.velocity = 50000;  // moving: the quick stop brakes
  SyncStatusword();         // the drive samples the velocity
  EXPECT_EQ(Rpdo(0x02), 0x0217 | kSync) << "transition 11";
  EXPECT_EQ(plant_.last.function, DriveFunction::kBraking);
  EXPECT_EQ(plant_.last.torque_per_mille, 1000) << "the brake's bound: 0x6072 (EDS default)";
  EXPECT_EQ(SyncStatusword(), 0x0217 | kSync) << "still moving: stays in Quick stop active";
  plant_.velocity = 0;  // the plant reports standstill at the next SYNC
  EXPECT_EQ(SyncStatusword(), 0x0240 | kSync) << "transition 12 (stop complete, 0x605A = 2)";

  ASSERT_EQ(Write<std::int16_t>(0x605A, 0, 6), SdoAbortCode::kNone);
  WalkToEnabledByRpdo();
  // At standstill already: the stop is finished in the same cycle, bit 10 (target reached).
  EXPECT_EQ(Rpdo(0x02), 0x0617 | kSync);
  EXPECT_EQ(SyncStatusword(), 0x0617 | kSync) << "0x605A = 6 stays at standstill, holding";
  EXPECT_EQ(Rpdo(0x0F), 0x1237 | kSync) << "transition 16";
  Rpdo(0x02);
  EXPECT_EQ(Rpdo(0x00), 0x0240 | kSync) << "transition 12 (disable voltage)";
}

TEST_F(Cia402DriveTest, FaultSendsEmcyAndFaultResetClearsIt) {
  BootOperational();
  WalkToEnabledByRpdo();
  seen_.clear();
  drive_.Fault(0x2310);
  EXPECT_EQ(drive_.od().Get<std::uint16_t>(0x6041, 0), 0x020F | kSync)
      << "transition 13: Fault reaction active until the next cycle";
  EXPECT_EQ(drive_.LastCommand().function, DriveFunction::kFollowTarget);
  Pump();
  EXPECT_TRUE(SawEmcy(0x2310, 0x03)) << "EMCY: over-current, error register generic|current";
  EXPECT_EQ(ReadStatusword(), 0x0208 | kSync) << "transition 14";
  EXPECT_EQ(SyncStatusword(), 0x0208 | kSync);
  EXPECT_EQ(plant_.last.function, DriveFunction::kOff);
  EXPECT_EQ(plant_.last.torque_per_mille, 0);
  EXPECT_EQ(drive_.od().Get<std::uint16_t>(0x603F, 0), 0x2310);
  EXPECT_EQ(drive_.od().Get<std::uint8_t>(0x1001, 0), 0x03);

  EXPECT_EQ(Rpdo(0x0F), 0x0208 | kSync) << "commands other than fault reset are ignored";
  seen_.clear();
  EXPECT_EQ(Rpdo(0x80), 0x0240 | kSync) << "transition 15 (rising edge of bit 7)";
  EXPECT_TRUE(SawEmcy(0x0000, 0x00)) << "error-reset EMCY";
  EXPECT_EQ(drive_.od().Get<std::uint16_t>(0x603F, 0), 0U);
  EXPECT_EQ(drive_.od().Get<std::uint8_t>(0x1001, 0), 0U);
}

TEST_F(Cia402DriveTest, PersistentFaultRefusesResetUntilCleared) {
  BootOperational();
  drive_.Fault(0x4310, /*persistent=*/true);
  Pump();
  EXPECT_EQ(Rpdo(0x80), 0x0208 | kSync);
  Rpdo(0x00);
  drive_.ClearFaultCondition();
  EXPECT_EQ(Rpdo(0x80), 0x0240 | kSync);
}

TEST_F(Cia402DriveTest, TargetTorqueIsFollowedAndClippedToMaxTorque) {
  BootOperational();
  WalkToEnabledByRpdo();
  EXPECT_EQ(Rpdo(0x0F, 250), 0x1237 | kSync);
  EXPECT_EQ(last_torque_, 250);
  EXPECT_EQ(plant_.last.function, DriveFunction::kFollowTarget);
  ASSERT_EQ(Write<std::uint16_t>(0x6072, 0, 300), SdoAbortCode::kNone);
  EXPECT_EQ(Rpdo(0x0F, -900), 0x1237 | kSync | 0x0800) << "bit 11: internal limit";
  EXPECT_EQ(last_torque_, -300);
  EXPECT_EQ(Rpdo(0x07, 500), 0x0233 | kSync);
  EXPECT_EQ(plant_.last.torque_per_mille, 0) << "no torque outside Operation enabled";
}

TEST_F(Cia402DriveTest, ModesAreCheckedBySdo) {
  drive_.Start(now_);
  Pump();
  EXPECT_EQ(Write<std::int8_t>(0x6060, 0, 11), SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(Write<std::int8_t>(0x6060, 0, 9), SdoAbortCode::kValueRangeExceeded);
  ASSERT_EQ(Write<std::int8_t>(0x6060, 0, mode::kCsp), SdoAbortCode::kNone);
  EXPECT_EQ(drive_.od().Get<std::int8_t>(0x6061, 0), mode::kCsp);
  Write<std::uint16_t>(0x6040, 0, 0x06);
  Write<std::uint16_t>(0x6040, 0, 0x07);
  Write<std::uint16_t>(0x6040, 0, 0x0F);
  EXPECT_EQ(ReadStatusword(), 0x0233) << "CSP: enable operation refused";
  ASSERT_EQ(Write<std::int8_t>(0x6060, 0, mode::kCst), SdoAbortCode::kNone);
  Write<std::uint16_t>(0x6040, 0, 0x0F);
  EXPECT_EQ(ReadStatusword(), 0x1237);
  EXPECT_EQ(Write<std::int8_t>(0x6060, 0, mode::kCsp), SdoAbortCode::kWrongDeviceState);
  EXPECT_EQ(Write<std::int16_t>(0x605A, 0, 9), SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(Write<std::int16_t>(0x6007, 0, 4), SdoAbortCode::kValueRangeExceeded);
}

TEST_F(Cia402DriveTest, HeartbeatLossAppliesAbortConnectionOption) {
  BootOperational();
  ASSERT_EQ(Write<std::uint32_t>(0x1016, 1, (std::uint32_t{kMasterNode} << 16) | 50U),
            SdoAbortCode::kNone);
  Send(canopen::HeartbeatFrame(kMasterNode, canopen::NmtState::kOperational));
  WalkToEnabledByRpdo();
  seen_.clear();
  Advance(80 * kMs);  // no master heartbeat for 80 ms > 50 ms
  EXPECT_TRUE(SawEmcy(0x8130, 0x11)) << "heartbeat error EMCY";
  EXPECT_EQ(drive_.state(), State::kFault) << "0x6007 = 1 (EDS default): fault";
  EXPECT_EQ(drive_.machine().ErrorCode(), err::kHeartbeat);
}

TEST_F(Cia402DriveTest, HeartbeatLossWithOption3QuickStops) {
  BootOperational();
  ASSERT_EQ(Write<std::int16_t>(0x6007, 0, 3), SdoAbortCode::kNone);
  Write<std::uint32_t>(0x1016, 1, (std::uint32_t{kMasterNode} << 16) | 50U);
  Send(canopen::HeartbeatFrame(kMasterNode, canopen::NmtState::kOperational));
  WalkToEnabledByRpdo();
  plant_.velocity = 50000;
  SyncStatusword();   // moving at the last SYNC before the master falls silent
  Advance(80 * kMs);  // no SYNC either: the drive brakes on the last sampled velocity
  EXPECT_EQ(drive_.state(), State::kQuickStopActive);
  EXPECT_EQ(drive_.machine().Function(), DriveFunction::kBraking);
}

TEST_F(Cia402DriveTest, NmtStopWithOption2DisablesVoltage) {
  BootOperational();
  ASSERT_EQ(Write<std::int16_t>(0x6007, 0, 2), SdoAbortCode::kNone);
  WalkToEnabledByRpdo();
  Send(canopen::NmtFrame(canopen::NmtCommand::kStop, kNode));
  EXPECT_EQ(drive_.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(drive_.stats().connection_lost, 1U);
}

TEST_F(Cia402DriveTest, RpdoTimeoutFaultsTheDrive) {
  BootOperational();
  ASSERT_EQ(Write<std::uint16_t>(0x1400, 5, 20), SdoAbortCode::kNone);
  WalkToEnabledByRpdo();
  seen_.clear();
  Advance(30 * kMs);
  EXPECT_TRUE(SawEmcy(0x8250, 0x11));
  EXPECT_EQ(drive_.state(), State::kFault);
  EXPECT_EQ(drive_.stats().rpdo_timeouts, 1U);
}

// A master that keeps sending RPDOs and heartbeats but no SYNC: the synchronous RPDOs are
// never applied, so only the SYNC deadline 0x2010 stops the drive (0x6007 = 3: quick stop).
TEST_F(Cia402DriveTest, SyncTimeoutQuickStopsAndHolds) {
  BootOperational();
  ASSERT_EQ(Write<std::int16_t>(0x6007, 0, 3), SdoAbortCode::kNone);
  ASSERT_EQ(Write<std::int16_t>(0x605A, 0, 6), SdoAbortCode::kNone);
  ASSERT_EQ(Write<std::uint16_t>(0x2010, 0, 40), SdoAbortCode::kNone);
  WalkToEnabledByRpdo();
  plant_.velocity = 50000;
  SyncStatusword();  // moving at the last SYNC
  seen_.clear();
  const std::uint32_t map[] = {0x60400010, 0x60710010};
  const std::int64_t v[] = {0x0F, 100};
  CanFrame rpdo;
  ASSERT_TRUE(PackPdo(map, v, 0x200U + kNode, rpdo));
  for (int ms = 0; ms < 39; ++ms) {  // RPDOs every ms: the RPDO deadline is no help
    Send(rpdo);
    Advance(kMs);
  }
  EXPECT_EQ(drive_.state(), State::kOperationEnabled) << "the deadline is 40 ms, not less";
  EXPECT_FALSE(SawEmcy(0x8100, 0x11));
  Advance(3 * kMs);
  EXPECT_TRUE(SawEmcy(0x8100, 0x11)) << "EMCY communication - generic (SYNC timeout)";
  EXPECT_EQ(drive_.state(), State::kQuickStopActive);
  EXPECT_EQ(drive_.stats().sync_timeouts, 1U);
  // The drive's own cycle (the simulator runs it while SYNC is lost): it brakes, and with
  // 0x605A = 6 holds at standstill with bit 10 set instead of disabling.
  plant_.velocity = 0;
  drive_.RunWithoutSync(now_);
  EXPECT_EQ(drive_.state(), State::kQuickStopActive);
  EXPECT_EQ(drive_.machine().Function(), DriveFunction::kBraking);
  EXPECT_EQ(ReadStatusword() & 0x046F, 0x0407) << "Quick stop active, target reached";
  // Off (0, the EDS default): no SYNC for a second is no fault.
  ASSERT_EQ(Write<std::uint16_t>(0x2010, 0, 0), SdoAbortCode::kNone);
  Rpdo(0x00);
  WalkToEnabledByRpdo();
  Advance(1000 * kMs);
  EXPECT_EQ(drive_.state(), State::kOperationEnabled);
  EXPECT_EQ(drive_.stats().sync_timeouts, 1U);
}

TEST_F(Cia402DriveTest, ResetNodeRestartsTheStateMachine) {
  BootOperational();
  WalkToEnabledByRpdo();
  Send(canopen::NmtFrame(canopen::NmtCommand::kResetNode, kNode));
  EXPECT_EQ(drive_.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(drive_.od().Get<std::int8_t>(0x6060, 0), mode::kNoMode) << "power-on value again";
  EXPECT_EQ(ReadStatusword(), 0x0240);
}

// A plant that reports fixed values (and torque actual = demand when `mirror`).
class FixedPlant final : public DrivePlant {
 public:
  void OnSync(const PlantCommand& c, PlantState& s) noexcept override {
    s = state;
    if (mirror) s.torque_per_mille = c.torque_per_mille;
  }
  PlantState state;
  bool mirror = false;
};

TEST_F(Cia402DriveTest, DriveFramesMatchGolden) {
  const auto golden =
      ReadCandumpLog(std::filesystem::path(EXO_GOLDEN_DIR) / "cia402_drive_frames.log").records;
  ASSERT_EQ(golden.size(), 6U);
  FixedPlant fixed;
  fixed.state = {12345, -163840, -125};
  drive_.SetPlant(&fixed);
  drive_.Start(now_);
  Pump();
  EXPECT_EQ(seen_.at(0), golden[0].frame);
  ASSERT_EQ(Write<std::int8_t>(0x6060, 0, mode::kCst), SdoAbortCode::kNone);
  Send(canopen::NmtFrame(canopen::NmtCommand::kStart, kNode));
  WalkToEnabledByRpdo();
  seen_.clear();
  Send(CanFrame::Classic(0x080, {}));
  ASSERT_EQ(seen_.size(), 2U);
  EXPECT_EQ(seen_[0], golden[1].frame);
  EXPECT_EQ(seen_[1], golden[2].frame);
  seen_.clear();
  drive_.Fault(0x2310);
  Pump();
  ASSERT_FALSE(seen_.empty());
  EXPECT_EQ(seen_[0], golden[3].frame);
  fixed.state.torque_per_mille = 0;
  fixed.mirror = true;
  seen_.clear();
  Send(CanFrame::Classic(0x080, {}));
  ASSERT_FALSE(seen_.empty());
  EXPECT_EQ(seen_[0], golden[4].frame);
  Rpdo(0x00);
  seen_.clear();
  Rpdo(0x80);
  ASSERT_FALSE(seen_.empty());
  bool reset_seen = false;
  for (const CanFrame& f : seen_) reset_seen = reset_seen || f == golden[5].frame;
  EXPECT_TRUE(reset_seen);
  drive_.SetPlant(&plant_);
}

}  // namespace
}  // namespace exo::hil::cia402
