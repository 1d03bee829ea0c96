// PdoService alone, on a dictionary with one RPDO and one TPDO: RPDO reception (at once and
// latched until SYNC), wrong lengths told to the listener, TPDOs on SYNC, on RTR, on change, on
// the event timer and the inhibit time, and the write rules of the remap procedure.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "canopen_test_util.hpp"
#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/objects.hpp"
#include "exo/hil/canopen/pdo_service.hpp"

namespace exo::hil::canopen {
namespace {

using testing_util::CaptureSink;
using testing_util::Frame;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint16_t kCommand = 0x2000;      // u16 rw, mapped into RPDO1
constexpr std::uint16_t kMeasurement = 0x2001;  // u16 ro, mapped into TPDO1

struct PdoParameters {
  std::uint32_t rpdo_cob = 0x205;
  std::uint8_t rpdo_type = 255;
  std::uint32_t tpdo_cob = 0x185;
  std::uint8_t tpdo_type = 1;
  std::uint16_t tpdo_inhibit_100us = 0;
  std::uint16_t tpdo_event_ms = 0;
  std::uint8_t tpdo_sync_start = 0;
};

/// RPDO1 (0x1400/0x1600) maps kCommand, TPDO1 (0x1800/0x1A00) maps kMeasurement.
ObjectDictionary PdoOd(const PdoParameters& p) {
  ObjectDictionary od;
  od.Add(EntrySpec::Of<std::uint16_t>(kCommand, 0, "Command", Access::kRw, 0, true));
  od.Add(EntrySpec::Of<std::uint16_t>(kMeasurement, 0, "Measurement", Access::kRo, 0, true));
  const auto add = [&od](const char* object, EntrySpec spec) {
    od.Add(spec.InObject(ObjectType::kRecord, object));
  };
  const std::uint16_t rc = idx::kRpdoCommFirst;
  add("RPDO1", EntrySpec::Of<std::uint8_t>(rc, 0, "Highest sub", Access::kRo, 2));
  add("RPDO1", EntrySpec::Of<std::uint32_t>(rc, 1, "COB-ID", Access::kRw, p.rpdo_cob));
  add("RPDO1", EntrySpec::Of<std::uint8_t>(rc, 2, "Type", Access::kRw, p.rpdo_type));
  const std::uint16_t tc = idx::kTpdoCommFirst;
  add("TPDO1", EntrySpec::Of<std::uint8_t>(tc, 0, "Highest sub", Access::kRo, 6));
  add("TPDO1", EntrySpec::Of<std::uint32_t>(tc, 1, "COB-ID", Access::kRw, p.tpdo_cob));
  add("TPDO1", EntrySpec::Of<std::uint8_t>(tc, 2, "Type", Access::kRw, p.tpdo_type));
  add("TPDO1", EntrySpec::Of<std::uint16_t>(tc, 3, "Inhibit", Access::kRw, p.tpdo_inhibit_100us));
  add("TPDO1", EntrySpec::Of<std::uint16_t>(tc, 5, "Event timer", Access::kRw, p.tpdo_event_ms));
  add("TPDO1", EntrySpec::Of<std::uint8_t>(tc, 6, "SYNC start", Access::kRw, p.tpdo_sync_start));
  for (const auto& [map, word] :
       {std::pair{idx::kRpdoMapFirst, MappingWord(kCommand, 0, 16)},
        std::pair{idx::kTpdoMapFirst, MappingWord(kMeasurement, 0, 16)}}) {
    add("Mapping", EntrySpec::Of<std::uint8_t>(map, 0, "Count", Access::kRw, 1));
    for (std::uint8_t s = 1; s <= kMaxPdoEntries; ++s) {
      add("Mapping",
          EntrySpec::Of<std::uint32_t>(map, s, "Entry", Access::kRw, s == 1 ? word : 0U));
    }
  }
  return od;
}

class RecordingListener final : public PdoErrorListener {
 public:
  void OnRpdoLengthError(std::uint16_t emcy_code,
                         std::span<const std::uint8_t> manufacturer) noexcept override {
    codes.push_back(emcy_code);
    last_manufacturer.assign(manufacturer.begin(), manufacturer.end());
  }
  void OnRpdoLengthErrorEnded() noexcept override { ++ended; }
  std::vector<std::uint16_t> codes;
  std::vector<std::uint8_t> last_manufacturer;
  int ended = 0;
};

struct Service {
  explicit Service(const PdoParameters& p = {}) : od(PdoOd(p)) { pdo.Reload(0); }
  ObjectDictionary od;
  CaptureSink sink;
  RecordingListener listener;
  PdoService pdo{od, sink, &listener};
};

TEST(PdoServiceTest, FindsThePdosOfTheDictionary) {
  Service s;
  EXPECT_EQ(s.pdo.RpdoCount(), 1U);
  EXPECT_EQ(s.pdo.TpdoCount(), 1U);
}

TEST(PdoServiceTest, EventRpdoIsWrittenAtOnceOnlyInOperational) {
  Service s;
  s.pdo.HandleFrame(Frame("205#3412"), 0);
  EXPECT_EQ(s.od.Get<std::uint16_t>(kCommand, 0), 0U);
  EXPECT_EQ(s.pdo.GetStats().rpdo_dropped_state, 1U);
  s.pdo.SetOperational(true, 0);
  s.pdo.HandleFrame(Frame("205#3412"), 0);
  EXPECT_EQ(s.od.Get<std::uint16_t>(kCommand, 0), 0x1234U);
  EXPECT_EQ(s.pdo.GetStats().rpdo_received, 1U);
}

TEST(PdoServiceTest, SynchronousRpdoWaitsForTheSync) {
  PdoParameters p;
  p.rpdo_type = 1;
  Service s(p);
  s.pdo.SetOperational(true, 0);
  s.pdo.HandleFrame(Frame("205#3412"), 0);
  EXPECT_EQ(s.od.Get<std::uint16_t>(kCommand, 0), 0U);
  s.pdo.LatchSynchronousRpdos();
  EXPECT_EQ(s.od.Get<std::uint16_t>(kCommand, 0), 0x1234U);
}

TEST(PdoServiceTest, LeavingOperationalDiscardsLatchedRpdos) {
  PdoParameters p;
  p.rpdo_type = 1;
  Service s(p);
  s.pdo.SetOperational(true, 0);
  s.pdo.HandleFrame(Frame("205#3412"), 0);
  s.pdo.SetOperational(false, 0);
  s.pdo.SetOperational(true, 0);
  s.pdo.LatchSynchronousRpdos();
  EXPECT_EQ(s.od.Get<std::uint16_t>(kCommand, 0), 0U);
}

TEST(PdoServiceTest, WrongLengthIsToldOncePerEpisodeAndItsEnd) {
  Service s;
  s.pdo.SetOperational(true, 0);
  s.pdo.HandleFrame(Frame("205#34"), 0);
  s.pdo.HandleFrame(Frame("205#341200"), 0);
  EXPECT_EQ(s.listener.codes, (std::vector<std::uint16_t>{emcy::kPdoLength}));
  EXPECT_EQ(s.listener.last_manufacturer, (std::vector<std::uint8_t>{0x05, 0x02, 1}));
  EXPECT_TRUE(s.pdo.HasLengthError());
  EXPECT_EQ(s.pdo.GetStats().rpdo_dropped_length, 2U);
  s.pdo.HandleFrame(Frame("205#3412"), 0);
  EXPECT_FALSE(s.pdo.HasLengthError());
  EXPECT_EQ(s.listener.ended, 1);
  s.pdo.HandleFrame(Frame("205#341200"), 0);
  EXPECT_EQ(s.listener.codes,
            (std::vector<std::uint16_t>{emcy::kPdoLength, emcy::kPdoLengthExceeded}));
}

TEST(PdoServiceTest, RewritingTheParametersEndsALengthError) {
  Service s;
  s.pdo.SetOperational(true, 0);
  s.pdo.HandleFrame(Frame("205#34"), 0);
  ASSERT_TRUE(s.pdo.HasLengthError());
  s.pdo.Written(idx::kRpdoCommFirst, 0);
  EXPECT_FALSE(s.pdo.HasLengthError());
  EXPECT_EQ(s.listener.ended, 1);
}

TEST(PdoServiceTest, SynchronousTpdoGoesEveryNthSync) {
  PdoParameters p;
  p.tpdo_type = 2;
  Service s(p);
  s.od.Set<std::uint16_t>(kMeasurement, 0, 0xBEEF);
  s.pdo.SetOperational(true, 0);
  for (int k = 0; k < 4; ++k) s.pdo.SendSynchronousTpdos(0, 0);
  EXPECT_EQ(s.sink.Text(), (std::vector<std::string>{"185#EFBE", "185#EFBE"}));
  EXPECT_EQ(s.pdo.GetStats().tpdo_sent, 2U);
}

TEST(PdoServiceTest, SyncStartValueWaitsForItsCounterWhenSyncsCount) {
  PdoParameters p;
  p.tpdo_type = 1;
  p.tpdo_sync_start = 3;
  Service s(p);
  s.pdo.SetSyncCounter(true);
  s.pdo.SetOperational(true, 0);
  s.pdo.SendSynchronousTpdos(1, 0);
  s.pdo.SendSynchronousTpdos(2, 0);
  EXPECT_TRUE(s.sink.frames.empty());
  s.pdo.SendSynchronousTpdos(3, 0);
  s.pdo.SendSynchronousTpdos(4, 0);
  EXPECT_EQ(s.sink.frames.size(), 2U);
}

TEST(PdoServiceTest, TypeZeroTpdoGoesAtTheSyncAfterATrigger) {
  PdoParameters p;
  p.tpdo_type = 0;
  Service s(p);
  s.pdo.SetOperational(true, 0);
  s.pdo.SendSynchronousTpdos(0, 0);
  EXPECT_TRUE(s.sink.frames.empty());
  s.pdo.TriggerTpdo(1, 0);
  EXPECT_TRUE(s.sink.frames.empty());
  s.pdo.SendSynchronousTpdos(0, 0);
  s.pdo.SendSynchronousTpdos(0, 0);
  EXPECT_EQ(s.sink.frames.size(), 1U);
}

TEST(PdoServiceTest, EventTpdoGoesOnEnteringOperationalOnChangeAndNotWithinTheInhibitTime) {
  PdoParameters p;
  p.tpdo_type = 255;
  p.tpdo_inhibit_100us = 100;  // 10 ms
  Service s(p);
  s.pdo.Poll(0);
  EXPECT_TRUE(s.sink.frames.empty());  // not operational
  s.pdo.SetOperational(true, 0);
  s.pdo.Poll(0);
  EXPECT_EQ(s.sink.Text(), (std::vector<std::string>{"185#0000"}));
  s.od.Set<std::uint16_t>(kMeasurement, 0, 7);
  s.pdo.Poll(5 * kMs);  // changed, but inhibited
  EXPECT_EQ(s.sink.frames.size(), 1U);
  s.pdo.Poll(10 * kMs);
  s.pdo.Poll(30 * kMs);  // unchanged since: nothing
  EXPECT_EQ(s.sink.Text(), (std::vector<std::string>{"185#0000", "185#0700"}));
}

TEST(PdoServiceTest, EventTimerResendsUnchangedData) {
  PdoParameters p;
  p.tpdo_type = 254;
  p.tpdo_event_ms = 50;
  Service s(p);
  s.pdo.SetOperational(true, 0);
  s.pdo.Poll(0);
  s.pdo.Poll(49 * kMs);
  EXPECT_EQ(s.sink.frames.size(), 1U);
  s.pdo.Poll(50 * kMs);
  s.pdo.Poll(100 * kMs);
  EXPECT_EQ(s.sink.frames.size(), 3U);
}

TEST(PdoServiceTest, RtrSendsTheTpdoUnlessRtrIsOff) {
  PdoParameters p;
  p.tpdo_type = 253;
  Service s(p);
  s.pdo.SetOperational(true, 0);
  s.pdo.HandleFrame(Frame("185#R"), 0);
  EXPECT_EQ(s.sink.frames.size(), 1U);
  PdoParameters no_rtr = p;
  no_rtr.tpdo_cob = kCobIdNoRtr | 0x185U;
  Service t(no_rtr);
  t.pdo.SetOperational(true, 0);
  t.pdo.HandleFrame(Frame("185#R"), 0);
  EXPECT_TRUE(t.sink.frames.empty());
}

TEST(PdoServiceTest, RemapIsAllowedOnlyWhileThePdoIsInvalid) {
  Service s;
  const std::uint32_t word = MappingWord(kMeasurement, 0, 16);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoMapFirst, 1, word), SdoAbortCode::kWrongDeviceState);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoCommFirst, 1, 0x186U),  // COB-ID change while valid
            SdoAbortCode::kValueRangeExceeded);
  s.od.Set<std::uint32_t>(idx::kTpdoCommFirst, 1, kCobIdInvalid | 0x185U);
  s.pdo.Written(idx::kTpdoCommFirst, 0);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoMapFirst, 1, word),
            SdoAbortCode::kWrongDeviceState);  // sub 0 must be 0 first
  s.od.Set<std::uint8_t>(idx::kTpdoMapFirst, 0, 0);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoMapFirst, 1, word), SdoAbortCode::kNone);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoMapFirst, 1, MappingWord(kCommand, 0, 8)),
            SdoAbortCode::kCannotMap);  // not the entry's full size
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoCommFirst, 2, 241), SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kRpdoCommFirst, 2, 252), SdoAbortCode::kValueRangeExceeded);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kTpdoCommFirst, 2, 252), SdoAbortCode::kNone);
  EXPECT_EQ(s.pdo.ValidateWrite(idx::kDeviceType, 0, 1), SdoAbortCode::kNone);  // not a PDO
}

TEST(PdoServiceTest, ValidCobIdWithABadStoredMappingKeepsThePdoInvalid) {
  Service s;
  s.od.Set<std::uint32_t>(idx::kTpdoMapFirst, 1, MappingWord(kMeasurement, 0, 8));
  s.pdo.Reload(0);
  EXPECT_EQ(s.pdo.GetStats().mapping_errors, 1U);
  s.pdo.SetOperational(true, 0);
  s.pdo.SendSynchronousTpdos(0, 0);
  EXPECT_TRUE(s.sink.frames.empty());
}

TEST(PdoServiceTest, CommunicationParameterWithoutMappingIsRefused) {
  ObjectDictionary od;
  od.Add(EntrySpec::Of<std::uint32_t>(idx::kRpdoCommFirst, 1, "COB-ID", Access::kRw, 0x205U));
  od.Add(EntrySpec::Of<std::uint8_t>(idx::kRpdoCommFirst, 2, "Type", Access::kRw, 255));
  CaptureSink sink;
  try {
    PdoService pdo(od, sink);
    FAIL() << "no exception";
  } catch (const OdError& e) {
    EXPECT_NE(std::string(e.what()).find("0x1400:00 has no mapping object 0x1600:00"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace exo::hil::canopen
