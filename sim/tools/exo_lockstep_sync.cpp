// exo-lockstep-sync: a trivial lock-step SYNC source for measuring exo-sim's real-time factor
// (scripts/bench-sim-rtf, docs/simulator.md "Real-time factor"). It is no CANopen master: it
// resets and starts the nodes by NMT, starts the F/T sensors, then sends SYNC, waits for the
// cycle's answers (a count of frames) and sends the next SYNC at once, N times, and prints
// simulated time / wall time. Raw SocketCAN, blocking (poll + recvmmsg), SCHED_BATCH; nothing
// else runs.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "exo/cli/tool_options.hpp"
#include "exo/hil/tool_support.hpp"

namespace {

constexpr exo::cli::ToolText kText{
    .name = "exo-lockstep-sync",
    .synopsis = R"(exo-lockstep-sync [--can IFACE] [--cycles N] [--warmup N] [--period-us T]
                         [--answers M] [--nodes N] [--sensor-ids LIST] [--timeout-ms MS])",
    .description =
        R"(A trivial lock-step SYNC source: NMT reset communication until nodes 1..N have booted (one
retry a second, 120 s at most), NMT start, start command 0x0B to each sensor command id, then
--warmup + --cycles cycles of: send SYNC (0x080, no data), wait until M frames came back (or
--timeout-ms), send the next. Prints the cycles, the wall time of the measured ones, the
simulated time (cycles x T) and the real-time factor (simulated / wall). Numbers are decimal,
0x hex or 0 octal.)",
    .footer =
        R"(exit status: 0 done; 1 the nodes did not boot, more than a tenth of the cycles timed out, or a
socket error; 2 bad usage.)",
    .column = 22,
};

/// --sensor-ids: comma-separated CAN ids 1..0x7FF (empty parts skipped). Throws
/// std::invalid_argument naming `option` (none: the validator's text).
std::vector<std::uint32_t> ParseSensorIds(const std::string& list, std::string_view option) {
  std::vector<std::uint32_t> ids;
  std::size_t at = 0;
  while (at <= list.size()) {
    const std::size_t comma = std::min(list.find(',', at), list.size());
    if (comma > at) {
      ids.push_back(static_cast<std::uint32_t>(
          exo::cli::ParseInteger(list.substr(at, comma - at), option, 1, 0x7FF, 0)));
    }
    at = comma + 1;
  }
  return ids;
}

class RawCan {
 public:
  explicit RawCan(const std::string& iface) {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd_ < 0)
      throw std::runtime_error(std::string("socket: ") + std::generic_category().message(errno));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(::if_nametoindex(iface.c_str()));
    if (addr.can_ifindex == 0 ||
        ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {  // NOLINT
      const int error = errno;
      ::close(fd_);  // the destructor does not run for a constructor that throws
      throw std::runtime_error(iface + ": " + std::generic_category().message(error));
    }
  }
  ~RawCan() { ::close(fd_); }
  RawCan(const RawCan&) = delete;
  RawCan& operator=(const RawCan&) = delete;

  void Send(std::uint32_t id, std::initializer_list<std::uint8_t> data) const {
    can_frame f{};
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), f.data);
    while (::write(fd_, &f, sizeof f) != static_cast<ssize_t>(sizeof f)) {
      if (errno != ENOBUFS && errno != EAGAIN && errno != EINTR) {
        throw std::runtime_error(std::string("write: ") + std::generic_category().message(errno));
      }
      ::usleep(100);
    }
  }
  /// Waits up to `timeout_ms` for frames and takes what is queued, up to out.size(), with one
  /// recvmmsg. @returns the frames taken, 0 on timeout.
  template <std::size_t N>
  std::size_t ReceiveSome(std::array<can_frame, N>& out, int timeout_ms) const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return 0;
    std::array<iovec, N> iov{};
    std::array<mmsghdr, N> msg{};
    for (std::size_t i = 0; i < N; ++i) {
      iov[i] = iovec{&out[i], sizeof(can_frame)};
      msg[i].msg_hdr.msg_iov = &iov[i];
      msg[i].msg_hdr.msg_iovlen = 1;
    }
    const int n = ::recvmmsg(fd_, msg.data(), N, MSG_DONTWAIT, nullptr);
    return n > 0 ? static_cast<std::size_t>(n) : 0;
  }
  /// Waits up to `timeout_ms` for a frame. @returns false on timeout.
  bool Receive(can_frame& f, int timeout_ms) const {
    pollfd p{fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, timeout_ms);
    if (n <= 0) return false;
    return ::read(fd_, &f, sizeof f) == static_cast<ssize_t>(sizeof f);
  }

 private:
  int fd_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  std::string iface = "vcan0";
  long cycles = 1000;
  long warmup = 20;
  long period_us = 12500;
  long answers = 24;
  long nodes = 9;
  long timeout_ms = 2000;
  std::vector<std::uint32_t> sensors{0xF0, 0xE6, 0xEC};
  try {
    namespace cli = exo::cli;
    const std::unique_ptr<CLI::App> app = cli::MakeApp(kText);
    app->add_option("--can", iface, "interface; default vcan0")->type_name("IFACE");
    app->add_option("--cycles", cycles, "measured cycles; default 1000")
        ->type_name("N")
        ->transform(cli::IntegerIn(1, 100'000'000, 0));
    app->add_option("--warmup", warmup, "cycles before the clock starts; default 20")
        ->type_name("N")
        ->transform(cli::IntegerIn(0, 1'000'000, 0));
    app->add_option("--period-us", period_us, "exo-sim's cycle_period_us; default 12500")
        ->type_name("T")
        ->transform(cli::IntegerIn(100, 1'000'000, 0));
    app->add_option("--answers", answers,
                    "frames that end a cycle; default 24 (TPDO1 + TPDO2 of 9 drives, 2 frames\n"
                    "of 3 sensors)")
        ->type_name("M")
        ->transform(cli::IntegerIn(0, 1000, 0));
    app->add_option("--nodes", nodes, "drives to wait for (node ids 1..N); default 9")
        ->type_name("N")
        ->transform(cli::IntegerIn(0, 127, 0));
    app->add_option_function<std::string>(
           "--sensor-ids",
           [&sensors](const std::string& list) { sensors = ParseSensorIds(list, "--sensor-ids"); },
           "comma-separated sensor command ids; default 0xF0,0xE6,0xEC")
        ->type_name("LIST")
        ->check(cli::Checked([](const std::string& list) { (void)ParseSensorIds(list, ""); }));
    app->add_option("--timeout-ms", timeout_ms,
                    "longest wait for one cycle's answers; default 2000")
        ->type_name("MS")
        ->transform(cli::IntegerIn(1, 600'000, 0));
    if (const std::optional<int> status = cli::Parse(*app, argc, argv)) return *status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exo-lockstep-sync: %s\n", e.what());
    return 2;
  }

  try {
    const RawCan can(iface);
    can_frame f{};
    // Boot: NMT reset communication (all nodes) until every node's boot-up came.
    std::set<std::uint32_t> booted;
    for (int attempt = 0; attempt < 120 && static_cast<long>(booted.size()) < nodes; ++attempt) {
      booted.clear();
      can.Send(0x000, {0x82, 0x00});
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
      while (static_cast<long>(booted.size()) < nodes && std::chrono::steady_clock::now() < until) {
        if (!can.Receive(f, 100)) continue;
        const std::uint32_t id = f.can_id & CAN_SFF_MASK;
        if (id > 0x700 && id <= 0x700U + static_cast<std::uint32_t>(nodes) && f.len == 1 &&
            f.data[0] == 0x00) {
          booted.insert(id);
        }
      }
    }
    if (static_cast<long>(booted.size()) < nodes) {
      std::fprintf(stderr, "exo-lockstep-sync: only %zu of %ld nodes booted\n", booted.size(),
                   nodes);
      return 1;
    }
    can.Send(0x000, {0x01, 0x00});  // NMT start all
    for (const std::uint32_t id : sensors) can.Send(id, {0x0B, 0, 0, 0, 0, 0, 0, 0});
    ::usleep(200'000);
    while (can.Receive(f, 0)) {
    }

    // As exo-controller in lock-step: SCHED_BATCH, one wake-up per cycle (docs/simulator.md).
    const std::string why = exo::hil::tool::UseBatchScheduling();
    if (!why.empty())
      std::fprintf(stderr, "exo-lockstep-sync: note: SCHED_BATCH refused (%s)\n", why.c_str());
    long timeouts = 0;
    std::uint64_t frames = 0;
    std::chrono::steady_clock::time_point t0;
    std::array<can_frame, 64> batch{};
    for (long c = 0; c < warmup + cycles; ++c) {
      if (c == warmup) t0 = std::chrono::steady_clock::now();
      can.Send(0x080, {});
      long got = 0;
      // The first wait takes the whole timeout; a cycle whose frames come in parts reads the
      // clock for the rest.
      std::chrono::steady_clock::time_point until{};
      for (bool first = true; got < answers; first = false) {
        long left = timeout_ms;
        if (!first) {
          if (until == std::chrono::steady_clock::time_point{}) {
            until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
          }
          left = std::chrono::duration_cast<std::chrono::milliseconds>(
                     until - std::chrono::steady_clock::now())
                     .count();
        }
        const std::size_t n =
            left < 0 ? 0 : can.ReceiveSome(batch, static_cast<int>(std::max<long>(left, 1)));
        if (n == 0) {
          ++timeouts;
          break;
        }
        for (std::size_t i = 0; i < n; ++i) {
          if ((batch[i].can_id & CAN_ERR_FLAG) == 0) ++got;
        }
      }
      if (c >= warmup) frames += static_cast<std::uint64_t>(got);
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double sim = static_cast<double>(cycles) * static_cast<double>(period_us) * 1e-6;
    std::printf(
        "cycles %ld, period %.3f ms, wall %.3f s, simulated %.3f s, real-time factor %.3f, "
        "%.1f us per cycle, %" PRIu64 " frames, %ld timeouts\n",
        cycles, static_cast<double>(period_us) * 1e-3, wall, sim, sim / wall,
        wall / static_cast<double>(cycles) * 1e6, frames, timeouts);
    return timeouts > cycles / 10 ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exo-lockstep-sync: %s\n", e.what());
    return 1;
  }
}
