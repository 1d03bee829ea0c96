#include "exo/hil/tool_support.hpp"

#include <sched.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>

#ifndef EXO_SOURCE_CONFIG_DIR
#define EXO_SOURCE_CONFIG_DIR "config"
#endif

namespace exo::hil::tool {
namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int sig) { g_stop_signal = sig; }

std::int64_t ClockNs(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

std::int64_t MonotonicNs() noexcept { return ClockNs(CLOCK_MONOTONIC); }
std::int64_t WallNs() noexcept { return ClockNs(CLOCK_REALTIME); }

std::string UseBatchScheduling() {
  sched_param p{};
  p.sched_priority = 0;
  if (::sched_setscheduler(0, SCHED_BATCH, &p) != 0) return std::generic_category().message(errno);
  return {};
}

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = &OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() noexcept { return g_stop_signal != 0; }
int StopSignal() noexcept { return g_stop_signal; }

std::vector<std::uint8_t> ParseNodeList(std::string_view text, std::string_view option) {
  std::vector<std::uint8_t> nodes;
  const auto fail = [&](std::string_view part) {
    throw std::invalid_argument(std::string(option) + ": '" + std::string(part) +
                                "' is not a node id 1..127 or a range like 5-9");
  };
  const auto number = [&](std::string_view s) {
    if (s.empty() || s.size() > 3) fail(s);
    int v = 0;
    for (const char c : s) {
      if (c < '0' || c > '9') fail(s);
      v = v * 10 + (c - '0');
    }
    if (v < 1 || v > 127) fail(s);
    return static_cast<std::uint8_t>(v);
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view part = text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::size_t dash = part.find('-');
    const std::uint8_t lo = number(part.substr(0, dash));
    const std::uint8_t hi = dash == std::string_view::npos ? lo : number(part.substr(dash + 1));
    if (hi < lo) fail(part);
    for (unsigned n = lo; n <= hi; ++n) {
      const auto id = static_cast<std::uint8_t>(n);
      bool seen = false;
      for (const std::uint8_t x : nodes) seen = seen || x == id;
      if (seen) {
        throw std::invalid_argument(std::string(option) + ": node " + std::to_string(n) +
                                    " listed twice");
      }
      nodes.push_back(id);
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return nodes;
}

std::uint64_t ParseInteger(std::string_view text, std::string_view option, std::uint64_t lo,
                           std::uint64_t hi, int base) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v, base);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || v < lo || v > hi) {
    std::ostringstream msg;
    msg << option << ": '" << text << "' is not " << (base == 16 ? "a hex integer" : "an integer")
        << " in ";
    if (base == 16) msg << std::hex << std::uppercase;
    msg << lo << ".." << hi;
    throw std::invalid_argument(msg.str());
  }
  return v;
}

double ParseNumber(std::string_view text, std::string_view option, double lo, double hi) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v) ||
      v < lo || v > hi) {
    std::ostringstream msg;
    msg << option << ": '" << text << "' is not a number in " << lo << ".." << hi;
    throw std::invalid_argument(msg.str());
  }
  return v;
}

std::vector<DriveEntry> SelectDrives(const BusMap& map, std::string_view bus,
                                     std::span<const std::uint8_t> nodes,
                                     const std::string& source) {
  for (const std::uint8_t n : nodes) {
    if (map.FindDrive(n, bus) == nullptr) {
      throw std::invalid_argument("--nodes: node " + std::to_string(n) + " is not a drive on " +
                                  std::string(bus) + " in " + source);
    }
  }
  std::vector<DriveEntry> out;
  for (const DriveEntry& d : map.drives) {
    if (d.bus != bus) continue;
    bool wanted = nodes.empty();
    for (const std::uint8_t n : nodes) wanted = wanted || n == d.node;
    if (wanted) out.push_back(d);
  }
  if (out.empty()) {
    throw std::invalid_argument(source + " has no drive on bus '" + std::string(bus) + "'");
  }
  return out;
}

std::string ArgCursor::Value() {
  if (i_ + 1 >= argc_) throw std::invalid_argument(std::string(Arg()) + " needs a value");
  return argv_[++i_];
}

std::vector<std::string> ParseInterfaceList(std::string_view text, std::string_view option) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    if (comma == start) {
      throw std::invalid_argument(std::string(option) + ": empty interface name in '" +
                                  std::string(text) + "'");
    }
    out.emplace_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

std::filesystem::path ConfigDir() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): read once at start-up, before any thread exists.
  if (const char* env = std::getenv("EXO_CONFIG_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  // An installed tool (PREFIX/bin/exo-...) uses the configuration installed beside it.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    std::filesystem::path installed =
        exe.parent_path().parent_path() / "share" / "exohil" / "config";
    if (std::filesystem::is_directory(installed, ec)) return installed;
  }
  return EXO_SOURCE_CONFIG_DIR;
}

}  // namespace exo::hil::tool
