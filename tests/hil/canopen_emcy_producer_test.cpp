// EmcyProducer alone: the error register 0x1001, the error history 0x1003, 0x603F, the EMCY
// frames on 0x1014 with the inhibit time 0x1015 and the queue behind it (CiA 301 7.2.7).
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "canopen_test_util.hpp"
#include "exo/hil/canopen/emcy_producer.hpp"
#include "exo/hil/canopen/objects.hpp"

namespace exo::hil::canopen {
namespace {

using testing_util::CaptureSink;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint8_t kNode = 5;

/// 0x1001, a two-entry 0x1003, 0x1014 (default 0x85), 0x1015 = `inhibit_100us`, 0x603F.
ObjectDictionary EmcyOd(std::uint16_t inhibit_100us = 0) {
  ObjectDictionary od;
  od.Add(EntrySpec::Of<std::uint8_t>(idx::kErrorRegister, 0, "Error register", Access::kRo, 0));
  od.Add(EntrySpec::Of<std::uint8_t>(idx::kErrorHistory, 0, "Number of errors", Access::kRw, 0)
             .InObject(ObjectType::kArray, "Pre-defined error field"));
  for (std::uint8_t s = 1; s <= 2; ++s) {
    od.Add(
        EntrySpec::Of<std::uint32_t>(idx::kErrorHistory, s, "Standard error field", Access::kRo, 0)
            .InObject(ObjectType::kArray, "Pre-defined error field"));
  }
  od.Add(
      EntrySpec::Of<std::uint32_t>(idx::kCobIdEmcy, 0, "COB-ID EMCY", Access::kRw, 0x80U + kNode));
  od.Add(EntrySpec::Of<std::uint16_t>(idx::kEmcyInhibitTime, 0, "Inhibit time EMCY", Access::kRw,
                                      inhibit_100us));
  od.Add(EntrySpec::Of<std::uint16_t>(idx::kDeviceErrorCode, 0, "Error code", Access::kRo, 0));
  return od;
}

struct Producer {
  explicit Producer(std::uint16_t inhibit_100us = 0) : od(EmcyOd(inhibit_100us)) { emcy.Reload(); }
  ObjectDictionary od;
  CaptureSink sink;
  EmcyProducer emcy{od, kNode, sink};
};

TEST(EmcyProducerTest, SignalSetsRegisterErrorCodeHistoryAndSendsTheFrame) {
  Producer p;
  const std::array<std::uint8_t, 2> mfr{0xAA, 0xBB};
  EXPECT_EQ(p.emcy.Signal(0x2310, error_register::kCurrent, mfr, true, 0), SendStatus::kOk);
  EXPECT_EQ(p.sink.Text(), (std::vector<std::string>{"085#102303AABB000000"}));
  EXPECT_EQ(p.emcy.ErrorRegister(), 0x03U);
  EXPECT_EQ(p.od.Get<std::uint16_t>(idx::kDeviceErrorCode, 0), 0x2310U);
  EXPECT_EQ(p.od.Get<std::uint8_t>(idx::kErrorHistory, 0), 1U);
  EXPECT_EQ(p.od.Get<std::uint32_t>(idx::kErrorHistory, 1), 0x2310U);
  EXPECT_EQ(p.emcy.GetStats().sent, 1U);
}

TEST(EmcyProducerTest, HistoryKeepsTheNewestFirstAndItsCapacity) {
  Producer p;
  EXPECT_EQ(p.emcy.HistoryCapacity(), 2U);
  for (const int code : {0x1000, 0x2000, 0x3000}) {
    p.emcy.Signal(static_cast<std::uint16_t>(code), 0, {}, true, 0);
  }
  EXPECT_EQ(p.od.Get<std::uint8_t>(idx::kErrorHistory, 0), 2U);
  EXPECT_EQ(p.od.Get<std::uint32_t>(idx::kErrorHistory, 1), 0x3000U);
  EXPECT_EQ(p.od.Get<std::uint32_t>(idx::kErrorHistory, 2), 0x2000U);
  // Writing 0 to sub 0 clears the history (the SDO server stored the 0 before Written()).
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kErrorHistory, 0, 0), SdoAbortCode::kNone);
  p.od.Set<std::uint8_t>(idx::kErrorHistory, 0, 0);
  p.emcy.Written(idx::kErrorHistory, 0);
  EXPECT_EQ(p.od.Get<std::uint32_t>(idx::kErrorHistory, 1), 0U);
  EXPECT_EQ(p.od.Get<std::uint32_t>(idx::kErrorHistory, 2), 0U);
}

TEST(EmcyProducerTest, ClearSendsTheErrorResetOnlyWhenNoBitRemains) {
  Producer p;
  p.emcy.Signal(0x8130, error_register::kCommunication, {}, true, 0);
  p.emcy.Signal(0x2310, error_register::kCurrent, {}, true, 0);
  EXPECT_EQ(p.emcy.Clear(error_register::kCommunication, true, 0), SendStatus::kOk);
  EXPECT_EQ(p.emcy.ErrorRegister(), 0x03U);  // current and generic remain
  EXPECT_EQ(p.sink.frames.size(), 2U);
  p.emcy.Clear(error_register::kCurrent, true, 0);
  EXPECT_EQ(p.emcy.ErrorRegister(), 0U);
  EXPECT_EQ(p.od.Get<std::uint16_t>(idx::kDeviceErrorCode, 0), 0U);
  ASSERT_EQ(p.sink.frames.size(), 3U);
  EXPECT_EQ(FormatCanFrame(p.sink.frames[2]), "085#0000000000000000");
  p.emcy.Clear(error_register::kCurrent, true, 0);  // already clear: nothing sent
  EXPECT_EQ(p.sink.frames.size(), 3U);
}

TEST(EmcyProducerTest, InhibitTimeDelaysTheNextEmcyUntilPoll) {
  Producer p(100);  // 100 x 100 us = 10 ms
  p.emcy.Signal(0x1000, 0, {}, true, 0);
  p.emcy.Signal(0x2000, 0, {}, true, 1 * kMs);
  EXPECT_EQ(p.sink.frames.size(), 1U);
  EXPECT_EQ(p.emcy.Queued(), 1U);
  EXPECT_EQ(p.emcy.Poll(9 * kMs), SendStatus::kOk);
  EXPECT_EQ(p.sink.frames.size(), 1U);
  p.emcy.Poll(10 * kMs);
  ASSERT_EQ(p.sink.frames.size(), 2U);
  EXPECT_EQ(FormatCanFrame(p.sink.frames[1]), "085#0020010000000000");
  EXPECT_EQ(p.emcy.Queued(), 0U);
}

TEST(EmcyProducerTest, FullQueueDropsAndCounts) {
  Producer p(100);
  p.emcy.Signal(0x1000, 0, {}, true, 0);  // sent; the inhibit time runs
  for (std::size_t k = 0; k < EmcyProducer::kQueueCapacity; ++k) {
    EXPECT_EQ(p.emcy.Signal(0x1000, 0, {}, true, 0), SendStatus::kOk);
  }
  EXPECT_EQ(p.emcy.Signal(0x1000, 0, {}, true, 0), SendStatus::kBufferFull);
  EXPECT_EQ(p.emcy.GetStats().dropped, 1U);
  EXPECT_EQ(p.emcy.Queued(), EmcyProducer::kQueueCapacity);
}

TEST(EmcyProducerTest, NotAllowedOrDisabledIsDroppedButTheRegisterIsUpdated) {
  Producer p;
  EXPECT_EQ(p.emcy.Signal(0x1000, 0, {}, false, 0), SendStatus::kBufferFull);
  EXPECT_EQ(p.emcy.ErrorRegister(), error_register::kGeneric);
  p.od.Set<std::uint32_t>(idx::kCobIdEmcy, 0, kCobIdInvalid | 0x85U);
  p.emcy.Written(idx::kCobIdEmcy, 0);
  EXPECT_FALSE(p.emcy.Enabled());
  EXPECT_EQ(p.emcy.Signal(0x1000, 0, {}, true, 0), SendStatus::kBufferFull);
  EXPECT_TRUE(p.sink.frames.empty());
  EXPECT_EQ(p.emcy.GetStats().dropped, 2U);
}

TEST(EmcyProducerTest, StoppingCountsTheQueuedAsDroppedAndResetDoesNot) {
  Producer p(100);
  p.emcy.Signal(0x1000, 0, {}, true, 0);
  p.emcy.Signal(0x2000, 0, {}, true, 0);
  p.emcy.Signal(0x3000, 0, {}, true, 0);
  p.emcy.DropQueued();
  EXPECT_EQ(p.emcy.GetStats().dropped, 2U);
  p.emcy.Signal(0x4000, 0, {}, true, 1 * kMs);  // still inhibited: queued
  p.emcy.Reset();                               // discards it and restarts the inhibit time
  EXPECT_EQ(p.emcy.GetStats().dropped, 2U);
  p.emcy.Signal(0x5000, 0, {}, true, 2 * kMs);  // goes at once after a reset
  EXPECT_EQ(p.sink.frames.size(), 2U);
}

TEST(EmcyProducerTest, RefusesBadHistoryAndCobIdWrites) {
  Producer p;
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kErrorHistory, 0, 1), SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kCobIdEmcy, 0, 0x0FFU), SdoAbortCode::kNone);
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kCobIdEmcy, 0, 0x701U),  // heartbeat range: restricted
            SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kCobIdEmcy, 0, kCobIdInvalid | 0x701U),
            SdoAbortCode::kNone);  // restricted but invalid: allowed
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kCobIdEmcy, 0, kCobIdFrame29 | 0x85U),
            SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(p.emcy.ValidateWrite(idx::kCobIdEmcy, 0, 0x1000U | 0x85U),
            SdoAbortCode::kValueRangeExceeded);
}

TEST(EmcyProducerTest, ConstructorRequiresTheErrorRegisterAndTheTypes) {
  CaptureSink sink;
  ObjectDictionary empty;
  EXPECT_THROW(EmcyProducer(empty, kNode, sink), OdError);
  ObjectDictionary wrong;
  wrong.Add(EntrySpec::Of<std::uint8_t>(idx::kErrorRegister, 0, "Error register", Access::kRo, 0));
  wrong.Add(EntrySpec::Of<std::uint16_t>(idx::kCobIdEmcy, 0, "COB-ID EMCY", Access::kRw, 0x85));
  try {
    EmcyProducer emcy(wrong, kNode, sink);
    FAIL() << "no exception";
  } catch (const OdError& e) {
    EXPECT_NE(std::string(e.what()).find("0x1014:00 has data type UNSIGNED16; expected UNSIGNED32"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace exo::hil::canopen
