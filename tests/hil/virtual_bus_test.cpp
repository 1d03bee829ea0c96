#include "exo/hil/virtual_bus.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <thread>

namespace exo::hil {
namespace {

TEST(VirtualBusTest, DeliversToEveryOtherChannelButNotTheSender) {
  VirtualBus bus("vbus0");
  auto a = bus.Open();
  auto b = bus.Open();
  auto c = bus.Open();
  ASSERT_EQ(a->Send(CanFrame::Classic(0x123, {1, 2, 3})), SendStatus::kOk);
  ReceivedFrame rf;
  ASSERT_TRUE(b->Receive(rf));
  EXPECT_EQ(rf.frame, CanFrame::Classic(0x123, {1, 2, 3}));
  ASSERT_TRUE(c->Receive(rf));
  EXPECT_FALSE(a->Receive(rf));
  EXPECT_EQ(a->Stats().tx_frames, 1U);
  EXPECT_EQ(b->Stats().rx_frames, 1U);
}

TEST(VirtualBusTest, FiltersPassOnlyMatchingIds) {
  VirtualBus bus("vbus0");
  auto tx = bus.Open();
  auto rx = bus.Open();
  const CanFilter only_0x581[] = {CanFilter::Exact(0x581)};
  rx->SetFilters(only_0x581);
  tx->Send(CanFrame::Classic(0x580, {0}));
  tx->Send(CanFrame::Classic(0x581, {1}));
  tx->Send(CanFrame::Remote(0x581));
  ReceivedFrame rf;
  ASSERT_TRUE(rx->Receive(rf));
  EXPECT_EQ(rf.frame.id, 0x581U);
  EXPECT_FALSE(rf.frame.remote);
  EXPECT_FALSE(rx->Receive(rf));
  EXPECT_EQ(rx->Stats().rx_filtered, 2U);
}

TEST(VirtualBusTest, FullQueueCountsDropsAndKeepsOldestFrames) {
  VirtualBus bus("vbus0", 2);
  auto tx = bus.Open();
  auto rx = bus.Open();
  for (std::uint8_t i = 0; i < 5; ++i) tx->Send(CanFrame::Classic(0x100, {i}));
  ReceivedFrame rf;
  ASSERT_TRUE(rx->Receive(rf));
  EXPECT_EQ(rf.frame.data[0], 0);
  ASSERT_TRUE(rx->Receive(rf));
  EXPECT_EQ(rf.frame.data[0], 1);
  EXPECT_FALSE(rx->Receive(rf));
  EXPECT_EQ(rx->Stats().rx_dropped, 3U);
}

TEST(VirtualBusTest, BusOffRefusesSendsAndErrorFramesReachReceivers) {
  VirtualBus bus("vbus0");
  auto a = bus.Open();
  auto b = bus.Open();
  CanFrame busoff;
  busoff.error = true;
  busoff.id = can_err::kBusOff;
  busoff.len = 8;
  bus.InjectError(busoff);
  EXPECT_EQ(a->State(), BusState::kBusOff);
  ReceivedFrame rf;
  ASSERT_TRUE(b->Receive(rf));
  EXPECT_TRUE(rf.frame.error);
  EXPECT_EQ(a->Send(CanFrame::Classic(0x80, {})), SendStatus::kBusOff);
  EXPECT_EQ(a->Stats().tx_dropped_busoff, 1U);
  CanFrame restarted = busoff;
  restarted.id = can_err::kRestarted;
  bus.InjectError(restarted);
  EXPECT_EQ(a->State(), BusState::kErrorActive);
  EXPECT_EQ(a->Send(CanFrame::Classic(0x80, {})), SendStatus::kOk);
}

TEST(VirtualBusTest, InvalidFramesAreRefusedAndCounted) {
  VirtualBus bus("vbus0");
  auto a = bus.Open();
  CanFrame bad = CanFrame::Classic(0x123, {});
  bad.len = 9;
  EXPECT_EQ(a->Send(bad), SendStatus::kInvalidFrame);
  CanFrame big_id;
  big_id.id = 0x800;  // 12 bits without the extended flag
  EXPECT_EQ(a->Send(big_id), SendStatus::kInvalidFrame);
  EXPECT_EQ(a->Stats().tx_invalid, 2U);
}

TEST(VirtualBusTest, WaitReturnsFalseOnTimeoutAndTrueWhenAFrameArrives) {
  VirtualBus bus("vbus0");
  auto a = bus.Open();
  auto b = bus.Open();
  EXPECT_FALSE(b->Wait(std::chrono::milliseconds(1)));
  a->Send(CanFrame::Classic(0x1, {}));
  EXPECT_TRUE(b->Wait(std::chrono::milliseconds(1)));
}

// The bus is used from two threads, as a slave emulated on a thread of its own uses it: the
// sender's frames reach the receiver blocked in Wait(), all of them, in order.
TEST(VirtualBusTest, ChannelsOnTwoThreadsPassEveryFrameInOrder) {
  VirtualBus bus("vbus0");
  auto tx = bus.Open();
  auto rx = bus.Open();
  constexpr std::uint32_t kFrames = 2'000;  // below the receive queue's 4096
  std::thread sender([&] {
    for (std::uint32_t i = 0; i < kFrames; ++i) {
      CanFrame f = CanFrame::Classic(0x100, {});
      f.len = 4;
      PutLe<std::uint32_t>(f.data, 0, i);
      EXPECT_EQ(tx->Send(f), SendStatus::kOk);
    }
  });
  std::uint32_t next = 0;
  bool in_order = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (in_order && next < kFrames && std::chrono::steady_clock::now() < deadline) {
    rx->Wait(std::chrono::milliseconds(10));
    ReceivedFrame rf;
    while (in_order && rx->Receive(rf)) {
      in_order = GetLe<std::uint32_t>(rf.frame.data) == next;
      if (in_order) ++next;
    }
  }
  sender.join();
  EXPECT_TRUE(in_order) << "frame " << next << " out of order";
  EXPECT_EQ(next, kFrames);
  EXPECT_EQ(rx->Stats().rx_frames, kFrames);
  EXPECT_EQ(rx->Stats().rx_dropped, 0U);
  EXPECT_EQ(tx->Stats().tx_frames, kFrames);
}

}  // namespace
}  // namespace exo::hil
