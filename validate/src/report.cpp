#include "exo/validate/report.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

namespace exo::validate {
namespace {

std::string FaultText(const Requirement& r) {
  if (r.fault) return r.fault->spec;
  char buf[64];
  std::snprintf(buf, sizeof buf, "master %s@%g", std::string(ToString(*r.master)).c_str(),
                r.master_at_s);
  return buf;
}

/// Text for a Markdown table cell: '|' escaped.
std::string Cell(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

std::string Pad(const std::string& s, std::size_t w) {
  return s.size() >= w ? s : s + std::string(w - s.size(), ' ');
}

}  // namespace

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += ch;
    }
  }
  return out;
}

void WriteTable(std::ostream& out, const std::vector<CaseResult>& results) {
  std::size_t wid = 2;
  std::size_t wtitle = 5;
  for (const CaseResult& c : results) {
    wid = std::max(wid, c.requirement.id.size());
    wtitle = std::max(wtitle, std::min<std::size_t>(c.requirement.title.size(), 48));
  }
  out << Pad("id", wid) << "  " << Pad("title", wtitle) << "  verdict  measured | bound | reason\n";
  for (const CaseResult& c : results) {
    std::string title = c.requirement.title;
    if (title.size() > 48) title = title.substr(0, 45) + "...";
    out << Pad(c.requirement.id, wid) << "  " << Pad(title, wtitle) << "  "
        << Pad(std::string(ToString(c.verdict.outcome)), 7) << "  " << c.verdict.measured << " | "
        << c.verdict.bound << " | " << (c.verdict.reason.empty() ? "-" : c.verdict.reason);
    if (c.verdict.outcome == Outcome::kExpectedFail)
      out << " [pending: " << c.requirement.pending << "]";
    out << '\n';
  }
}

void WriteMarkdown(std::ostream& out, const std::vector<CaseResult>& results,
                   const std::string& requirements_file, const std::string& command) {
  int pass = 0;
  int fail = 0;
  int other = 0;
  for (const CaseResult& c : results) {
    if (c.verdict.outcome == Outcome::kPass) {
      ++pass;
    } else if (c.verdict.outcome == Outcome::kFail) {
      ++fail;
    } else {
      ++other;
    }
  }
  out << "# exo-validate report\n\n"
      << "Requirements: `" << requirements_file << "`  \nCommand: `" << command << "`  \n"
      << "Result: **" << (fail == 0 ? "PASS" : "FAIL") << "** (" << pass << " passed, " << fail
      << " failed, " << other << " pending or skipped)\n\n"
      << "| id | trace | title | fault | verdict | measured | bound | reason |\n"
      << "|---|---|---|---|---|---|---|---|\n";
  for (const CaseResult& c : results) {
    const Requirement& r = c.requirement;
    out << "| " << r.id << " | " << Cell(r.trace) << " | " << Cell(r.title) << " | `"
        << FaultText(r) << "` | " << ToString(c.verdict.outcome) << " | "
        << Cell(c.verdict.measured) << " | " << Cell(c.verdict.bound) << " | "
        << Cell(c.verdict.reason.empty() ? "-" : c.verdict.reason) << " |\n";
  }
  for (const CaseResult& c : results) {
    const Requirement& r = c.requirement;
    out << "\n## " << r.id << ": " << r.title << "\n\n"
        << "- trace: " << r.trace << "\n- scenario: `" << r.scenario << "`, seed " << r.seed
        << "\n- fault: `" << FaultText(r) << "`, onset SYNC " << c.verdict.onset_sync
        << ", deadline SYNC " << c.verdict.deadline_sync
        << "\n- required: " << ToString(r.reaction.safe_state) << ", " << c.verdict.bound
        << "\n- verdict: **" << ToString(c.verdict.outcome) << "**, measured " << c.verdict.measured
        << "\n";
    if (!r.pending.empty()) out << "- pending: " << r.pending << "\n";
    if (c.wall_s > 0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1f", c.wall_s);
      out << "- run: " << buf << " s wall, files in `" << c.run_dir << "/`\n";
    }
    for (const std::string& f : c.verdict.failures) out << "- failed: " << f << "\n";
    if (!c.verdict.drives.empty()) {
      // The drives on their own: the figures of issue 13 (time to standstill, excursion).
      const auto ms = [](const std::optional<double>& v) {
        if (!v) return std::string("-");
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.0f", *v);
        return std::string(buf);
      };
      out << "\n| joint | EMCY [ms] | out of Operation enabled [ms] | standstill [ms] | largest "
             "excursion [rad] | slip after standstill [rad] | last statusword |\n"
             "|---|---|---|---|---|---|---|\n";
      for (const DriveFigures& d : c.verdict.drives) {
        char exc[32];
        char slip[32];
        char sw[16];
        std::snprintf(exc, sizeof exc, "%.3f", d.excursion_rad);
        std::snprintf(slip, sizeof slip, "%.3f", d.slip_rad);
        std::snprintf(sw, sizeof sw, "0x%04X", d.final_statusword);
        out << "| " << d.joint << " | " << ms(d.emcy_ms) << " | " << ms(d.left_ms) << " | "
            << ms(d.standstill_ms) << " | " << exc << " | " << slip << " | " << sw << " |\n";
      }
    }
    if (!c.verdict.notes.empty()) {
      out << "\n<details><summary>per drive</summary>\n\n";
      for (const std::string& n : c.verdict.notes) out << "- " << n << "\n";
      out << "\n</details>\n";
    }
    if (!c.plot.empty()) out << "\n![" << r.id << "](" << c.run_dir << "/" << c.plot << ")\n";
  }
}

void WriteJUnit(std::ostream& out, const std::vector<CaseResult>& results,
                const std::string& suite_name) {
  int failures = 0;
  int skipped = 0;
  double total = 0;
  for (const CaseResult& c : results) {
    if (c.verdict.outcome == Outcome::kFail) ++failures;
    if (c.verdict.outcome == Outcome::kExpectedFail || c.verdict.outcome == Outcome::kSkipped) {
      ++skipped;
    }
    total += c.wall_s;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", total);
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<testsuites tests=\"" << results.size() << "\" failures=\"" << failures << "\">\n"
      << "  <testsuite name=\"" << XmlEscape(suite_name) << "\" tests=\"" << results.size()
      << "\" failures=\"" << failures << "\" errors=\"0\" skipped=\"" << skipped << "\" time=\""
      << buf << "\">\n";
  for (const CaseResult& c : results) {
    std::snprintf(buf, sizeof buf, "%.3f", c.wall_s);
    out << "    <testcase classname=\"" << XmlEscape(suite_name) << "\" name=\""
        << XmlEscape(c.requirement.id + " " + c.requirement.title) << "\" time=\"" << buf << "\"";
    const std::string text = "measured " + c.verdict.measured + "; bound " + c.verdict.bound;
    switch (c.verdict.outcome) {
      case Outcome::kPass:
        out << ">\n      <system-out>" << XmlEscape(text) << "</system-out>\n    </testcase>\n";
        break;
      case Outcome::kFail: {
        std::string all;
        for (const std::string& f : c.verdict.failures) all += f + "\n";
        out << ">\n      <failure message=\"" << XmlEscape(c.verdict.reason) << "\" type=\""
            << XmlEscape(c.requirement.trace) << "\">" << XmlEscape(all + text)
            << "</failure>\n    </testcase>\n";
        break;
      }
      case Outcome::kExpectedFail:
        out << ">\n      <skipped message=\""
            << XmlEscape("pending (" + c.requirement.pending + "): " + c.verdict.reason)
            << "\"/>\n    </testcase>\n";
        break;
      case Outcome::kSkipped:
        out << ">\n      <skipped message=\"" << XmlEscape(c.verdict.reason)
            << "\"/>\n    </testcase>\n";
        break;
    }
  }
  out << "  </testsuite>\n</testsuites>\n";
}

void WriteSeriesCsv(std::ostream& out, const CaseSeries& series, double period_s,
                    const Verdict& verdict, const Requirement& requirement) {
  out << "# id=" << requirement.id
      << "\n# onset_s=" << static_cast<double>(verdict.onset_sync) * period_s
      << "\n# deadline_s=" << static_cast<double>(verdict.deadline_sync) * period_s << "\n";
  if (requirement.reaction.max_torque_per_mille_after) {
    out << "# max_torque_per_mille=" << *requirement.reaction.max_torque_per_mille_after << "\n";
  }
  if (requirement.reaction.max_joint_speed_after) {
    out << "# max_joint_speed=" << *requirement.reaction.max_joint_speed_after << "\n";
  }
  out << "sync,t_s";
  for (const std::string& j : series.joints) out << ",tau_" << j;
  for (const std::string& j : series.joints) out << ",qd_" << j;
  out << '\n';
  for (std::size_t i = 0; i < series.sync.size(); ++i) {
    out << series.sync[i] << ',' << static_cast<double>(series.sync[i]) * period_s;
    for (const double v : series.torque_per_mille[i]) {
      out << ',';
      if (!std::isnan(v)) out << v;
    }
    for (const double v : series.speed_rad_s[i]) {
      out << ',';
      if (!std::isnan(v)) out << v;
    }
    out << '\n';
  }
}

void WriteDrivesCsv(std::ostream& out, const Verdict& verdict, const Requirement& requirement) {
  const Reaction& r = requirement.reaction;
  out << "# kind=drives\n# id=" << requirement.id << "\n";
  if (r.within_ms) out << "# within_ms=" << *r.within_ms << "\n";
  if (r.standstill_within_ms) out << "# standstill_within_ms=" << *r.standstill_within_ms << "\n";
  if (r.max_joint_speed_after) out << "# max_joint_speed=" << *r.max_joint_speed_after << "\n";
  out << "joint,t_ms,series,value\n";
  for (const DriveFigures& d : verdict.drives) {
    for (const auto& [t, v] : d.speed) out << d.joint << ',' << t << ",qd," << v << '\n';
    for (const auto& [t, v] : d.travel) out << d.joint << ',' << t << ",dq," << v << '\n';
  }
}

int ExitStatus(const std::vector<CaseResult>& results) {
  for (const CaseResult& c : results) {
    if (c.verdict.outcome == Outcome::kFail) return 1;
  }
  return 0;
}

}  // namespace exo::validate
