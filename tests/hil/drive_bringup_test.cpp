// DriveBringup against nine emulated drives built from config/devices/cst_drive.eds on a
// VirtualBus, with a simulated clock: the good case, and each way a bring-up must refuse.
#include "exo/hil/drive_bringup.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/bus_map_drive.hpp"
#include "exo/hil/virtual_bus.hpp"

namespace exo::hil {
namespace {

constexpr std::int64_t kMs = 1'000'000;
std::filesystem::path SourceDir() { return EXO_SOURCE_DIR; }

struct EmulatedDrive {
  EmulatedDrive(VirtualBus& bus, const DriveEntry& entry)
      : channel(bus.Open()),
        sink(*channel),
        drive(cia402::MakeBusMapDrive(entry, SourceDir() / "config/can", sink)) {}
  std::unique_ptr<VirtualBus::Channel> channel;
  canopen::ChannelSink sink;
  std::unique_ptr<cia402::Cia402Drive> drive;  // with the bus map's rated torque
};

class DriveBringupTest : public ::testing::Test {
 protected:
  DriveBringupTest()
      : bus_("vbus0"),
        master_channel_(bus_.Open()),
        master_sink_(*master_channel_),
        master_(master_sink_, MasterOptions()) {
    map_ = DefaultBusMap();
    for (auto& d : map_.drives) d.bus = "vbus0";
  }

  static canopen::MasterOptions MasterOptions() {
    canopen::MasterOptions o;
    o.node_id = 127;
    o.heartbeat_period_ns = 50 * kMs;
    return o;
  }

  // Creates the drives (all nine unless `absent` names one) and the bring-up.
  void Create(BringupOptions options = {}, std::uint8_t absent = 0) {
    options.master_node_id = 127;
    options.master_heartbeat_ms = 50;
    for (std::uint8_t n = 1; n <= 9; ++n) {
      if (n != absent) drives_.push_back(std::make_unique<EmulatedDrive>(bus_, *map_.FindDrive(n)));
    }
    bringup_ =
        std::make_unique<DriveBringup>(master_, map_, "vbus0", SourceDir() / "config/can", options);
    for (auto& d : drives_) d->drive->Start(now_);
  }

  // Runs the whole bench in 1 ms ticks until the bring-up ends or `limit_ms` passes.
  // `each_tick` may inject faults.
  BringupPhase Run(int limit_ms, const std::function<void()>& each_tick = {}) {
    for (int i = 0; i < limit_ms; ++i) {
      now_ += kMs;
      ReceivedFrame rf;
      for (auto& d : drives_) {
        while (d->channel->Receive(rf)) d->drive->HandleFrame(rf.frame, now_);
        d->drive->Poll(now_);
      }
      while (master_channel_->Receive(rf)) master_.HandleFrame(rf.frame, now_);
      master_.Poll(now_);
      if (each_tick) each_tick();
      const BringupPhase p = bringup_->Step(now_);
      if (bringup_->CycleDue(now_, /*lock_step=*/false)) {
        master_.SendRpdos();
        master_.SendSync(now_);
        bringup_->CycleSent(now_);
      }
      if (p == BringupPhase::kDone || p == BringupPhase::kFailed) return p;
    }
    return bringup_->Phase();
  }

  cia402::Cia402Drive& Drive(std::uint8_t node) {
    for (auto& d : drives_) {
      if (d->drive->node().NodeId() == node) return *d->drive;
    }
    throw std::out_of_range("no drive");
  }

  VirtualBus bus_;
  std::unique_ptr<VirtualBus::Channel> master_channel_;
  canopen::ChannelSink master_sink_;
  canopen::Master master_;
  BusMap map_;
  std::vector<std::unique_ptr<EmulatedDrive>> drives_;
  std::unique_ptr<DriveBringup> bringup_;
  std::int64_t now_ = 1'000 * kMs;
};

TEST_F(DriveBringupTest, BringsNineDrivesToOperationEnabledInCst) {
  Create();
  ASSERT_EQ(Run(5000), BringupPhase::kDone) << bringup_->FailureReason();
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_EQ(Drive(n).state(), cia402::State::kOperationEnabled) << "node " << int{n};
    EXPECT_EQ(Drive(n).machine().ModeDisplay(), 10) << "node " << int{n};
    EXPECT_EQ(Drive(n).od().Get<std::uint16_t>(0x1017, 0), 100);
    // 12.5 ms cycle = 125 x 10^-4 s.
    EXPECT_EQ(Drive(n).od().Get<std::uint8_t>(0x60C2, 1), 125);
    EXPECT_EQ(Drive(n).od().Get<std::int8_t>(0x60C2, 2), -4);
    EXPECT_EQ(Drive(n).od().Get<std::int16_t>(0x6007, 0), 3);
    EXPECT_EQ(Drive(n).od().Get<std::int16_t>(0x605A, 0), 6) << "brake and hold";
    // The SYNC deadline follows the RPDO1 deadline (bus map event_timer_ms: 50).
    EXPECT_EQ(Drive(n).od().Get<std::uint16_t>(0x1400, 5), 50);
    EXPECT_EQ(Drive(n).od().Get<std::uint16_t>(0x2010, 0), 50);
    EXPECT_EQ(Drive(n).node().State(), canopen::NmtState::kOperational);
  }
  ASSERT_EQ(bringup_->Drives().size(), 9U);
  EXPECT_EQ(bringup_->Drives()[4].joint, "EL1");
  EXPECT_EQ(bringup_->Drives()[4].device_type, 0x00020192U);
  EXPECT_FALSE(bringup_->Drives()[4].device_name.empty());
  EXPECT_EQ(bringup_->Drives()[4].statusword & 0x6F, 0x27);
}

TEST_F(DriveBringupTest, RefusesWhenADriveDoesNotBoot) {
  Create({}, /*absent=*/5);
  ASSERT_EQ(Run(10000), BringupPhase::kFailed);
  EXPECT_EQ(bringup_->FailedNode(), 5);
  EXPECT_NE(bringup_->FailureReason().find("node 5 (EL1): no boot-up (0x705#00)"),
            std::string::npos)
      << bringup_->FailureReason();
  // No other drive was started, let alone enabled.
  for (const int n : {1, 2, 3, 4, 6, 7, 8, 9}) {
    EXPECT_EQ(Drive(static_cast<std::uint8_t>(n)).node().State(),
              canopen::NmtState::kPreOperational)
        << n;
    EXPECT_NE(Drive(static_cast<std::uint8_t>(n)).state(), cia402::State::kOperationEnabled) << n;
  }
}

TEST_F(DriveBringupTest, RefusesADriveWithTheWrongDeviceType) {
  Create();
  // A CiA 401 I/O module answering at node 7 instead of a drive: the application sets its
  // device type (after every reset communication too, as its firmware would).
  const auto wrong = [this] { Drive(7).od().Set<std::uint32_t>(0x1000, 0, 0x00020191); };
  ASSERT_EQ(Run(10000, wrong), BringupPhase::kFailed);
  EXPECT_EQ(bringup_->FailedNode(), 7);
  EXPECT_NE(bringup_->FailureReason().find("device type 0x00020191 is not a CiA 402 drive"),
            std::string::npos)
      << bringup_->FailureReason();
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_NE(Drive(n).node().State(), canopen::NmtState::kOperational) << int{n};
  }
}

TEST_F(DriveBringupTest, RefusesADriveWhoseRatedTorqueDiffersFromTheBusMap) {
  Create();
  Drive(6).od().Set<std::uint32_t>(0x6076, 0, 250);
  Drive(6).od().StoreAsPowerOnValue(0x6076, 0);  // EL2's motor now says 250, the map 200
  ASSERT_EQ(Run(10000), BringupPhase::kFailed);
  EXPECT_EQ(bringup_->FailedNode(), 6);
  EXPECT_NE(bringup_->FailureReason().find("rated torque 0x6076 = 250 mN m, but the bus map says "
                                           "200 mN m"),
            std::string::npos)
      << bringup_->FailureReason();
}

TEST_F(DriveBringupTest, RefusesADriveThatFaultsDuringEnable) {
  Create();
  bool injected = false;
  const auto fault = [&] {
    if (!injected && Drive(4).state() == cia402::State::kSwitchedOn) {
      Drive(4).Fault(0x2310);  // continuous over-current
      injected = true;
    }
  };
  ASSERT_EQ(Run(10000, fault), BringupPhase::kFailed);
  EXPECT_TRUE(injected);
  EXPECT_EQ(bringup_->FailedNode(), 4);
  EXPECT_NE(bringup_->FailureReason().find("in Fault"), std::string::npos)
      << bringup_->FailureReason();
  EXPECT_NE(bringup_->FailureReason().find("last EMCY 0x2310"), std::string::npos)
      << bringup_->FailureReason();
  EXPECT_NE(bringup_->FailureReason().find("fault reset is not allowed"), std::string::npos);
  // The safe state is what the mirrors now hold for the next cycle.
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_EQ(bringup_->Image(n)->Get<std::uint16_t>(0x6040, 0), 0x0000);
  }
}

// A drive already in Fault when the bring-up starts is refused by the verify step's 0x6041
// upload, before any drive is started (NMT start): no drive leaves pre-operational.
TEST_F(DriveBringupTest, RefusesADriveInFaultBeforeStartingAny) {
  Create();
  bool injected = false;
  const auto fault = [&] {
    if (!injected && Drive(4).state() == cia402::State::kSwitchOnDisabled) {
      Drive(4).Fault(0x2310);
      injected = true;
    }
  };
  ASSERT_EQ(Run(10000, fault), BringupPhase::kFailed);
  EXPECT_EQ(bringup_->FailedNode(), 4);
  EXPECT_NE(bringup_->FailureReason().find("in Fault (statusword"), std::string::npos)
      << bringup_->FailureReason();
  for (std::uint8_t n = 1; n <= 9; ++n) {
    EXPECT_NE(Drive(n).node().State(), canopen::NmtState::kOperational) << "node " << int{n};
  }
}

TEST_F(DriveBringupTest, ResetsAFaultOnlyWhenConfiguredTo) {
  BringupOptions o;
  o.allow_fault_reset = true;
  Create(o);
  bool injected = false;
  const auto fault = [&] {
    if (!injected && Drive(4).state() == cia402::State::kSwitchedOn) {
      Drive(4).Fault(0x2310);
      injected = true;
    }
  };
  ASSERT_EQ(Run(10000, fault), BringupPhase::kDone) << bringup_->FailureReason();
  EXPECT_TRUE(injected);
  EXPECT_EQ(Drive(4).state(), cia402::State::kOperationEnabled);
}

TEST_F(DriveBringupTest, RefusesBadOptionsAtConstruction) {
  BringupOptions o;
  o.cycle_period_us = 0;
  EXPECT_THROW(DriveBringup(master_, map_, "vbus0", SourceDir() / "config/can", o),
               std::invalid_argument);
  EXPECT_THROW(DriveBringup(master_, map_, "can7", SourceDir() / "config/can", {}),
               std::invalid_argument);
  // The drives' consumer time of a 30 s master heartbeat (3 x 30000 ms) does not fit 0x1016's
  // 16 bits; it must not be cut to 24464 ms.
  BringupOptions slow;
  slow.master_node_id = 127;
  slow.master_heartbeat_ms = 30000;
  EXPECT_THROW(DriveBringup(master_, map_, "vbus0", SourceDir() / "config/can", slow),
               std::invalid_argument);
}

TEST_F(DriveBringupTest, RefusesAtConstructionAPdoTheEdsCannotMapAndLeavesTheMasterAlone) {
  // EL1's TPDO2 maps 0x60FF target velocity, which cst_drive.eds does not have: the drive would
  // refuse the remap halfway through the bring-up, so the bring-up refuses the map up front.
  map_.drives[4].pdos.tpdo[1] = PdoLayout{1, {0x60FF0020U}, std::nullopt};
  try {
    DriveBringup b(master_, map_, "vbus0", SourceDir() / "config/can", {});
    FAIL() << "a bring-up was built with an unmappable PDO";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("node 5 (EL1): tpdo2 mapping 0x60FF0020 cannot be mapped with"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("cst_drive.eds"), std::string::npos) << what;
    EXPECT_NE(what.find("0x06040041"), std::string::npos) << what;
  }
  // Nodes 1..4 come before EL1 in the map: none of them may be left in the master, which would
  // hold pointers to the destroyed images.
  for (std::uint8_t n = 1; n <= 9; ++n) EXPECT_FALSE(master_.Node(n).added) << int{n};
}

TEST_F(DriveBringupTest, RefusesAMapWithoutTheStatuswordInTpdo1) {
  map_.drives[0].pdos.tpdo[0] = PdoLayout{1, {0x60640020U}, std::nullopt};  // position only
  try {
    DriveBringup b(master_, map_, "vbus0", SourceDir() / "config/can", {});
    FAIL() << "a bring-up was built without a statusword in TPDO1";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("node 1 (SC1): the bus map must map the statusword"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace exo::hil
