#pragma once
/// @file
/// exo-validate's outputs: the terminal table, the Markdown report, the JUnit XML file and the
/// per-case CSV the plot script (scripts/plot_validation.py) reads.

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "exo/validate/judge.hpp"
#include "exo/validate/requirements.hpp"

namespace exo::validate {

/// One judged requirement with what the report needs.
struct CaseResult {
  Requirement requirement;
  Verdict verdict;
  std::string run_dir;  ///< the case's folder (bus log, CSV, plot), relative to the report
  std::string plot;     ///< the plot's file name in run_dir, empty when none was made
  double wall_s = 0;    ///< wall time of the run [s]
};

/// The pass/fail table: id, title, verdict, measured, bound, reason (one line per case).
void WriteTable(std::ostream& out, const std::vector<CaseResult>& results);

/// The Markdown report: the command, the table, then per case its fault, reaction, per-drive
/// notes, failures and the plot.
void WriteMarkdown(std::ostream& out, const std::vector<CaseResult>& results,
                   const std::string& requirements_file, const std::string& command);

/// JUnit XML: one testsuite, one testcase per requirement (classname = the requirement file,
/// name = "ID title"); a failure's message is the reason; pending failures and skipped cases
/// are <skipped/> with the reason.
void WriteJUnit(std::ostream& out, const std::vector<CaseResult>& results,
                const std::string& suite_name);

/// The CSV of a case's series: sync,t_s,tau_<joint>...,qd_<joint>... (per mille, rad/s) after
/// two comment lines "# onset_s=..." and "# deadline_s=...".
void WriteSeriesCsv(std::ostream& out, const CaseSeries& series, double period_s,
                    const Verdict& verdict, const Requirement& requirement);

/// The CSV of a `by: drives` case: "# kind=drives", the deadlines, then joint,t_ms,series,value
/// rows (series qd: |velocity actual| [rad/s]; dq: q - q(onset) [rad]; t_ms after the onset).
void WriteDrivesCsv(std::ostream& out, const Verdict& verdict, const Requirement& requirement);

/// Text with &, <, >, " escaped for XML.
std::string XmlEscape(const std::string& text);

/// 0 when every case passed (XFAIL and SKIP do not fail), else 1.
int ExitStatus(const std::vector<CaseResult>& results);

}  // namespace exo::validate
