#pragma once
/// @file
/// The command-line conventions every exohil tool shares, on CLI11: the CLI::App with the
/// project's settings and help layout (MakeApp), the parse with each tool's exit status for bad
/// usage (Parse), the parsers and CLI11 validators of the project's value kinds (interface
/// lists, node lists, bounded integers and numbers, hex) and the options built on them.
///
/// Messages name the option and what was expected: "--nodes: '0' is not a node id 1..127 or a
/// range like 5-9", "--cycle-us: '12.5' is not an integer in 1..255000". A value parser given
/// an empty `option` leaves the "OPTION: " part out: that is the text a validator returns, and
/// CLI11 puts the option's name in front of it.
///
/// Tools only: no installed exohil library includes this header (docs/architecture.md).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace exo::cli {

/// Parses "vcan0,vcan1" into interface names, in order. Throws std::invalid_argument naming
/// `option` for an empty name or an empty list.
std::vector<std::string> ParseInterfaceList(std::string_view text, std::string_view option);

/// Parses "1,2,5-9" into node ids 1..127, in the order given, without duplicates.
/// Throws std::invalid_argument naming `option` and the bad part.
std::vector<std::uint8_t> ParseNodeList(std::string_view text, std::string_view option);

/// Parses the whole of `text` as an integer within [lo, hi]: base 10; 16 for hex digits without
/// a prefix; 0 for C's prefixes (0x hex, a leading 0 octal, else decimal). A '-' sign only
/// passes when lo < 0. Throws std::invalid_argument naming `option`, the text and the range (no
/// partial parse: "12.5" or "70000" for a 16-bit option are errors, not 12 / 4464).
std::int64_t ParseInteger(std::string_view text, std::string_view option, std::int64_t lo,
                          std::int64_t hi, int base = 10);
/// Parses the whole of `text` as a finite decimal number within [lo, hi]. Throws
/// std::invalid_argument naming `option`, the text and the range.
double ParseNumber(std::string_view text, std::string_view option, double lo, double hi);

/// A CLI11 validator from a check that throws (std::invalid_argument, or any std::exception)
/// with the reason, without "OPTION: " (CLI11 adds it): how a tool checks a value kind of its
/// own (a fault spec).
CLI::Validator Checked(std::function<void(const std::string&)> check);

/// Validators of the value kinds (for Option::check), with ParseInterfaceList's and
/// ParseNodeList's messages.
CLI::Validator InterfaceList();
CLI::Validator NodeList();
/// A transform (Option::transform): refuses what ParseInteger refuses and rewrites the value in
/// decimal, so that CLI11's own conversion (strtoll with base 0, "012" octal) reads the number
/// ParseInteger read.
CLI::Validator IntegerIn(std::int64_t lo, std::int64_t hi, int base = 10);
/// IntegerIn(lo, hi, 16): hex digits without a prefix ("2310").
CLI::Validator HexIn(std::int64_t lo, std::int64_t hi);
/// A transform: refuses what ParseNumber refuses and rewrites the value exactly (hex float), so
/// that CLI11's conversion gives the double ParseNumber read.
CLI::Validator NumberIn(double lo, double hi);
/// One of `choices`: "expected batch or normal, got 'x'".
CLI::Validator OneOf(std::vector<std::string> choices);

/// `name` LIST: `out` becomes ParseInterfaceList of the (last) value.
CLI::Option* AddInterfaceList(CLI::App& app, const std::string& name, std::vector<std::string>& out,
                              const std::string& description);
/// `name` LIST: `out` becomes ParseNodeList of the (last) value.
CLI::Option* AddNodeList(CLI::App& app, const std::string& name, std::vector<std::uint8_t>& out,
                         const std::string& description);
/// Makes a vector option repeatable: one value per occurrence ("--fault A --fault B"), all kept.
CLI::Option* Repeatable(CLI::Option* option);

/// What a tool's --help says: `synopsis` (after "usage: "; continuation lines as written),
/// `description` (paragraphs), then the options with their descriptions, then `footer` (the exit
/// statuses). `column` is where the option descriptions start.
struct ToolText {
  std::string_view name;
  std::string_view synopsis;
  std::string_view description;
  std::string_view footer;
  std::size_t column = 22;
};

/// A CLI::App with the project's settings: -h/--help ("this text", exit 0), the help layout of
/// ToolText, options under "options:", an option given twice keeps its last value (a repeatable
/// one keeps all, Repeatable), no config file, no abbreviations.
std::unique_ptr<CLI::App> MakeApp(const ToolText& text);

/// The message for a usage error, in the project's words where CLI11's differ: "--scenario NAME
/// is required", "unknown option '--x'", "--hold needs a value"; else CLI11's (which names the
/// option: "--cycles excludes --duration", a validator's "--nodes: ...").
std::string UsageMessage(const CLI::App& app, const CLI::Error& error);

/// Parses argv into the options of `app`. @returns nothing when the tool goes on; 0 after
/// --help (the help on standard output); `usage_status` after a usage error, with
/// "NAME: message", the synopsis and a pointer to --help on standard error.
std::optional<int> Parse(CLI::App& app, int argc, const char* const* argv, int usage_status = 2);

}  // namespace exo::cli
