// Fuzz target: the candump text reader (exo/hil/candump_log.hpp), what exo-candecode,
// exo-candiff, exo-validate and the tests read every bus log with. The input is a log. Skip mode
// must account for every line; strict mode must throw CandumpParseError naming the source
// exactly when skip mode found a corrupt line; every record read must be a valid frame that
// formats to a line reading back to the same record.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <sstream>
#include <string>

#include "exo/hil/candump_log.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTarget = "candump";
constexpr const char* kSource = "fuzz.log";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::hil;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream skip_in(text);
  const CandumpLog log = ReadCandumpLog(skip_in, kSource, CorruptLine::kSkip);
  for (const CandumpRecord& record : log.records) {
    if (!record.frame.Valid()) exo::fuzz::Fail(kTarget, "read an invalid frame");
    const std::string line = FormatCandumpLine(record);
    CandumpRecord back;
    const std::string reason = ParseCandumpLine(line, back);
    if (!reason.empty()) {
      std::string what = "own line rejected: ";
      what += reason;
      what += ": ";
      what += line;
      exo::fuzz::Fail(kTarget, what);
    }
    if (!(back == record)) exo::fuzz::Fail(kTarget, "line reads back differently: " + line);
  }
  std::istringstream strict_in(text);
  try {
    (void)ReadCandumpLog(strict_in, kSource, CorruptLine::kThrow);
    if (!log.errors.empty()) exo::fuzz::Fail(kTarget, "strict read accepted a corrupt line");
  } catch (const CandumpParseError& e) {
    exo::fuzz::CheckNamesSource(kTarget, e, kSource);
    if (log.errors.empty() || e.error().line != log.errors.front().line) {
      exo::fuzz::Fail(kTarget, std::string("strict and skip reads disagree: ") + e.what());
    }
  } catch (const std::exception& e) {
    exo::fuzz::Undocumented(kTarget, e);
  }
  return 0;
}
