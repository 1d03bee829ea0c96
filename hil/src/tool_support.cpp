#include "exo/hil/tool_support.hpp"

#include <sched.h>

#include <csignal>
#include <cstdlib>
#include <ctime>
#include <filesystem>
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
