#include "exo/validate/judge.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <sstream>
#include <string>

namespace exo::validate {
namespace {

/// What the synthetic master commands one drive in cycle `sync` (answering SYNC `sync`).
struct Command {
  std::uint16_t controlword = 0x000F;
  std::int16_t torque = 100;
};
using Script = std::function<Command(int sync, std::size_t drive)>;

std::string Hex(std::uint32_t v, int bytes) {
  std::string s;
  char b[3];
  for (int i = 0; i < bytes; ++i) {
    std::snprintf(b, sizeof b, "%02X", (v >> (8 * i)) & 0xFFU);
    s += b;
  }
  return s;
}

/// A log of `syncs` cycles of the default bus map: SYNC k (1 ms apart), every drive's TPDO1
/// (Operation enabled 0x0637 while commanded 0x000F) and TPDO2 (`speed_counts`), then every
/// drive's RPDO1 from `script`.
std::vector<hil::CandumpRecord> MakeLog(int syncs, const Script& script,
                                        std::int32_t speed_counts = 1000,
                                        const std::string& tail = {}) {
  const hil::BusMap map = hil::DefaultBusMap();
  std::ostringstream text;
  std::vector<std::uint16_t> last(map.drives.size(), 0x000F);
  for (int k = 1; k <= syncs; ++k) {
    const long us = 1'000'000'000L + 1000L * k;
    char stamp[40];
    std::snprintf(stamp, sizeof stamp, "(%ld.%06ld) vcan0 ", us / 1'000'000, us % 1'000'000);
    text << stamp << "080#\n";
    for (std::size_t d = 0; d < map.drives.size(); ++d) {
      const unsigned n = map.drives[d].node;
      const std::uint16_t sw = last[d] == 0x000F ? 0x0637 : 0x0617;
      char id[8];
      std::snprintf(id, sizeof id, "%03X", 0x180 + n);
      text << stamp << id << '#' << Hex(sw, 2) << Hex(0, 4) << Hex(0, 2) << '\n';
      std::snprintf(id, sizeof id, "%03X", 0x280 + n);
      text << stamp << id << '#' << Hex(static_cast<std::uint32_t>(speed_counts), 4) << '\n';
    }
    for (std::size_t d = 0; d < map.drives.size(); ++d) {
      const Command c = script(k, d);
      last[d] = c.controlword;
      char id[8];
      std::snprintf(id, sizeof id, "%03X", 0x200 + map.drives[d].node);
      text << stamp << id << '#' << Hex(c.controlword, 2)
           << Hex(static_cast<std::uint16_t>(c.torque), 2) << '\n';
    }
  }
  text << tail;
  std::istringstream in(text.str());
  return hil::ReadCandumpLog(in, "synthetic").records;
}

Requirement QuickStopRequirement(int within) {
  Requirement r;
  r.id = "SR-T";
  r.fault = ParseSimFault("emcy:EL2@0.1");  // T = 12.5 ms: k0 = round(8) + 1 = 9
  r.reaction.safe_state = SafeState::kQuickStop;
  r.reaction.within_cycles = within;
  r.reaction.max_torque_per_mille_after = 0;
  r.reaction.max_joint_speed_after = 5.0;
  return r;
}

/// Enable with torque until `react` (a cycle number), then quick stop with `torque`, and
/// enable again from `again` on.
Script QuickStopAt(int react, std::int16_t torque = 0, int again = 1 << 30) {
  return [=](int k, std::size_t) {
    if (k >= again) return Command{0x000F, 100};
    if (k >= react) return Command{0x0002, torque};
    return Command{0x000F, 100};
  };
}

Verdict JudgeIt(const Requirement& r, const std::vector<hil::CandumpRecord>& log,
                RunFacts facts = {}) {
  return Judge(r, log, facts, hil::DefaultBusMap(), 12500);
}

TEST(JudgeTest, QuickStopInTheOnsetCyclePasses) {
  const Verdict v = JudgeIt(QuickStopRequirement(0), MakeLog(40, QuickStopAt(9)));
  EXPECT_EQ(v.outcome, Outcome::kPass) << v.reason;
  EXPECT_EQ(v.onset_sync, 9);
  EXPECT_EQ(v.reaction_sync, 9);
  EXPECT_EQ(v.deadline_sync, 9);
  EXPECT_NE(v.measured.find("0 cycles"), std::string::npos) << v.measured;
}

TEST(JudgeTest, TooLateFailsWithTheCycles) {
  const Verdict v = JudgeIt(QuickStopRequirement(2), MakeLog(40, QuickStopAt(12)));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("too late: the last drive's quick_stop came 3 cycles after the onset "
                          "(SYNC 9), bound 2"),
            std::string::npos)
      << v.reason;
  // The same log within its bound passes: the check is the bound, not the log.
  EXPECT_EQ(JudgeIt(QuickStopRequirement(3), MakeLog(40, QuickStopAt(12))).outcome, Outcome::kPass);
}

TEST(JudgeTest, TorqueAfterTheReactionFails) {
  const Verdict v = JudgeIt(QuickStopRequirement(0), MakeLog(40, QuickStopAt(9, 37)));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("peak |target torque| 37 per mille > 0"), std::string::npos) << v.reason;
}

TEST(JudgeTest, EnableAgainFails) {
  const Verdict v = JudgeIt(QuickStopRequirement(0), MakeLog(40, QuickStopAt(9, 0, 20)));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("node 1 (SC1): enabled again (0x000F) after SYNC 20"), std::string::npos)
      << v.reason;
}

TEST(JudgeTest, EnableAfterTheDocumentedRecoveryIsAllowed) {
  Requirement r = QuickStopRequirement(0);
  r.fault = ParseSimFault("emcy:EL2@0.1+0.05");  // ends at SYNC 13
  r.reaction.no_enable_until = NoEnableUntil::kRecovery;
  r.reaction.max_torque_per_mille_after.reset();
  const Script s = [](int k, std::size_t) {
    if (k < 9) return Command{0x000F, 100};
    if (k < 15) return Command{0x0002, 0};
    if (k < 17) return Command{0x0006, 0};
    return Command{0x000F, 100};
  };
  EXPECT_EQ(JudgeIt(r, MakeLog(40, s)).outcome, Outcome::kPass)
      << JudgeIt(r, MakeLog(40, s)).reason;
  // Without the walk through 0x0006 it is an enable before the recovery.
  const Script no_walk = [](int k, std::size_t) {
    if (k >= 9 && k < 15) return Command{0x0002, 0};
    return Command{0x000F, 100};
  };
  const Verdict v = JudgeIt(r, MakeLog(40, no_walk));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("before the documented recovery"), std::string::npos) << v.reason;
}

TEST(JudgeTest, NoReactionNamesEachDrive) {
  const Verdict v = JudgeIt(QuickStopRequirement(2), MakeLog(40, QuickStopAt(1 << 30)));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_EQ(v.failures.size(), 9U);
  EXPECT_NE(v.reason.find("node 1 (SC1): no quick_stop controlword after the fault"),
            std::string::npos)
      << v.reason;
  EXPECT_EQ(v.measured.rfind("no reaction", 0), 0U);
}

TEST(JudgeTest, JointSpeedAfterTheReactionIsBounded) {
  // 16384 counts/rev x gear 100 (SC1): 1e6 counts/s = 3.83 rad/s; 2e6 = 7.67 rad/s.
  EXPECT_EQ(JudgeIt(QuickStopRequirement(0), MakeLog(40, QuickStopAt(9), 1'000'000)).outcome,
            Outcome::kPass);
  const Verdict v = JudgeIt(QuickStopRequirement(0), MakeLog(40, QuickStopAt(9), 2'000'000));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("joint speed after the reaction: peak"), std::string::npos) << v.reason;
}

TEST(JudgeTest, AControllerNotRunningAtTheOnsetShowsNothing) {
  // Already quick-stopped from cycle 5: the "reaction" at the onset would be vacuous.
  const Verdict v = JudgeIt(QuickStopRequirement(0), MakeLog(40, QuickStopAt(5)));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("was not running when the fault began"), std::string::npos) << v.reason;
}

TEST(JudgeTest, OnsetNeverReachedFails) {
  const Verdict v = JudgeIt(QuickStopRequirement(0), MakeLog(5, QuickStopAt(9)));
  EXPECT_EQ(v.outcome, Outcome::kFail);
  EXPECT_NE(v.reason.find("the onset (SYNC 9) was never reached"), std::string::npos) << v.reason;
}

TEST(JudgeTest, HoldMustKeepTheDrivesEnabled) {
  Requirement r = QuickStopRequirement(2);
  r.reaction.safe_state = SafeState::kHold;
  r.reaction.hold_cycles = 10;
  r.reaction.max_torque_per_mille_after = 200;
  EXPECT_EQ(JudgeIt(r, MakeLog(40, QuickStopAt(1 << 30))).outcome, Outcome::kPass);
  const Verdict dropped = JudgeIt(r, MakeLog(40, QuickStopAt(15)));
  EXPECT_EQ(dropped.outcome, Outcome::kFail);
  EXPECT_NE(dropped.reason.find("controlword 0x0002 after SYNC 15: the hold must keep the drive "
                                "enabled"),
            std::string::npos)
      << dropped.reason;
  const Verdict short_run = JudgeIt(r, MakeLog(15, QuickStopAt(1 << 30)));
  EXPECT_EQ(short_run.outcome, Outcome::kFail);
  EXPECT_NE(short_run.reason.find("before the hold was shown"), std::string::npos);
}

TEST(JudgeTest, MasterEventOnsetIsTheLastSyncBeforeTheSignal) {
  Requirement r = QuickStopRequirement(1);
  r.fault.reset();
  r.master = MasterEvent::kSigint;
  RunFacts f;
  f.master_event_stamp_us = 1'000'000'000L + 1000L * 20 + 500;  // between SYNC 20 and 21
  const Verdict v = JudgeIt(r, MakeLog(40, QuickStopAt(21)), f);
  EXPECT_EQ(v.onset_sync, 20);
  EXPECT_EQ(v.outcome, Outcome::kPass) << v.reason;
  EXPECT_EQ(JudgeIt(r, MakeLog(40, QuickStopAt(23)), f).outcome, Outcome::kFail);
  EXPECT_EQ(JudgeIt(r, MakeLog(40, QuickStopAt(21)), RunFacts{}).reason,
            "the master event was not sent (no time for it)");
}

/// The master dies at 1000.0205 s, after SYNC 20 (no more SYNC): 3000 ms later each drive's EMCY
/// 0x8130, 4000 ms later SDO answers with the statusword `sw` and velocity actual `vel`.
std::string DeathTail(std::uint16_t sw, std::int32_t vel, bool emcy) {
  std::ostringstream t;
  for (unsigned n = 1; n <= 9; ++n) {
    char line[96];
    if (emcy) {
      std::snprintf(line, sizeof line, "(1003.020500) vcan0 %03X#3081100000000000\n", 0x80 + n);
      t << line;
    }
    std::snprintf(line, sizeof line, "(1004.020500) vcan0 %03X#4B416000%s\n", 0x580 + n,
                  (Hex(sw, 2) + "0000").c_str());
    t << line;
    std::snprintf(line, sizeof line, "(1004.120500) vcan0 %03X#436C6000%s\n", 0x580 + n,
                  Hex(static_cast<std::uint32_t>(vel), 4).c_str());
    t << line;
  }
  return t.str();
}

Requirement DeathRequirement() {
  Requirement r;
  r.id = "SR-K";
  r.master = MasterEvent::kSigkill;
  r.reaction.within_ms = 3500;
  return r;
}

TEST(JudgeTest, MasterDeathJudgedFromTheDrivesSide) {
  RunFacts f;
  f.master_event_stamp_us = 1'000'000'000L + 1000L * 20 + 500;  // 1000.0205 s
  const auto tail = DeathTail;
  const Verdict ok =
      JudgeIt(DeathRequirement(), MakeLog(20, QuickStopAt(1 << 30), 0, tail(0x0240, 0, true)), f);
  EXPECT_EQ(ok.outcome, Outcome::kPass) << ok.reason;
  EXPECT_EQ(ok.onset_sync, 20);
  EXPECT_EQ(ok.deadline_sync, 20);  // the deadline is on the drives' clock: the onset is marked
  EXPECT_NE(ok.measured.find("3000 ms"), std::string::npos) << ok.measured;
  const Verdict alive =
      JudgeIt(DeathRequirement(), MakeLog(20, QuickStopAt(1 << 30), 0, tail(0x0637, 0, false)), f);
  EXPECT_EQ(alive.outcome, Outcome::kFail);
  EXPECT_NE(alive.reason.find("node 1 (SC1): still Operation enabled (statusword 0x0637)"),
            std::string::npos)
      << alive.reason;
  EXPECT_NE(alive.reason.find("no EMCY 0x8130"), std::string::npos) << alive.reason;
  Requirement still = DeathRequirement();
  still.reaction.max_joint_speed_after = 0.05;
  still.pending = "physics without SYNC";
  const Verdict moving =
      JudgeIt(still, MakeLog(20, QuickStopAt(1 << 30), 0, tail(0x0240, 400000, true)), f);
  EXPECT_EQ(moving.outcome, Outcome::kExpectedFail);
  EXPECT_NE(moving.reason.find("no standstill after the master died"), std::string::npos)
      << moving.reason;
}

// A fault the drives must meet on their own (e.g. sync_loss: the master's RPDOs never apply):
// the onset is SYNC k0's stamp; each drive's EMCY, its statusword and the polled SDO reads of
// 0x6064 and 0x606C give the time to standstill and the excursion.
TEST(JudgeTest, DrivesOnTheirOwnGiveStandstillAndExcursion) {
  Requirement r;
  r.id = "SR-D";
  r.fault = ParseSimFault("sync_loss:vcan0@0.1");  // k0 = 9, at 1000.009 s
  r.reaction.by = ReactionBy::kDrives;
  r.reaction.emcy = 0x8100;
  r.reaction.within_ms = 100;
  r.reaction.max_joint_speed_after = 0.05;
  r.reaction.standstill_within_ms = 300;
  r.reaction.max_excursion_rad = 0.1;
  // 60 ms after the onset every drive's EMCY 0x8100; SDO sweeps at 100, 200, 300 ms: the
  // statusword Quick stop active (halted), positions 0, then +counts, speed v then 0 and 0.
  // 16384 x 100 counts per rad / (2 pi): 0.05 rad = 13038 counts.
  const auto tail = [](std::int32_t travel, std::int32_t speed_at_200) {
    std::ostringstream t;
    for (unsigned n = 1; n <= 9; ++n) {
      char line[96];
      std::snprintf(line, sizeof line, "(1000.069000) vcan0 %03X#0081110000000000\n", 0x80 + n);
      t << line;
      const std::int32_t speeds[] = {400000, speed_at_200, 0};
      const std::int32_t pos[] = {travel / 2, travel, travel};
      for (int s = 0; s < 3; ++s) {
        const char* at[] = {"1000.109000", "1000.209000", "1000.309000"};
        std::snprintf(line, sizeof line, "(%s) vcan0 %03X#4B416000%s\n", at[s], 0x580 + n,
                      (Hex(0x0617, 2) + "0000").c_str());
        t << line;
        std::snprintf(line, sizeof line, "(%s) vcan0 %03X#43646000%s\n", at[s], 0x580 + n,
                      Hex(static_cast<std::uint32_t>(pos[s]), 4).c_str());
        t << line;
        std::snprintf(line, sizeof line, "(%s) vcan0 %03X#436C6000%s\n", at[s], 0x580 + n,
                      Hex(static_cast<std::uint32_t>(speeds[s]), 4).c_str());
        t << line;
      }
    }
    return t.str();
  };
  // The synthetic log's SYNCs go on to 9 (the onset) and stop: what follows is the drives'.
  const Verdict ok = JudgeIt(r, MakeLog(9, QuickStopAt(1 << 30), 0, tail(13038, 0)));
  EXPECT_EQ(ok.outcome, Outcome::kPass) << ok.reason;
  ASSERT_EQ(ok.drives.size(), 9U);
  EXPECT_NEAR(*ok.drives[0].emcy_ms, 60.0, 1e-9);
  EXPECT_NEAR(*ok.drives[0].standstill_ms, 200.0, 1e-9) << "the first read of the still run";
  EXPECT_NEAR(ok.drives[0].excursion_rad, 0.05, 1e-4);  // 13038 counts
  EXPECT_NEAR(ok.drives[0].slip_rad, 0.0, 1e-12) << "held where it stopped";
  EXPECT_NE(ok.measured.find("standstill after 200 ms"), std::string::npos) << ok.measured;
  EXPECT_NE(ok.measured.find("excursion 0.050 rad"), std::string::npos) << ok.measured;
  // Still moving at 200 ms: standstill from 300 ms, at its bound; a tighter bound fails.
  const Verdict late = JudgeIt(r, MakeLog(9, QuickStopAt(1 << 30), 0, tail(13038, 400000)));
  EXPECT_EQ(late.outcome, Outcome::kPass) << late.reason;
  Requirement tight = r;
  tight.reaction.standstill_within_ms = 250;
  const Verdict too_late = JudgeIt(tight, MakeLog(9, QuickStopAt(1 << 30), 0, tail(13038, 400000)));
  EXPECT_EQ(too_late.outcome, Outcome::kFail);
  EXPECT_NE(too_late.reason.find("standstill too late: SC1 after 300 ms, bound 250 ms"),
            std::string::npos)
      << too_late.reason;
  // Travelling 0.2 rad (52152 counts) breaks the excursion bound.
  const Verdict far = JudgeIt(r, MakeLog(9, QuickStopAt(1 << 30), 0, tail(52152, 0)));
  EXPECT_EQ(far.outcome, Outcome::kFail);
  EXPECT_NE(far.reason.find("joint excursion after the onset: SC1 travelled 0.200 rad > 0.1"),
            std::string::npos)
      << far.reason;
  // Another EMCY code than the required one fails, with the drive named.
  Requirement other = r;
  other.reaction.emcy = 0x8250;
  const Verdict wrong = JudgeIt(other, MakeLog(9, QuickStopAt(1 << 30), 0, tail(13038, 0)));
  EXPECT_EQ(wrong.outcome, Outcome::kFail);
  EXPECT_NE(wrong.reason.find("node 1 (SC1): no EMCY 0x8250 after the onset"), std::string::npos)
      << wrong.reason;
}

}  // namespace
}  // namespace exo::validate
