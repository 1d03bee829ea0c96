#include "exo/validate/requirements.hpp"

#include <gtest/gtest.h>

#include <string>

namespace exo::validate {
namespace {

constexpr const char* kGood = R"(cycle_period_us: 12500
defaults: {scenario: elbow_flexion@1.5, seed: 3}
requirements:
  - id: SR-1
    trace: docs/safety.md 3.3
    title: EMCY quick-stops
    fault: emcy=0x2310:EL2@1.5
    reaction: {safe_state: quick_stop, within_cycles: 0, max_torque_per_mille_after: 0}
  - id: SR-6
    trace: docs/safety.md master failure
    title: master death
    master: sigkill@3.0
    reaction: {safe_state: quick_stop, within_ms: 6000}
    pending: needs physics without SYNC
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseRequirements(text, "req.yaml");
  } catch (const RequirementError& e) {
    return e.what();
  }
  return "";
}

TEST(RequirementsTest, ReadsFaultsMasterEventsAndReactions) {
  const RequirementSet s = ParseRequirements(kGood, "req.yaml");
  ASSERT_EQ(s.requirements.size(), 2U);
  const Requirement& a = s.requirements[0];
  EXPECT_EQ(a.id, "SR-1");
  ASSERT_TRUE(a.fault);
  EXPECT_EQ(a.fault->kind, "emcy");
  EXPECT_EQ(a.fault->target, "EL2");
  EXPECT_DOUBLE_EQ(a.fault->start_s, 1.5);
  EXPECT_FALSE(a.fault->duration_s);
  EXPECT_EQ(a.reaction.within_cycles, 0);
  EXPECT_EQ(a.reaction.max_torque_per_mille_after, 0.0);
  EXPECT_EQ(a.scenario, "elbow_flexion@1.5");
  EXPECT_EQ(a.line, 4U);
  const Requirement& b = s.requirements[1];
  EXPECT_EQ(b.master, MasterEvent::kSigkill);
  EXPECT_DOUBLE_EQ(b.master_at_s, 3.0);
  EXPECT_EQ(b.reaction.within_ms, 6000.0);
  EXPECT_EQ(b.pending, "needs physics without SYNC");
}

TEST(RequirementsTest, DrivesReactionsReadTheirKeys) {
  const RequirementSet s = ParseRequirements(R"(requirements:
  - id: SR-18
    trace: t
    title: SYNC stops
    fault: sync_loss:vcan0@1.5
    reaction: {safe_state: quick_stop, by: drives, emcy: 0x8100, within_ms: 6000,
               max_joint_speed_after: 0.05, standstill_within_ms: 6500, max_excursion_rad: 1}
)",
                                             "req.yaml");
  const Reaction& r = s.requirements.at(0).reaction;
  EXPECT_EQ(r.by, ReactionBy::kDrives);
  EXPECT_EQ(r.emcy, 0x8100);
  EXPECT_EQ(r.standstill_within_ms, 6500.0);
  EXPECT_EQ(r.max_excursion_rad, 1.0);
  EXPECT_DOUBLE_EQ(DriveWatchMs(r), 6500.0);
  // A sigkill is always the drives' to meet, with the heartbeat consumer's EMCY.
  const RequirementSet good = ParseRequirements(kGood, "req.yaml");  // k refers into it
  const Requirement& k = good.requirements.at(1);
  EXPECT_EQ(k.reaction.by, ReactionBy::kDrives);
  EXPECT_EQ(k.reaction.emcy, 0x8130);
  // The drives' keys without by: drives, and a standstill without its threshold, are refused.
  std::string t = kGood;
  t.replace(t.find("max_torque_per_mille_after: 0"), 29, "emcy: 0x8130");
  EXPECT_NE(ErrorOf(t).find("req.yaml:8: requirements[0].reaction.emcy: only with by: drives"),
            std::string::npos)
      << ErrorOf(t);
  t = kGood;
  t.replace(t.find("within_ms: 6000}"), 16, "within_ms: 6000, standstill_within_ms: 7000}");
  EXPECT_NE(ErrorOf(t).find("standstill_within_ms: needs max_joint_speed_after"), std::string::npos)
      << ErrorOf(t);
  t = kGood;
  t.replace(t.find("within_ms: 6000}"), 16, "within_ms: 6000, by: master}");
  EXPECT_NE(ErrorOf(t).find("a dead master cannot react"), std::string::npos) << ErrorOf(t);
}

TEST(RequirementsTest, NewFaultKindsNeedOnlyAnEntry) {
  const SimFault f = ParseSimFault("tpdo_delay=3:SH1@2+0.5");
  EXPECT_EQ(f.kind, "tpdo_delay");
  EXPECT_EQ(f.target, "SH1");
  EXPECT_DOUBLE_EQ(f.start_s, 2.0);
  EXPECT_DOUBLE_EQ(*f.duration_s, 0.5);
}

TEST(RequirementsTest, UnknownKeyNamesFileLineAndKey) {
  std::string t = kGood;
  t.replace(t.find("max_torque_per_mille_after"), 26, "max_torque");
  EXPECT_EQ(ErrorOf(t).rfind("req.yaml:8: requirements[0].reaction.max_torque: unknown key", 0), 0U)
      << ErrorOf(t);
}

TEST(RequirementsTest, BadSafeStateIsRefused) {
  std::string t = kGood;
  t.replace(t.find("safe_state: quick_stop"), 22, "safe_state: brake");
  EXPECT_NE(ErrorOf(t).find("req.yaml:8: requirements[0].reaction.safe_state: expected quick_stop, "
                            "disable or hold, got 'brake'"),
            std::string::npos)
      << ErrorOf(t);
}

TEST(RequirementsTest, BothOrNeitherBoundIsRefused) {
  std::string t = kGood;
  t.replace(t.find("within_cycles: 0"), 16, "within_cycles: 0, within_ms: 5");
  EXPECT_NE(ErrorOf(t).find("requirements[0].reaction: expected exactly one of within_cycles and "
                            "within_ms"),
            std::string::npos)
      << ErrorOf(t);
}

TEST(RequirementsTest, FaultAndMasterTogetherAreRefused) {
  std::string t = kGood;
  t.replace(t.find("    fault: emcy"), 0, "    master: sigint@2\n");
  EXPECT_NE(ErrorOf(t).find("req.yaml:4: requirements[0]: expected exactly one of fault"),
            std::string::npos)
      << ErrorOf(t);
}

TEST(RequirementsTest, BadFaultSpecNamesTheKey) {
  std::string t = kGood;
  t.replace(t.find("emcy=0x2310:EL2@1.5"), 19, "emcy=0x2310:EL2");
  EXPECT_NE(ErrorOf(t).find("req.yaml:7: requirements[0].fault: 'emcy=0x2310:EL2' is not "
                            "KIND[=CODE]:TARGET@START[+DURATION]"),
            std::string::npos)
      << ErrorOf(t);
  t = kGood;
  t.replace(t.find("EL2@1.5"), 7, "EL2@-1");
  EXPECT_NE(ErrorOf(t).find("START '-1' is not a number of seconds >= 0"), std::string::npos)
      << ErrorOf(t);
}

TEST(RequirementsTest, BadMasterEventAndSigkillWithoutMsAreRefused) {
  std::string t = kGood;
  t.replace(t.find("sigkill@3.0"), 11, "sigterm@3.0");
  EXPECT_NE(ErrorOf(t).find("requirements[1].master: 'sigterm@3.0' is not sigint@T or sigkill@T"),
            std::string::npos)
      << ErrorOf(t);
  t = kGood;
  t.replace(t.find("within_ms: 6000"), 15, "within_cycles: 5");
  EXPECT_NE(ErrorOf(t).find("requirements[1].reaction: a master death (sigkill) is judged on the "
                            "drives' own clock: expected within_ms"),
            std::string::npos)
      << ErrorOf(t);
}

TEST(RequirementsTest, DuplicateIdAndMissingKeysAreRefused) {
  std::string t = kGood;
  t.replace(t.find("id: SR-6"), 8, "id: SR-1");
  EXPECT_NE(ErrorOf(t).find("requirements[1].id: 'SR-1' is used twice"), std::string::npos)
      << ErrorOf(t);
  t = kGood;
  t.replace(t.find("    trace: docs/safety.md 3.3\n"), 30, "");
  EXPECT_NE(ErrorOf(t).find("req.yaml:4: requirements[0].trace: missing"), std::string::npos)
      << ErrorOf(t);
  EXPECT_NE(ErrorOf("defaults: {}\n").find("req.yaml:1: requirements: missing"), std::string::npos)
      << ErrorOf("defaults: {}\n");
}

TEST(RequirementsTest, HoldOnlyKeysAreChecked) {
  std::string t = kGood;
  t.replace(t.find("within_cycles: 0,"), 17, "within_cycles: 0, hold_cycles: 4,");
  EXPECT_NE(ErrorOf(t).find("requirements[0].reaction.hold_cycles: only for safe_state hold"),
            std::string::npos)
      << ErrorOf(t);
}

TEST(RequirementsTest, MissingFileIsAnError) {
  EXPECT_THROW(LoadRequirements("/nonexistent/req.yaml"), RequirementError);
}

}  // namespace
}  // namespace exo::validate
