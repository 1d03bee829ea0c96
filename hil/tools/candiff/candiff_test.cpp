// The comparison engine of exo-candiff on small hand-written candump texts of a two-drive bus.
#include "candiff.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <utility>

namespace exo::hil::candiff {
namespace {

// Two drives with the default PDO layout (TPDO1: statusword, position, torque = 8 bytes;
// RPDO1: controlword, target torque = 4 bytes) and one sensor.
constexpr const char* kMap = R"(buses:
  - {name: vcan0, bitrate: 1000000}
pdos:
  rpdo1: {transmission: 1, map: [0x60400010, 0x60710010]}
  tpdo1: {transmission: 1, map: [0x60410010, 0x60640020, 0x60770010]}
drives:
  - {joint: EL1, node: 1, bus: vcan0, eds: x.eds, counts_per_rev: 4096, gear_ratio: 50, rated_torque_mnm: 100}
  - {joint: EL2, node: 2, bus: vcan0, eds: x.eds, counts_per_rev: 4096, gear_ratio: 50, rated_torque_mnm: 100}
sensors:
  - {name: UA, profile: robotous-rft, bus: vcan0, ids: [0xF0, 0xF1, 0xF2], force_range_n: 50, torque_range_nm: 5}
)";

// A lock-step run: NMT and boot-ups, SYNC 1 with both drives "Switched on" (0x0233), SYNC 2 with
// both "Operation enabled" (0x0237), so the first enabled cycle is SYNC 2; then SYNC 3..6. Each
// cycle: TPDO1 of both drives, the sensor's response, the RPDO1s; the master's heartbeat 0x77F.
constexpr const char* kRun = R"(# a lock-step run
(100.000000) vcan0 000#8200
(100.000500) vcan0 701#00
(100.000600) vcan0 702#00
(100.010000) vcan0 080#
(100.010100) vcan0 181#3302000000000000
(100.010200) vcan0 182#3302000000000000
(100.010300) vcan0 201#0F000000
(100.010400) vcan0 202#0F000000
(100.020000) vcan0 080#
(100.020100) vcan0 181#3702100000000000
(100.020200) vcan0 182#3702200000000000
(100.020300) vcan0 0F1#0B00010002000300
(100.020400) vcan0 201#0F000100
(100.020500) vcan0 202#0F000200
(100.030000) vcan0 080#
(100.030100) vcan0 181#3702110000000100
(100.030200) vcan0 182#3702210000000200
(100.030300) vcan0 0F1#0B00010002000301
(100.030400) vcan0 201#0F000200
(100.030500) vcan0 202#0F000300
(100.035000) vcan0 77F#05
(100.040000) vcan0 080#
(100.040100) vcan0 181#3702120000000200
(100.040200) vcan0 182#3702220000000300
(100.040300) vcan0 0F1#0B00010002000302
(100.040400) vcan0 201#0F000300
(100.040500) vcan0 202#0F000400
(100.050000) vcan0 080#
(100.050100) vcan0 181#3702130000000300
(100.050200) vcan0 182#3702230000000400
(100.050300) vcan0 0F1#0B00010002000303
(100.050400) vcan0 201#0F000400
(100.050500) vcan0 202#0F000500
(100.060000) vcan0 080#
(100.060100) vcan0 181#3702140000000400
(100.060200) vcan0 182#3702240000000500
(100.060300) vcan0 0F1#0B00010002000304
(100.060400) vcan0 201#0F000500
(100.060500) vcan0 202#0F000600
)";

BusMap Map() { return ParseBusMap(kMap, "map.yaml"); }

Log Read(const std::string& text, const std::string& source = "test.log") {
  std::istringstream in(text);
  return ReadLog(in, source);
}

// `text` with the first occurrence of `from` replaced by `to` (which must exist).
std::string Edit(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// kRun with every timestamp moved by `shift_s` seconds (the integer part only): another run's
// wall clock.
std::string Shifted(int shift_s) {
  std::string s = kRun;
  const std::string from = "(100.";
  const std::string to = "(" + std::to_string(100 + shift_s) + ".";
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
  return s;
}

const IdRow* Row(const Comparison& c, IdKey key) {
  for (const IdRow& r : c.ids) {
    if (r.key == key) return &r;
  }
  return nullptr;
}

TEST(CandiffTest, FindsTheFirstEnabledCycle) {
  const Cycles c = FindCycles(Read(kRun), Map());
  ASSERT_EQ(c.sync_records.size(), 6U);
  ASSERT_TRUE(c.first_enabled.has_value());
  EXPECT_EQ(*c.first_enabled, 1U);  // SYNC 2
  EXPECT_EQ(c.drives_seen_enabled, 2U);
}

TEST(CandiffTest, IdenticalRunsWithOtherTimestampsAreIdentical) {
  const Comparison c = Compare(Read(kRun), Read(Shifted(7)), Map());
  EXPECT_TRUE(c.Identical());
  EXPECT_EQ(c.enabled_a, 2U);
  EXPECT_EQ(c.enabled_b, 2U);
  EXPECT_EQ(c.cycles_a, 5U);
  EXPECT_EQ(c.compared, 5U);
  EXPECT_EQ(c.identical, 5U);
  EXPECT_FALSE(c.first_divergent.has_value());
  EXPECT_THAT(Verdict(c), testing::StartsWith("verdict: identical: 5 cycles byte-identical"));
}

TEST(CandiffTest, OneByteChangedInCycleThreeIsTheFirstDivergentCycle) {
  // Cycle 3 from the first enabled cycle (SYNC 2) is SYNC 5: node 2's target torque.
  const std::string b =
      Edit(kRun, "(100.050500) vcan0 202#0F000500", "(100.050500) vcan0 202#0F000501");
  const Comparison c = Compare(Read(kRun, "a.log"), Read(b, "b.log"), Map());
  EXPECT_FALSE(c.Identical());
  ASSERT_TRUE(c.first_divergent.has_value());
  EXPECT_EQ(*c.first_divergent, 3U);
  EXPECT_EQ(c.first_divergent_sync_a, 5U);
  EXPECT_EQ(c.first_divergent_sync_b, 5U);
  EXPECT_EQ(c.first_divergent_line_a, 29U);  // the comment line counts
  EXPECT_EQ(c.compared, 5U);
  EXPECT_EQ(c.identical, 4U);
  ASSERT_EQ(c.differences.size(), 1U);
  EXPECT_EQ(c.differences[0].key, 0x202U);
  ASSERT_TRUE(c.differences[0].a && c.differences[0].b);
  EXPECT_EQ(c.differences[0].a->data[3], 0x00);
  EXPECT_EQ(c.differences[0].b->data[3], 0x01);
  EXPECT_EQ(c.differences[0].line_a, 34U);
  EXPECT_EQ(Row(c, 0x202)->differing_frames, 1U);
  EXPECT_EQ(Row(c, 0x201)->differing_frames, 0U);
  EXPECT_THAT(Verdict(c),
              testing::StartsWith("verdict: divergent: first divergent cycle 3 from the first "
                                  "enabled cycle (A SYNC 5, B SYNC 5); 1 of 5 compared cycles"));
  std::ostringstream report;
  PrintReport(report, c, Read(kRun, "a.log"), Read(b, "b.log"), Map());
  EXPECT_THAT(report.str(), testing::HasSubstr("202 RPDO1 node 2 (EL2): A 0F000500 (line 34), "
                                               "B 0F000501 (line 34)"));
}

TEST(CandiffTest, AnExtraFrameIsADifferenceWithTheOtherSideAbsent) {
  // An EMCY of node 1 in cycle 1 (SYNC 3) of B only.
  const std::string b = Edit(kRun, "(100.030200) vcan0 182#3702210000000200",
                             "(100.030200) vcan0 182#3702210000000200\n"
                             "(100.030250) vcan0 081#1032010000000000");
  const Comparison c = Compare(Read(kRun), Read(b), Map());
  ASSERT_TRUE(c.first_divergent.has_value());
  EXPECT_EQ(*c.first_divergent, 1U);
  EXPECT_EQ(c.identical, 4U);
  ASSERT_EQ(c.differences.size(), 1U);
  EXPECT_EQ(c.differences[0].key, 0x081U);
  EXPECT_FALSE(c.differences[0].a.has_value());
  EXPECT_TRUE(c.differences[0].b.has_value());
  EXPECT_EQ(Row(c, 0x081)->name, "EMCY node 1 (EL1)");
  EXPECT_EQ(Row(c, 0x081)->a.frames, 0U);
  EXPECT_EQ(Row(c, 0x081)->b.frames, 1U);
}

TEST(CandiffTest, HeartbeatAndNmtTimingIsNotPartOfTheCycleComparison) {
  // B's master heartbeat falls into another cycle, a drive heartbeat is added and the NMT
  // command comes twice: only the per-id counts say so.
  std::string b = Edit(kRun, "(100.035000) vcan0 77F#05\n", "");
  b = Edit(b, "(100.050300) vcan0 0F1#0B00010002000303",
           "(100.050300) vcan0 0F1#0B00010002000303\n(100.050350) vcan0 77F#05\n"
           "(100.050360) vcan0 701#05");
  b = Edit(b, "(100.000000) vcan0 000#8200",
           "(100.000000) vcan0 000#8200\n(100.000100) vcan0 000#8200");
  const Comparison c = Compare(Read(kRun), Read(b), Map());
  EXPECT_TRUE(c.Identical()) << Verdict(c);
  EXPECT_EQ(Row(c, 0x701)->a.frames, 1U);
  EXPECT_EQ(Row(c, 0x701)->b.frames, 2U);
  EXPECT_EQ(Row(c, 0x000)->b.frames, 2U);
  EXPECT_EQ(Row(c, 0x77F)->name, "heartbeat node 127");
}

TEST(CandiffTest, ALongerBringUpShiftsTheSyncNumbersOnly) {
  // B's bring-up took one SYNC more (a cycle with the drives still "Switched on").
  const std::string b = Edit(kRun, "(100.010000) vcan0 080#\n",
                             "(100.005000) vcan0 080#\n(100.005100) vcan0 181#3302000000000000\n"
                             "(100.005200) vcan0 182#3302000000000000\n(100.010000) vcan0 080#\n");
  const Comparison c = Compare(Read(kRun), Read(b), Map());
  EXPECT_TRUE(c.Identical()) << Verdict(c);
  EXPECT_EQ(c.enabled_a, 2U);
  EXPECT_EQ(c.enabled_b, 3U);
  EXPECT_EQ(c.syncs_b, 7U);
}

TEST(CandiffTest, NoEnabledCycleIsNotComparable) {
  // Node 2 stays "Switched on" throughout B.
  std::string b = kRun;
  for (auto at = b.find("182#3702"); at != std::string::npos; at = b.find("182#3702", at)) {
    b.replace(at, 8, "182#3302");
  }
  const Comparison c = Compare(Read(kRun), Read(b), Map());
  EXPECT_FALSE(c.Identical());
  EXPECT_TRUE(c.enabled_a.has_value());
  EXPECT_FALSE(c.enabled_b.has_value());
  EXPECT_EQ(c.compared, 0U);
  EXPECT_EQ(Verdict(c),
            "verdict: not comparable: no cycle with every drive Operation enabled in B");
  EXPECT_EQ(FindCycles(Read(b), Map()).drives_seen_enabled, 1U);
}

TEST(CandiffTest, AShorterLogDivergesWhereItEnds) {
  const std::string b = kRun;
  const std::string a_short = b.substr(0, b.find("(100.060000)"));
  const Comparison c = Compare(Read(a_short), Read(b), Map());
  EXPECT_FALSE(c.Identical());
  EXPECT_EQ(c.cycles_a, 4U);
  EXPECT_EQ(c.cycles_b, 5U);
  EXPECT_EQ(c.identical, 4U);
  ASSERT_TRUE(c.first_divergent.has_value());
  EXPECT_EQ(*c.first_divergent, 4U);
  EXPECT_EQ(c.first_divergent_sync_a, 0U);  // A has no such cycle
  EXPECT_EQ(c.first_divergent_sync_b, 6U);
  EXPECT_THAT(Verdict(c), testing::HasSubstr("A has 4 cycles, B 5"));
}

TEST(CandiffTest, TheSameFramesInAnotherOrderDiffer) {
  const std::string b =
      Edit(kRun, "(100.040400) vcan0 201#0F000300\n(100.040500) vcan0 202#0F000400",
           "(100.040400) vcan0 202#0F000400\n(100.040500) vcan0 201#0F000300");
  const Comparison c = Compare(Read(kRun), Read(b), Map());
  ASSERT_TRUE(c.first_divergent.has_value());
  EXPECT_EQ(*c.first_divergent, 2U);
  EXPECT_TRUE(c.order_differs);
  EXPECT_TRUE(c.differences.empty());
}

TEST(CandiffTest, PeriodAndJitterPerId) {
  // SYNC gaps in kRun: 10 ms each; in B the gaps are 10, 20, 10, 10, 10 ms.
  std::string b = kRun;
  // Latest first, so that every cycle from SYNC 3 on moves by 10 ms exactly once.
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"(100.060", "(100.070"},
                                 {"(100.050", "(100.060"},
                                 {"(100.040", "(100.050"},
                                 {"(100.030", "(100.040"}}) {
    for (auto at = b.find(from); at != std::string::npos; at = b.find(from, at + to.size())) {
      b.replace(at, from.size(), to);
    }
  }
  const Comparison c = Compare(Read(kRun), Read(b), Map());
  const IdRow* sync = Row(c, 0x080);
  ASSERT_NE(sync, nullptr);
  EXPECT_EQ(sync->name, "SYNC");
  EXPECT_EQ(sync->a.frames, 6U);
  EXPECT_DOUBLE_EQ(sync->a.mean_period_us, 10000.0);
  EXPECT_DOUBLE_EQ(sync->a.period_sd_us, 0.0);
  EXPECT_DOUBLE_EQ(sync->b.mean_period_us, 12000.0);
  // Gaps 10, 20, 10, 10, 10 ms around a 12 ms mean: deviations -2, 8, -2, -2, -2 ms.
  EXPECT_DOUBLE_EQ(sync->b.period_max_dev_us, 8000.0);
  EXPECT_DOUBLE_EQ(sync->b.period_sd_us, 4000.0);
  EXPECT_TRUE(c.Identical());  // the bytes are the same
}

TEST(CandiffTest, ACorruptLineNamesTheFileAndLine) {
  const std::string bad =
      Edit(kRun, "(100.020200) vcan0 182#3702200000000000", "(100.020200) vcan0 182#37022");
  try {
    Read(bad, "b.log");
    FAIL() << "no exception";
  } catch (const CandumpParseError& e) {
    EXPECT_THAT(e.what(), testing::StartsWith("b.log:12: "));
  }
}

TEST(CandiffTest, NamesIdsFromTheBusMap) {
  const BusMap m = Map();
  EXPECT_EQ(IdName(0x182, m), "TPDO1 node 2 (EL2)");
  EXPECT_EQ(IdName(0x602, m), "SDO request node 2 (EL2)");
  EXPECT_EQ(IdName(0x0F2, m), "sensor UA response 2");
  EXPECT_EQ(IdName(0x223, m), "RPDO1 node 35");
  EXPECT_EQ(KeyText(0x80), "080");
  EXPECT_TRUE(IsAsynchronous(CanFrame::Classic(0x77F, {0x05})));
  EXPECT_TRUE(IsAsynchronous(CanFrame::Classic(0x000, {0x01, 0x00})));
  EXPECT_FALSE(IsAsynchronous(CanFrame::Classic(0x700, {0x05})));
  EXPECT_FALSE(IsAsynchronous(CanFrame::Classic(0x081, {0x00})));
}

}  // namespace
}  // namespace exo::hil::candiff
