// The real-time paths of SlaveNode, Master and SdoClient do not allocate: global operator new is
// replaced in exo_hil_tests by the shared counting one (tests/testing), and a full run of cycles,
// SDO transfers, EMCYs, NMT changes and malformed frames must leave the count at zero.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "allocation_counter.hpp"
#include "canopen_test_util.hpp"
#include "exo/hil/canopen/master.hpp"

namespace exo::hil::canopen {
namespace {

using testing_util::Frame;

constexpr std::int64_t kMs = 1'000'000;

// A sink with a fixed ring of frames: never allocates.
class RingSink final : public FrameSink {
 public:
  SendStatus Send(const CanFrame& f) noexcept override {
    if (count_ == ring_.size()) return SendStatus::kBufferFull;
    ring_[(head_ + count_) % ring_.size()] = f;
    ++count_;
    return SendStatus::kOk;
  }
  bool Take(CanFrame& f) noexcept {
    if (count_ == 0) return false;
    f = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --count_;
    return true;
  }

 private:
  std::array<CanFrame, 256> ring_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

TEST(CanopenRealtimeTest, CyclesSdoEmcyAndNmtDoNotAllocate) {
  ObjectDictionary od = testing_util::TestSlaveOd(3);
  ObjectDictionary image = testing_util::TestSlaveOd(3);
  RingSink to_master;
  RingSink to_slave;
  SlaveNode slave(od, 3, to_master);
  MasterOptions mo;
  mo.node_id = 0x7F;
  mo.heartbeat_period_ns = 10 * kMs;
  Master master(to_slave, mo);
  master.AddNode(3, MasterNodeConfig{30 * kMs, &image});
  PdoConfig rpdo;
  rpdo.cob_id = 0x203;
  rpdo.mapping = {0x60400010, 0x60710010};
  master.ConfigureRpdo(3, 1, rpdo);
  PdoConfig tpdo;
  tpdo.cob_id = 0x183;
  tpdo.mapping = {0x60410010, 0x60640020, 0x60770010};
  master.ConfigureTpdo(3, 1, tpdo);
  int hook_calls = 0;
  slave.SetSyncHook([&](std::uint8_t, std::int64_t) { ++hook_calls; });
  master.SetTpdoHook([&](std::uint8_t, unsigned, std::int64_t) { ++hook_calls; });
  std::int64_t now = 0;
  const auto pump = [&] {
    CanFrame f;
    for (int round = 0; round < 8; ++round) {
      bool any = false;
      while (to_slave.Take(f)) {
        any = true;
        slave.HandleFrame(f, now);
      }
      while (to_master.Take(f)) {
        any = true;
        master.HandleFrame(f, now);
      }
      if (!any) break;
    }
    slave.Poll(now);
    master.Poll(now);
  };
  const CanFrame short_rpdo = Frame("203#0F00");
  const CanFrame short_sdo = Frame("603#4000");
  const CanFrame bad_nmt = Frame("000#01");
  const CanFrame stray_hb = Frame("705#05");
  const std::array<std::uint8_t, 2> mfr{1, 2};

  const long before = exo::test::AllocationCount();
  slave.Start(now);
  pump();
  master.QueueSdoWrite(3, {0x1017, 0, 10, 2});
  master.QueueSdoWrite(3, {0x1016, 1, 0x007F0032, 4});
  for (int i = 0; i < 20; ++i) {
    now += kMs;
    pump();
  }
  master.SendNmt(NmtCommand::kStart, 0);
  for (int cycle = 0; cycle < 200; ++cycle) {
    now += kMs;
    image.Set<std::int16_t>(0x6071, 0, static_cast<std::int16_t>(cycle));
    master.SendRpdos();
    master.SendSync(now);
    if (cycle == 50) master.Sdo(3)->StartUpload(0x1008, 0, now);  // segmented
    if (cycle == 60) master.Sdo(3)->StartUpload(0x1000, 0, now);
    if (cycle == 70) slave.SignalError(0x2310, error_register::kCurrent, mfr);
    if (cycle == 80) slave.ClearError(error_register::kCurrent);
    if (cycle == 90) {
      slave.HandleFrame(short_rpdo, now);
      slave.HandleFrame(short_sdo, now);
      slave.HandleFrame(bad_nmt, now);
      master.HandleFrame(stray_hb, now);
    }
    if (cycle == 100) master.SendNmt(NmtCommand::kStop, 3);
    if (cycle == 110) master.SendNmt(NmtCommand::kStart, 3);
    if (cycle == 120) master.SendNmt(NmtCommand::kResetCommunication, 3);
    if (cycle == 130) master.SendNmt(NmtCommand::kStart, 3);
    pump();
  }
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
  // The run did what it claims (so a zero count means something).
  EXPECT_GT(master.Stats().tpdo_received, 100U);
  EXPECT_GT(hook_calls, 200);
  // 0x2310, its reset, 0x8210 for the short RPDO, and the reset at the next good RPDO.
  EXPECT_EQ(master.Node(3).emcy_count, 4U);
  EXPECT_EQ(slave.Stats().sdo_dropped, 1U);
  EXPECT_EQ(slave.Stats().nmt_dropped, 1U);
  EXPECT_EQ(master.Sdo(3)->State(), SdoClientState::kDone);
  EXPECT_EQ(master.Sdo(3)->Value<std::uint32_t>(), 0x00020192U);
  EXPECT_EQ(slave.State(), NmtState::kOperational);
  // The counter itself works: an allocation is seen.
  // (A vector, not a bare new/delete pair, which the compiler may elide.)
  const long before_probe = exo::test::AllocationCount();
  long probe_count = 0;
  {
    const std::vector<int> probe(3, 1);
    probe_count = exo::test::AllocationCount() - before_probe;
    EXPECT_EQ(probe.size(), 3U);
  }
  EXPECT_EQ(probe_count, 1);
}

}  // namespace
}  // namespace exo::hil::canopen
