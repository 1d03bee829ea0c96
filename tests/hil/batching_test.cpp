// Batched CAN I/O off the wire: CanChannel's default SendBatch() / ReceiveBatch() (the loops
// every channel without a cheaper transport inherits), canopen::BatchingSink, the allocation-free
// candump line formatter and CandumpRecorder. The SocketCAN overrides (sendmmsg / recvmmsg) are
// tested on vcan in tests/vcan/socketcan_channel_test.cpp.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "scratch_dir.hpp"

namespace exo::hil {
namespace {

CanFrame Numbered(std::uint32_t i) {
  return CanFrame::Classic(
      0x100 + (i % 0x80), {static_cast<std::uint8_t>(i & 0xFF), static_cast<std::uint8_t>(i >> 8)});
}

TEST(CanChannelBatchTest, DefaultSendBatchIsFrameForFrameSend) {
  VirtualBus bus("vbus", 256);
  auto tx = bus.Open();
  auto rx = bus.Open();
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 100; ++i) frames.push_back(Numbered(i));
  CanFrame bad = Numbered(7);
  bad.len = 9;  // not Valid(): refused and counted as Send() would, the rest still go
  frames.insert(frames.begin() + 50, bad);
  std::vector<SendStatus> status(frames.size(), SendStatus::kError);
  EXPECT_EQ(tx->SendBatch(frames, status), 100U);
  EXPECT_EQ(status[50], SendStatus::kInvalidFrame);
  for (std::size_t i = 0; i < status.size(); ++i) {
    if (i != 50) {
      EXPECT_EQ(status[i], SendStatus::kOk) << i;
    }
  }
  EXPECT_EQ(tx->Stats().tx_frames, 100U);
  EXPECT_EQ(tx->Stats().tx_invalid, 1U);

  // ReceiveBatch takes them oldest first, at most out.size() a call; short = drained.
  std::vector<ReceivedFrame> out(64);
  std::vector<CanFrame> got;
  std::size_t n = 0;
  int calls = 0;
  do {
    n = rx->ReceiveBatch(out);
    ++calls;
    for (std::size_t i = 0; i < n; ++i) got.push_back(out[i].frame);
  } while (n == out.size());
  EXPECT_EQ(calls, 2);
  ASSERT_EQ(got.size(), 100U);
  for (std::uint32_t i = 0; i < 100; ++i) EXPECT_EQ(got[i], Numbered(i)) << i;
  EXPECT_EQ(rx->ReceiveBatch(out), 0U);
}

/// Records what it was told.
class RecordingListener final : public canopen::FlushListener {
 public:
  void OnFlushed(std::span<const CanFrame> frames,
                 std::span<const SendStatus> status) noexcept override {
    for (std::size_t i = 0; i < frames.size(); ++i) told.emplace_back(frames[i], status[i]);
  }
  std::vector<std::pair<CanFrame, SendStatus>> told;
};

TEST(BatchingSinkTest, HoldsFramesUntilFlushThenSendsThemInOrder) {
  VirtualBus bus("vbus", 512);
  auto tx = bus.Open();
  auto rx = bus.Open();
  RecordingListener listener;
  canopen::BatchingSink sink(*tx, &listener);
  for (std::uint32_t i = 0; i < 10; ++i) EXPECT_EQ(sink.Send(Numbered(i)), SendStatus::kOk);
  ReceivedFrame rf;
  EXPECT_FALSE(rx->Receive(rf)) << "nothing is on the bus before Flush()";
  EXPECT_EQ(sink.pending(), 10U);
  EXPECT_EQ(sink.Flush(), 0U);
  EXPECT_EQ(sink.pending(), 0U);
  for (std::uint32_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(rx->Receive(rf));
    EXPECT_EQ(rf.frame, Numbered(i));
  }
  ASSERT_EQ(listener.told.size(), 10U);
  EXPECT_EQ(sink.stats().sent, 10U);
  EXPECT_EQ(sink.stats().flushes, 1U);
  EXPECT_EQ(sink.Flush(), 0U);
  EXPECT_EQ(sink.stats().flushes, 1U) << "an empty flush makes no call";
}

TEST(BatchingSinkTest, AFullQueueFlushesItselfSoNothingIsLostOrReordered) {
  VirtualBus bus("vbus", 1024);
  auto tx = bus.Open();
  auto rx = bus.Open();
  canopen::BatchingSink sink(*tx);
  constexpr std::uint32_t kFrames = 3 * canopen::BatchingSink::kCapacity + 5;
  for (std::uint32_t i = 0; i < kFrames; ++i) sink.Send(Numbered(i));
  EXPECT_EQ(sink.stats().flushes, 3U);
  EXPECT_EQ(sink.pending(), 5U);
  sink.Flush();
  ReceivedFrame rf;
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(rx->Receive(rf)) << i;
    ASSERT_EQ(rf.frame, Numbered(i)) << i;
  }
  EXPECT_FALSE(rx->Receive(rf));
}

TEST(BatchingSinkTest, RefusalsAreCountedByTheChannelTheSinkAndTheListener) {
  VirtualBus bus("vbus", 64);
  auto tx = bus.Open();
  RecordingListener listener;
  canopen::BatchingSink sink(*tx, &listener);
  sink.Send(Numbered(1));
  sink.Send(Numbered(2));
  bus.ForceState(BusState::kBusOff);
  EXPECT_EQ(sink.Flush(), 2U);
  EXPECT_EQ(sink.stats().refused, 2U);
  EXPECT_EQ(sink.stats().sent, 0U);
  EXPECT_EQ(tx->Stats().tx_dropped_busoff, 2U);
  ASSERT_EQ(listener.told.size(), 2U);
  EXPECT_EQ(listener.told[0].second, SendStatus::kBusOff);
  EXPECT_EQ(listener.told[1].first, Numbered(2));
}

TEST(BatchingSinkTest, SendAndFlushDoNotAllocate) {
  VirtualBus bus("vbus", 4096);
  auto tx = bus.Open();
  canopen::BatchingSink sink(*tx);
  sink.Send(Numbered(0));
  sink.Flush();  // the bus's ring is allocated at open; warm everything once
  const long before = exo::test::AllocationCount();
  for (std::uint32_t i = 0; i < 1000; ++i) {
    sink.Send(Numbered(i));
    if (i % 24 == 23) sink.Flush();
  }
  sink.Flush();
  EXPECT_EQ(exo::test::AllocationCount(), before);
}

/// Random valid frames of every kind the formatter knows.
std::vector<CanFrame> RandomFrames(std::size_t n) {
  std::mt19937 rng(7);  // 32-bit draws: every % below fits the field it fills
  std::vector<CanFrame> out;
  for (std::size_t i = 0; i < n; ++i) {
    CanFrame f;
    const auto kind = static_cast<unsigned>(rng() % 5);
    f.extended = kind == 1;
    f.id = static_cast<std::uint32_t>(f.extended ? rng() & kCanEffMask : rng() & kCanSffMask);
    if (kind == 2) {
      f.remote = true;
      f.len = static_cast<std::uint8_t>(rng() % 9);
    } else if (kind == 3) {
      f.fd = true;
      f.fd_flags = static_cast<std::uint8_t>(rng() % 4);
      f.len = static_cast<std::uint8_t>(CanFdValidLength(rng() % 65));
    } else if (kind == 4) {
      f.error = true;
      f.id = static_cast<std::uint32_t>(rng() & 0x1FFU);
      f.len = 8;
    } else {
      f.len = static_cast<std::uint8_t>(rng() % 9);
    }
    if (!f.remote) {
      for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    }
    out.push_back(f);
  }
  return out;
}

TEST(CandumpFormatTest, FixedBufferLinesEqualTheStringFormatter) {
  const std::vector<CanFrame> frames = RandomFrames(2000);
  std::array<char, 256> buf{};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const CandumpRecord r{1436509052249713LL + static_cast<std::int64_t>(i) * 37, "vcan0",
                          frames[i]};
    const std::size_t n = FormatCandumpLine(r.stamp_us, r.iface, r.frame, buf);
    ASSERT_GT(n, 0U);
    const std::string line(buf.data(), n);
    ASSERT_EQ(line, FormatCandumpLine(r)) << i;
    // And it reads back as the same record.
    CandumpRecord back;
    ASSERT_EQ(ParseCandumpLine(line, back), "") << line;
    ASSERT_EQ(back, r) << line;
  }
  EXPECT_EQ(FormatCandumpLine(0, "vcan0", frames[0], std::span<char>(buf.data(), 10)), 0U)
      << "a buffer too short for the line gives 0";
  EXPECT_EQ(std::string(buf.data(), FormatCandumpLine(5, "can0", CanFrame::Classic(0x80, {}), buf)),
            "(0.000005) can0 080#");
}

TEST(CandumpRecorderTest, WritesTheLinesCandumpWouldAndReadsBack) {
  const std::filesystem::path path = exo::test::ScratchDir() / "bus.log";
  const std::vector<CanFrame> frames = RandomFrames(5000);
  {
    CandumpRecorder rec(path, 4096);  // small: many intermediate writes
    const long before = exo::test::AllocationCount();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      rec.Record(1'700'000'000'123'456'789LL + static_cast<std::int64_t>(i) * 1'000, "vcan1",
                 frames[i]);
    }
    EXPECT_EQ(exo::test::AllocationCount(), before) << "Record() allocated";
    EXPECT_TRUE(rec.Flush());
    EXPECT_EQ(rec.LinesRecorded(), frames.size());
    EXPECT_EQ(rec.LinesLost(), 0U);
  }
  const CandumpLog log = ReadCandumpLog(path);
  ASSERT_EQ(log.records.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(log.records[i].frame, frames[i]) << i;
    // ns truncated to us, as candump prints SO_TIMESTAMP.
    EXPECT_EQ(log.records[i].stamp_us, 1'700'000'000'123'456LL + static_cast<std::int64_t>(i));
    EXPECT_EQ(log.records[i].iface, "vcan1");
  }
}

TEST(CandumpRecorderTest, FailedWritesAreCountedNotHidden) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CandumpRecorder rec("/dev/full", 4096);
  for (int i = 0; i < 500; ++i) rec.Record(i, "vcan0", CanFrame::Classic(0x181, {1, 2, 3, 4}));
  EXPECT_FALSE(rec.Flush());
  EXPECT_EQ(rec.LinesRecorded(), 500U);
  EXPECT_EQ(rec.LinesLost(), 500U) << "every line went to a full device";
}

TEST(CandumpRecorderTest, AnUnwritablePathThrowsNamingIt) {
  try {
    CandumpRecorder rec("/nonexistent-dir/bus.log");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/bus.log"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace exo::hil
