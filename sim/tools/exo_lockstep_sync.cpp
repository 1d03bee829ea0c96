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
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "exo/hil/tool_support.hpp"

namespace {

constexpr std::string_view kUsage =
    R"(usage: exo-lockstep-sync [--can IFACE] [--cycles N] [--warmup N] [--period-us T]
                         [--answers M] [--nodes N] [--sensor-ids LIST] [--timeout-ms MS]

A trivial lock-step SYNC source: NMT reset communication until nodes 1..N have booted (one
retry a second, 120 s at most), NMT start, start command 0x0B to each sensor command id, then
--warmup + --cycles cycles of: send SYNC (0x080, no data), wait until M frames came back (or
--timeout-ms), send the next. Prints the cycles, the wall time of the measured ones, the
simulated time (cycles x T) and the real-time factor (simulated / wall).

options:
  --can IFACE         interface; default vcan0
  --cycles N          measured cycles; default 1000
  --warmup N          cycles before the clock starts; default 20
  --period-us T       exo-sim's cycle_period_us; default 12500
  --answers M         frames that end a cycle; default 24 (TPDO1 + TPDO2 of 9 drives, 2 frames
                      of 3 sensors)
  --nodes N           drives to wait for (node ids 1..N); default 9
  --sensor-ids LIST   comma-separated sensor command ids; default 0xF0,0xE6,0xEC
  --timeout-ms MS     longest wait for one cycle's answers; default 2000
)";

long Number(const std::string& text, const std::string& option, long lo, long hi) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || v < lo || v > hi) {
    throw std::invalid_argument(option + ": expected an integer in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "], got '" + text + "'");
  }
  return v;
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
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::fputs(kUsage.data(), stdout);
        return 0;
      }
      if (a == "--can") {
        iface = value();
      } else if (a == "--cycles") {
        cycles = Number(value(), a, 1, 100'000'000);
      } else if (a == "--warmup") {
        warmup = Number(value(), a, 0, 1'000'000);
      } else if (a == "--period-us") {
        period_us = Number(value(), a, 100, 1'000'000);
      } else if (a == "--answers") {
        answers = Number(value(), a, 0, 1000);
      } else if (a == "--nodes") {
        nodes = Number(value(), a, 0, 127);
      } else if (a == "--timeout-ms") {
        timeout_ms = Number(value(), a, 1, 600'000);
      } else if (a == "--sensor-ids") {
        sensors.clear();
        std::string list = value();
        std::size_t at = 0;
        while (at <= list.size()) {
          const std::size_t comma = std::min(list.find(',', at), list.size());
          if (comma > at) {
            sensors.push_back(
                static_cast<std::uint32_t>(Number(list.substr(at, comma - at), a, 1, 0x7FF)));
          }
          at = comma + 1;
        }
      } else {
        throw std::invalid_argument("unknown option '" + a + "'");
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exo-lockstep-sync: %s\n\n%s", e.what(), kUsage.data());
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
