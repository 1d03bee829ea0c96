// HeartbeatProducer alone: the boot-up frame, the periodic heartbeat of 0x1017 without drift,
// the restart of the period on state changes (CiA 301 7.2.8.3.2).
#include <gtest/gtest.h>

#include "canopen_test_util.hpp"
#include "exo/hil/canopen/heartbeat_producer.hpp"

namespace exo::hil::canopen {
namespace {

using testing_util::CaptureSink;

constexpr std::int64_t kMs = 1'000'000;

TEST(HeartbeatProducerTest, BootUpFrameCarriesStateZero) {
  CaptureSink sink;
  HeartbeatProducer hb(5, sink);
  EXPECT_EQ(hb.Send(NmtState::kInitialising, 0), SendStatus::kOk);
  EXPECT_EQ(sink.Text(), (std::vector<std::string>{"705#00"}));
  EXPECT_EQ(hb.Sent(), 1U);
}

TEST(HeartbeatProducerTest, SendsEveryPeriodWithoutDrift) {
  CaptureSink sink;
  HeartbeatProducer hb(5, sink);
  hb.SetPeriod(100 * kMs, 0);
  hb.Poll(NmtState::kPreOperational, 99 * kMs);
  EXPECT_TRUE(sink.frames.empty());
  hb.Poll(NmtState::kPreOperational, 100 * kMs + kMs / 2);  // half a millisecond late
  EXPECT_EQ(hb.NextDueNs(), 200 * kMs);                     // the period does not slip
  hb.Poll(NmtState::kOperational, 200 * kMs);
  EXPECT_EQ(sink.Text(), (std::vector<std::string>{"705#7F", "705#05"}));
  EXPECT_EQ(hb.NextDueNs(), 300 * kMs);
}

TEST(HeartbeatProducerTest, RestartsFromNowWhenAPeriodLate) {
  CaptureSink sink;
  HeartbeatProducer hb(5, sink);
  hb.SetPeriod(100 * kMs, 0);
  hb.Poll(NmtState::kPreOperational, 350 * kMs);  // 2.5 periods late: one frame, no burst
  hb.Poll(NmtState::kPreOperational, 400 * kMs);
  EXPECT_EQ(sink.frames.size(), 1U);
  EXPECT_EQ(hb.NextDueNs(), 450 * kMs);
}

TEST(HeartbeatProducerTest, StateChangeSendsAtOnceAndRestartsThePeriod) {
  CaptureSink sink;
  HeartbeatProducer hb(5, sink);
  hb.SetPeriod(100 * kMs, 0);
  hb.OnStateChange(NmtState::kOperational, 30 * kMs);
  EXPECT_EQ(sink.Text(), (std::vector<std::string>{"705#05"}));
  EXPECT_EQ(hb.NextDueNs(), 130 * kMs);
  hb.Poll(NmtState::kOperational, 100 * kMs);
  EXPECT_EQ(sink.frames.size(), 1U);
}

TEST(HeartbeatProducerTest, PeriodZeroSendsNothingButTheBootUp) {
  CaptureSink sink;
  HeartbeatProducer hb(5, sink);
  hb.SetPeriod(0, 0);
  hb.OnStateChange(NmtState::kOperational, 10 * kMs);
  hb.Poll(NmtState::kOperational, 10'000 * kMs);
  EXPECT_TRUE(sink.frames.empty());
  (void)hb.Send(NmtState::kInitialising, 20 * kMs);
  EXPECT_EQ(sink.Text(), (std::vector<std::string>{"705#00"}));
  EXPECT_EQ(hb.PeriodNs(), 0);
}

}  // namespace
}  // namespace exo::hil::canopen
