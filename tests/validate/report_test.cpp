#include "exo/validate/report.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace exo::validate {
namespace {

CaseResult Case(const std::string& id, Outcome o, const std::string& reason,
                const std::string& pending = {}) {
  CaseResult c;
  c.requirement.id = id;
  c.requirement.title = "title of " + id;
  c.requirement.trace = "docs/safety.md 3.3";
  c.requirement.fault = ParseSimFault("emcy:EL2@1.5");
  c.requirement.pending = pending;
  c.verdict.outcome = o;
  c.verdict.reason = reason;
  if (!reason.empty()) c.verdict.failures.push_back(reason);
  c.verdict.measured = "3 cycles; |tau| 0 per mille";
  c.verdict.bound = "<= 2 cycles";
  c.run_dir = id;
  return c;
}

TEST(ReportTest, JUnitHasOneTestcasePerRequirementWithTheReason) {
  const std::vector<CaseResult> r{Case("SR-1", Outcome::kPass, ""),
                                  Case("SR-2", Outcome::kFail, "too late: 3 > 2 & <bad>"),
                                  Case("SR-3", Outcome::kExpectedFail, "no standstill", "physics")};
  std::ostringstream out;
  WriteJUnit(out, r, "exo-validate default.yaml");
  const std::string x = out.str();
  EXPECT_NE(x.find("tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"1\""), std::string::npos)
      << x;
  EXPECT_NE(x.find("<failure message=\"too late: 3 &gt; 2 &amp; &lt;bad&gt;\""), std::string::npos)
      << x;
  EXPECT_NE(x.find("<skipped message=\"pending (physics): no standstill\"/>"), std::string::npos)
      << x;
  EXPECT_NE(x.find("name=\"SR-1 title of SR-1\""), std::string::npos) << x;
}

TEST(ReportTest, ExitStatusFailsOnlyOnAFailure) {
  EXPECT_EQ(
      ExitStatus({Case("SR-1", Outcome::kPass, ""), Case("SR-3", Outcome::kExpectedFail, "x", "p"),
                  Case("SR-4", Outcome::kSkipped, "master event")}),
      0);
  EXPECT_EQ(ExitStatus({Case("SR-1", Outcome::kPass, ""), Case("SR-2", Outcome::kFail, "x")}), 1);
}

TEST(ReportTest, MarkdownTableEscapesBarsAndLinksThePlot) {
  CaseResult c = Case("SR-2", Outcome::kFail, "too late");
  c.plot = "plot.png";
  std::ostringstream out;
  WriteMarkdown(out, {c}, "config/validation/default.yaml", "exo-validate --external");
  const std::string md = out.str();
  EXPECT_NE(md.find("Result: **FAIL** (0 passed, 1 failed, 0 pending or skipped)"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| FAIL | 3 cycles; \\|tau\\| 0 per mille | <= 2 cycles | too late |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("![SR-2](SR-2/plot.png)"), std::string::npos) << md;
}

TEST(ReportTest, SeriesCsvCarriesOnsetDeadlineAndBounds) {
  CaseResult c = Case("SR-1", Outcome::kPass, "");
  c.verdict.onset_sync = 121;
  c.verdict.deadline_sync = 123;
  c.requirement.reaction.max_torque_per_mille_after = 0;
  CaseSeries s;
  s.joints = {"SC1"};
  s.sync = {121};
  s.torque_per_mille = {{5}};
  s.speed_rad_s = {{std::numeric_limits<double>::quiet_NaN()}};
  std::ostringstream out;
  WriteSeriesCsv(out, s, 0.0125, c.verdict, c.requirement);
  EXPECT_EQ(out.str(),
            "# id=SR-1\n# onset_s=1.5125\n# deadline_s=1.5375\n# max_torque_per_mille=0\n"
            "sync,t_s,tau_SC1,qd_SC1\n121,1.5125,5,\n");
}

}  // namespace
}  // namespace exo::validate
