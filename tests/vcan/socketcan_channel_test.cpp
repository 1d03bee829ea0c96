// SocketCanChannel on real SocketCAN. Runs as a whole inside one scripts/vcan-run (see
// CMakeLists.txt), which provides vcan0..vcan3, up, with the kernel's default vcan MTU of 72
// (CAN FD capable). Tests that change interface state (vcan3 down/up) need root and `ip`, which
// the User-Mode Linux guest always has; natively without root they are skipped.
#include "exo/hil/socketcan_channel.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "allocation_counter.hpp"

namespace exo::hil {
namespace {

using namespace std::chrono_literals;

static_assert(!std::is_copy_constructible_v<SocketCanChannel> &&
              !std::is_move_constructible_v<SocketCanChannel> &&
              !std::is_copy_assignable_v<SocketCanChannel> &&
              !std::is_move_assignable_v<SocketCanChannel>);

std::int64_t SystemNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Takes the next frame, waiting up to `timeout` for one.
bool ReceiveWithin(CanChannel& ch, ReceivedFrame& rf, std::chrono::nanoseconds timeout = 1s) {
  if (ch.Receive(rf)) return true;
  return ch.Wait(timeout) && ch.Receive(rf);
}

/// True when nothing arrives within `quiet` (vcan delivers synchronously within the sender's
/// send(); 50 ms is >100x the ~0.35 ms round trip measured in UML).
bool NothingArrives(CanChannel& ch, std::chrono::nanoseconds quiet = 50ms) {
  ReceivedFrame rf;
  return !ReceiveWithin(ch, rf, quiet);
}

bool Root() { return ::geteuid() == 0; }

std::string ErrnoText(int err) { return std::generic_category().message(err); }

/// Runs a shell command (test set-up only). @returns true when it exited with status 0.
bool Shell(const std::string& cmd) {
  return std::system(cmd.c_str()) == 0;  // NOLINT(concurrency-mt-unsafe): single-threaded here
}

/// Runs `ip link set dev IFACE up|down`. @returns true on success.
bool SetLink(const std::string& iface, bool up) {
  return Shell("ip link set dev " + iface + (up ? " up" : " down"));
}

/// A bare CAN_RAW socket, independent of SocketCanChannel, to inject frames the channel cannot
/// send itself (error frames, odd lengths).
class RawSocket {
 public:
  explicit RawSocket(const char* iface) : fd_(::socket(PF_CAN, SOCK_RAW, CAN_RAW)) {
    if (fd_ < 0) throw std::runtime_error("socket(PF_CAN) failed");
    const int on = 1;
    ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(::if_nametoindex(iface));
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      throw std::runtime_error(std::string("bind ") + iface + ": " + ErrnoText(errno));
    }
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  ~RawSocket() { ::close(fd_); }
  /// Writes `size` bytes of `f` (CAN_MTU or CANFD_MTU). @returns write()'s result.
  ssize_t Write(const canfd_frame& f, std::size_t size) const { return ::write(fd_, &f, size); }

 private:
  int fd_;
};

CanFrame Fd(std::uint32_t id, std::size_t len, std::uint8_t flags, bool ext = false) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.fd = true;
  f.fd_flags = flags;
  f.len = static_cast<std::uint8_t>(len);
  for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

// ---- conversion against the kernel layout of linux/can.h ----------------------------------

TEST(SocketCanConversionTest, ClassicFramesMapToStructCanFrame) {
  canfd_frame k{};
  ASSERT_EQ(socketcan::ToKernel(CanFrame::Classic(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), k), CAN_MTU);
  EXPECT_EQ(k.can_id, 0x123U);
  EXPECT_EQ(k.len, 4);
  EXPECT_EQ(k.flags, 0);  // can_frame.__pad
  EXPECT_EQ(std::vector<std::uint8_t>(k.data, k.data + 8),
            (std::vector<std::uint8_t>{0xDE, 0xAD, 0xBE, 0xEF, 0, 0, 0, 0}));
  ASSERT_EQ(socketcan::ToKernel(CanFrame::Classic(0x1ABCDEF0, {1}), k), CAN_MTU);
  EXPECT_EQ(k.can_id, 0x9ABCDEF0U);  // CAN_EFF_FLAG | id
  ASSERT_EQ(socketcan::ToKernel(CanFrame::Classic(0x5, {1}, true), k), CAN_MTU);
  EXPECT_EQ(k.can_id, 0x80000005U);
  ASSERT_EQ(socketcan::ToKernel(CanFrame::Remote(0x321, 4), k), CAN_MTU);
  EXPECT_EQ(k.can_id, 0x40000321U);  // CAN_RTR_FLAG | id
  EXPECT_EQ(k.len, 4);
  ASSERT_EQ(socketcan::ToKernel(CanFrame::Remote(0x18FF0001, 0), k), CAN_MTU);
  EXPECT_EQ(k.can_id, 0xD8FF0001U);  // EFF | RTR | id
}

TEST(SocketCanConversionTest, FdFramesMapToStructCanfdFrame) {
  canfd_frame k{};
  ASSERT_EQ(socketcan::ToKernel(Fd(0x7FF, 64, kCanFdBrs), k), CANFD_MTU);
  EXPECT_EQ(k.can_id, 0x7FFU);
  EXPECT_EQ(k.len, 64);
  EXPECT_EQ(k.flags, CANFD_BRS | CANFD_FDF);
  EXPECT_EQ(k.data[63], 0xA0 + 63);
  ASSERT_EQ(socketcan::ToKernel(Fd(0x10000, 12, kCanFdBrs | kCanFdEsi, true), k), CANFD_MTU);
  EXPECT_EQ(k.can_id, 0x80010000U);
  EXPECT_EQ(k.flags, CANFD_BRS | CANFD_ESI | CANFD_FDF);
}

TEST(SocketCanConversionTest, InvalidAndErrorFramesAreNotConverted) {
  canfd_frame k{};
  CanFrame bad = CanFrame::Classic(0x123, {1});
  bad.id = 0x800;  // 12 bits without the extended flag
  EXPECT_EQ(socketcan::ToKernel(bad, k), 0U);
  CanFrame long_classic = CanFrame::Classic(0x123, {1});
  long_classic.len = 9;
  EXPECT_EQ(socketcan::ToKernel(long_classic, k), 0U);
  EXPECT_EQ(socketcan::ToKernel(Fd(0x123, 13, 0), k), 0U);  // 13 is no FD length
  CanFrame err;
  err.error = true;
  err.id = can_err::kBusOff;
  err.len = 8;
  EXPECT_EQ(socketcan::ToKernel(err, k), 0U);
}

TEST(SocketCanConversionTest, KernelFramesMapBack) {
  canfd_frame k{};
  CanFrame f;
  k.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  k.len = 8;
  k.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  ASSERT_TRUE(socketcan::FromKernel(k, CAN_MTU, f));
  EXPECT_TRUE(f.error);
  EXPECT_EQ(f.id, CAN_ERR_CRTL);
  EXPECT_EQ(f.data[1], CAN_ERR_CRTL_TX_PASSIVE);
  EXPECT_TRUE(f.Valid());

  k = canfd_frame{};
  k.can_id = CAN_RTR_FLAG | 0x7FF;
  k.len = 3;
  k.data[0] = 0x55;  // garbage a remote frame does not carry
  ASSERT_TRUE(socketcan::FromKernel(k, CAN_MTU, f));
  EXPECT_EQ(f, CanFrame::Remote(0x7FF, 3));

  k = canfd_frame{};
  k.can_id = 0x123;
  k.len = 13;  // no DLC says 13: a controller sends 16, the last three zero
  k.flags = CANFD_BRS | CANFD_FDF;
  std::memset(k.data, 0x11, 13);
  ASSERT_TRUE(socketcan::FromKernel(k, CANFD_MTU, f));
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.len, 16);
  EXPECT_EQ(f.fd_flags, kCanFdBrs);
  EXPECT_EQ(f.data[12], 0x11);
  EXPECT_EQ(f.data[13], 0);
  EXPECT_TRUE(f.Valid());

  EXPECT_FALSE(socketcan::FromKernel(k, 20, f));
}

TEST(SocketCanConversionTest, FiltersCarryTheInvertFlag) {
  const can_filter k = socketcan::ToKernel(CanFilter{0x123, 0x7FF, true});
  EXPECT_EQ(k.can_id, 0x123U | CAN_INV_FILTER);
  EXPECT_EQ(k.can_mask, 0x7FFU);
  const can_filter e = socketcan::ToKernel(CanFilter::Exact(0x581));
  EXPECT_EQ(e.can_id, 0x581U);
  EXPECT_EQ(e.can_mask, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
}

// ---- open ---------------------------------------------------------------------------------

TEST(SocketCanChannelTest, OpenFailsNamingTheInterface) {
  try {
    SocketCanChannel ch("vcan99");
    FAIL() << "opened vcan99";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("vcan99"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(ErrnoText(ENODEV)), std::string::npos) << e.what();
  }
  try {
    SocketCanChannel ch("lo");
    FAIL() << "opened lo";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lo: not a CAN interface"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SocketCanChannel("an-interface-name-too-long"), std::runtime_error);
}

TEST(SocketCanChannelTest, OpensWithNameIndexAndMtu) {
  SocketCanChannel ch("vcan0");
  EXPECT_EQ(ch.Name(), "vcan0");
  EXPECT_EQ(ch.InterfaceIndex(), static_cast<int>(::if_nametoindex("vcan0")));
  EXPECT_TRUE(ch.Mtu() == static_cast<int>(CAN_MTU) || ch.Mtu() == static_cast<int>(CANFD_MTU));
  EXPECT_EQ(ch.State(), BusState::kErrorActive);
  EXPECT_EQ(ch.Stats().tx_frames, 0U);
}

// ---- data path ----------------------------------------------------------------------------

TEST(SocketCanChannelTest, RoundTripsClassicExtendedAndRemoteFrames) {
  boost::asio::io_context io;
  SocketCanChannel a(io, "vcan0");
  SocketCanChannel b(io, "vcan0");
  const std::vector<CanFrame> frames = {
      CanFrame::Classic(0x123, {0xDE, 0xAD, 0xBE, 0xEF}),
      CanFrame::Classic(0x1ABCDEF0, {1, 2, 3, 4, 5, 6, 7, 8}),
      CanFrame::Classic(0x005, {0xFF}, true),  // extended although it fits 11 bits
      CanFrame::Classic(0x7FF, {}),
      CanFrame::Classic(0x000, {0, 0, 0, 0, 0, 0, 0, 0}),
      CanFrame::Remote(0x321, 4),
      CanFrame::Remote(0x18FF0001, 0),
  };
  for (const CanFrame& f : frames) ASSERT_EQ(a.Send(f), SendStatus::kOk);
  for (const CanFrame& f : frames) {
    ReceivedFrame rf;
    ASSERT_TRUE(ReceiveWithin(b, rf));
    EXPECT_EQ(rf.frame, f);
  }
  EXPECT_TRUE(NothingArrives(b));
  EXPECT_TRUE(NothingArrives(a)) << "the sender must not see its own frames by default";
  EXPECT_EQ(a.Stats().tx_frames, frames.size());
  EXPECT_EQ(b.Stats().rx_frames, frames.size());
  EXPECT_EQ(b.Stats().rx_dropped, 0U);
}

TEST(SocketCanChannelTest, ReceiveOwnAndLoopbackOptions) {
  SocketCanOptions own;
  own.receive_own = true;
  SocketCanChannel a("vcan1", own);
  SocketCanChannel b("vcan1");
  ASSERT_EQ(a.Send(CanFrame::Classic(0x100, {1})), SendStatus::kOk);
  ReceivedFrame rf;
  ASSERT_TRUE(ReceiveWithin(a, rf));
  EXPECT_EQ(rf.frame, CanFrame::Classic(0x100, {1}));
  ASSERT_TRUE(ReceiveWithin(b, rf));

  SocketCanOptions quiet;
  quiet.loopback = false;
  SocketCanChannel c("vcan1", quiet);
  ASSERT_EQ(c.Send(CanFrame::Classic(0x101, {2})), SendStatus::kOk);
  EXPECT_TRUE(NothingArrives(b)) << "loopback off: no other socket on this host sees it";
  EXPECT_TRUE(NothingArrives(a));
}

TEST(SocketCanChannelTest, RoundTripsCanFdFrames) {
  SocketCanOptions fd;
  fd.fd = true;
  {
    SocketCanChannel probe("vcan0");
    if (probe.Mtu() < static_cast<int>(CANFD_MTU)) {
      GTEST_SKIP() << "vcan0 has MTU " << probe.Mtu() << ": no CAN FD";
    }
  }
  SocketCanChannel a("vcan0", fd);
  SocketCanChannel b("vcan0", fd);
  SocketCanChannel classic("vcan0");
  const std::vector<CanFrame> frames = {
      Fd(0x123, 64, kCanFdBrs),
      Fd(0x1ABCDEF0, 12, kCanFdBrs | kCanFdEsi, true),
      Fd(0x7FF, 0, 0),
      Fd(0x001, 8, kCanFdEsi),
      CanFrame::Classic(0x456, {9, 8, 7}),  // classic frames still pass an FD socket
  };
  for (const CanFrame& f : frames) ASSERT_EQ(a.Send(f), SendStatus::kOk);
  for (const CanFrame& f : frames) {
    ReceivedFrame rf;
    ASSERT_TRUE(ReceiveWithin(b, rf));
    EXPECT_EQ(rf.frame, f);
  }
  ReceivedFrame rf;
  ASSERT_TRUE(ReceiveWithin(classic, rf)) << "a classic socket gets the classic frame";
  EXPECT_EQ(rf.frame, frames.back());
  EXPECT_TRUE(NothingArrives(classic)) << "and no FD frame";
  EXPECT_EQ(classic.Send(Fd(0x123, 16, 0)), SendStatus::kInvalidFrame);
  EXPECT_EQ(classic.Stats().tx_invalid, 1U);
}

TEST(SocketCanChannelTest, InvalidFramesAreRefusedAndCounted) {
  SocketCanChannel a("vcan2");
  SocketCanChannel b("vcan2");
  CanFrame bad_id = CanFrame::Classic(0x123, {1});
  bad_id.id = 0x800;
  CanFrame bad_len = CanFrame::Classic(0x123, {1});
  bad_len.len = 9;
  CanFrame err;
  err.error = true;
  err.id = can_err::kBusOff;
  err.len = 8;
  EXPECT_EQ(a.Send(bad_id), SendStatus::kInvalidFrame);
  EXPECT_EQ(a.Send(bad_len), SendStatus::kInvalidFrame);
  EXPECT_EQ(a.Send(err), SendStatus::kInvalidFrame);
  EXPECT_EQ(a.Stats().tx_invalid, 3U);
  EXPECT_EQ(a.Stats().tx_frames, 0U);
  EXPECT_TRUE(NothingArrives(b));
}

TEST(SocketCanChannelTest, KernelFiltersMatchCanFilterSemantics) {
  SocketCanChannel tx("vcan1");
  SocketCanChannel rx("vcan1");
  const std::vector<CanFrame> traffic = {
      CanFrame::Classic(0x181, {1}),       CanFrame::Classic(0x1FF, {2}),
      CanFrame::Classic(0x200, {3}),       CanFrame::Classic(0x581, {4}),
      CanFrame::Remote(0x581, 0),          CanFrame::Classic(0x700, {5}),
      CanFrame::Classic(0x181, {6}, true), CanFrame::Classic(0x18FF1234, {7}),
      CanFrame::Classic(0x18FE0000, {8}),  CanFrame::Remote(0x18FF0001, 2),
  };
  const std::vector<std::vector<CanFilter>> filter_sets = {
      {CanFilter::Exact(0x581)},
      {CanFilter{0x180, 0x780, false}},  // 0x180..0x1FF, standard and extended alike
      {CanFilter{0x180, 0x780 | CanFilter::kFilterEff, false}},  // ... standard only
      {CanFilter{0x700, CanFilter::kFilterEff | 0x7FF, true}},   // all but standard 0x700
      {CanFilter{0x18FF0000 | CanFilter::kFilterEff, 0x1FFF0000 | CanFilter::kFilterEff, false}},
      {CanFilter::Exact(0x200), CanFilter::Exact(0x700)},
      {CanFilter{0x581 | CanFilter::kFilterRtr, CanFilter::kFilterRtr | 0x7FF, false}},
      {},  // everything again
  };
  for (std::size_t s = 0; s < filter_sets.size(); ++s) {
    rx.SetFilters(filter_sets[s]);
    for (const CanFrame& f : traffic) ASSERT_EQ(tx.Send(f), SendStatus::kOk);
    // Reference: CanFilter::Matches, the documented semantics.
    std::vector<CanFrame> expected;
    for (const CanFrame& f : traffic) {
      bool pass = filter_sets[s].empty();
      for (const CanFilter& flt : filter_sets[s]) pass = pass || flt.Matches(f);
      if (pass) expected.push_back(f);
    }
    std::vector<CanFrame> got;
    ReceivedFrame rf;
    while (ReceiveWithin(rx, rf, 50ms)) got.push_back(rf.frame);
    EXPECT_EQ(got, expected) << "filter set " << s;
  }
  std::vector<CanFilter> too_many(CAN_RAW_FILTER_MAX + 1, CanFilter::Exact(1));
  try {
    rx.SetFilters(too_many);
    FAIL() << "513 filters accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("vcan1"), std::string::npos) << e.what();
  }
}

TEST(SocketCanChannelTest, ErrorFramesAlwaysArriveAndDriveTheBusState) {
  SocketCanChannel ch("vcan2");
  ch.SetFilters(std::vector<CanFilter>{CanFilter::Exact(0x123)});  // error frames pass anyway
  SocketCanChannel peer("vcan2");
  RawSocket controller("vcan2");  // plays the controller's driver: writes error frames
  auto inject = [&](std::uint32_t classes, std::uint8_t ctrl) {
    canfd_frame k{};
    k.can_id = CAN_ERR_FLAG | classes;
    k.len = CAN_ERR_DLC;
    k.data[1] = ctrl;
    return controller.Write(k, CAN_MTU) == static_cast<ssize_t>(CAN_MTU);
  };
  ReceivedFrame rf;
  ASSERT_TRUE(inject(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING));
  ASSERT_TRUE(ReceiveWithin(ch, rf));
  EXPECT_TRUE(rf.frame.error);
  EXPECT_EQ(rf.frame.id, CAN_ERR_CRTL);
  EXPECT_EQ(rf.frame.len, 8);
  EXPECT_EQ(ch.State(), BusState::kErrorWarning);

  ASSERT_TRUE(inject(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE));
  ASSERT_TRUE(ReceiveWithin(ch, rf));
  EXPECT_EQ(ch.State(), BusState::kErrorPassive);

  ASSERT_TRUE(inject(CAN_ERR_BUSOFF, 0));
  ASSERT_TRUE(ReceiveWithin(ch, rf));
  EXPECT_EQ(rf.frame.id, CAN_ERR_BUSOFF);
  EXPECT_EQ(ch.State(), BusState::kBusOff);
  while (peer.Receive(rf)) EXPECT_TRUE(rf.frame.error);  // the peer saw the error frames too
  EXPECT_EQ(peer.Stats().rx_error_frames, 3U);
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x123, {1})), SendStatus::kBusOff);
  EXPECT_EQ(ch.Stats().tx_dropped_busoff, 1U);
  EXPECT_TRUE(NothingArrives(peer)) << "a frame refused for bus-off must not reach the bus";

  ASSERT_TRUE(inject(CAN_ERR_RESTARTED, 0));
  ASSERT_TRUE(ReceiveWithin(ch, rf));
  EXPECT_EQ(ch.State(), BusState::kErrorActive);
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x123, {1})), SendStatus::kOk);
  EXPECT_EQ(ch.Stats().rx_error_frames, 4U);
  EXPECT_EQ(ch.Stats().rx_frames, 0U);
}

TEST(SocketCanChannelTest, AFrameReceivedAfterBusOffEndsIt) {
  // A controller that recovers without a CAN_ERR_RESTARTED report (the interface was set down
  // and up) shows it by receiving again: the channel must not refuse to send forever.
  SocketCanChannel ch("vcan2");
  RawSocket controller("vcan2");  // the driver's error report, then another node's frame
  canfd_frame busoff{};
  busoff.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  busoff.len = CAN_ERR_DLC;
  ASSERT_EQ(controller.Write(busoff, CAN_MTU), static_cast<ssize_t>(CAN_MTU));
  ReceivedFrame rf;
  ASSERT_TRUE(ReceiveWithin(ch, rf));
  ASSERT_EQ(ch.State(), BusState::kBusOff);
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x124, {1})), SendStatus::kBusOff);
  canfd_frame data{};
  data.can_id = 0x125;
  data.len = 1;
  data.data[0] = 2;
  ASSERT_EQ(controller.Write(data, CAN_MTU), static_cast<ssize_t>(CAN_MTU));
  ASSERT_TRUE(ReceiveWithin(ch, rf));
  EXPECT_EQ(rf.frame.id, 0x125U);
  EXPECT_EQ(ch.State(), BusState::kErrorActive);
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x124, {3})), SendStatus::kOk);
  EXPECT_EQ(ch.Stats().tx_dropped_busoff, 1U);
}

TEST(SocketCanChannelTest, TimestampsAreMonotonicAndOnTheSystemClock) {
  SocketCanChannel a("vcan0");
  SocketCanChannel b("vcan0");
  std::int64_t previous = 0;
  std::int64_t worst_latency_ns = 0;
  for (int i = 0; i < 200; ++i) {
    const std::int64_t before = SystemNowNs();
    ASSERT_EQ(a.Send(CanFrame::Classic(0x100, {static_cast<std::uint8_t>(i)})), SendStatus::kOk);
    ReceivedFrame rf;
    ASSERT_TRUE(ReceiveWithin(b, rf));
    const std::int64_t after = SystemNowNs();
    // The kernel stamps the frame while a.Send() runs (vcan loops it back inside send()), on
    // CLOCK_REALTIME, which std::chrono::system_clock also reads; so before <= stamp <= after
    // exactly. 1 ms of slack covers a clock that is read at tick granularity (UML's timer).
    EXPECT_GE(rf.stamp_ns, before - 1'000'000) << i;
    EXPECT_LE(rf.stamp_ns, after + 1'000'000) << i;
    EXPECT_GE(rf.stamp_ns, previous) << i;
    previous = rf.stamp_ns;
    worst_latency_ns = std::max(worst_latency_ns, rf.stamp_ns - before);
  }
  std::printf("[          ] worst send-to-stamp %.3f ms\n",
              static_cast<double>(worst_latency_ns) / 1e6);
}

TEST(SocketCanChannelTest, WaitTimesOutAndWakesForAFrame) {
  SocketCanChannel a("vcan3");
  SocketCanChannel b("vcan3");
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(b.Wait(30ms));
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 30ms);
  EXPECT_LT(waited, 530ms) << "a timed-out Wait should not oversleep by more than 0.5 s";
  EXPECT_FALSE(b.Wait(0ns));

  std::thread sender([&] {
    std::this_thread::sleep_for(50ms);
    a.Send(CanFrame::Classic(0x42, {4, 2}));
  });
  t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(b.Wait(5s));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  sender.join();
  EXPECT_TRUE(b.Wait(0ns)) << "a frame already queued satisfies Wait at once";
  ReceivedFrame rf;
  ASSERT_TRUE(b.Receive(rf));
  EXPECT_EQ(rf.frame, CanFrame::Classic(0x42, {4, 2}));
  EXPECT_FALSE(b.Receive(rf));
}

TEST(SocketCanChannelTest, PollerReportsWhichOfSeveralChannelsAreReadable) {
  boost::asio::io_context io;  // one io_context for all eight channels
  std::vector<std::unique_ptr<SocketCanChannel>> rx;
  std::vector<std::unique_ptr<SocketCanChannel>> tx;
  SocketCanPoller poller;
  for (int i = 0; i < 4; ++i) {
    const std::string name = "vcan" + std::to_string(i);
    rx.push_back(std::make_unique<SocketCanChannel>(io, name));
    tx.push_back(std::make_unique<SocketCanChannel>(io, name));
    EXPECT_EQ(poller.Add(*rx.back()), static_cast<std::size_t>(i));
  }
  EXPECT_THROW(poller.Add(*rx[0]), std::invalid_argument);
  EXPECT_EQ(poller.Size(), 4U);

  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(poller.Wait(40ms), 0U);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 40ms);
  EXPECT_EQ(poller.ReadyMask(), 0U);

  ASSERT_EQ(tx[1]->Send(CanFrame::Classic(0x101, {1})), SendStatus::kOk);
  ASSERT_EQ(tx[3]->Send(CanFrame::Classic(0x303, {3})), SendStatus::kOk);
  // vcan delivers inside send(), so both are queued before the wait.
  EXPECT_EQ(poller.Wait(1s), 2U);
  EXPECT_EQ(poller.ReadyMask(), 0b1010U);
  EXPECT_FALSE(poller.Readable(0));
  EXPECT_TRUE(poller.Readable(1));
  EXPECT_FALSE(poller.Readable(2));
  EXPECT_TRUE(poller.Readable(3));
  EXPECT_FALSE(poller.Readable(64));
  ReceivedFrame rf;
  ASSERT_TRUE(poller.Channel(3).Receive(rf));
  EXPECT_EQ(rf.frame.id, 0x303U);
  EXPECT_EQ(poller.Wait(0ns), 1U);
  EXPECT_EQ(poller.ReadyMask(), 0b0010U);
  ASSERT_TRUE(rx[1]->Receive(rf));
  EXPECT_EQ(rf.frame.id, 0x101U);
  EXPECT_EQ(poller.Wait(10ms), 0U);

  // A frame arriving during the wait wakes it.
  std::thread sender([&] {
    std::this_thread::sleep_for(50ms);
    tx[2]->Send(CanFrame::Classic(0x202, {2}));
  });
  EXPECT_EQ(poller.Wait(5s), 1U);
  EXPECT_TRUE(poller.Readable(2));
  sender.join();
}

TEST(SocketCanChannelTest, DownInterfaceIsReported) {
  if (!Root()) GTEST_SKIP() << "needs root to set vcan3 down";
  ASSERT_TRUE(SetLink("vcan3", false));
  try {
    SocketCanChannel ch("vcan3");
    FAIL() << "opened vcan3 while down";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("vcan3: interface is down"), std::string::npos) << what;
    EXPECT_NE(what.find(ErrnoText(ENETDOWN)), std::string::npos) << what;
  }
  ASSERT_TRUE(SetLink("vcan3", true));
  SocketCanChannel ch("vcan3");
  ASSERT_EQ(ch.Send(CanFrame::Classic(0x1, {1})), SendStatus::kOk);
  ASSERT_TRUE(SetLink("vcan3", false));
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x1, {2})), SendStatus::kError);
  EXPECT_EQ(ch.Stats().last_errno, ENETDOWN);
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x1, {3})), SendStatus::kError);
  EXPECT_EQ(ch.Stats().tx_errors, 2U);
  EXPECT_EQ(ch.Stats().tx_frames, 1U);
  EXPECT_FALSE(ch.Wait(20ms));
  ASSERT_TRUE(SetLink("vcan3", true));
  EXPECT_EQ(ch.Send(CanFrame::Classic(0x1, {4})), SendStatus::kOk) << "usable again once up";
}

/// A "plug" qdisc on `iface` for the lifetime of the object: it holds every frame sent until
/// released and refuses frames beyond `limit_bytes` (a classic frame is CAN_MTU = 16 bytes), which
/// is how a real controller's full transmit queue looks to a sender: send() fails with ENOBUFS.
class PluggedQueue {
 public:
  PluggedQueue(std::string iface, unsigned limit_bytes) : iface_(std::move(iface)) {
    // sch_plug is a module: in User-Mode Linux it lives under /usr/lib/uml/modules/<release>
    // (what scripts/vcan-run loads can/vcan from); natively modprobe finds it.
    Shell(
        "insmod /usr/lib/uml/modules/$(uname -r)/kernel/net/sched/sch_plug.ko 2>/dev/null"
        " || modprobe sch_plug 2>/dev/null");
    ok_ = Shell("tc qdisc add dev " + iface_ + " root plug limit " + std::to_string(limit_bytes));
  }
  PluggedQueue(const PluggedQueue&) = delete;
  PluggedQueue& operator=(const PluggedQueue&) = delete;
  ~PluggedQueue() {
    if (ok_) Shell("tc qdisc del dev " + iface_ + " root");
  }
  [[nodiscard]] bool Ok() const { return ok_; }
  /// Lets the held frames go and stops holding.
  bool Release() const {
    return Shell("tc qdisc change dev " + iface_ + " root plug release_indefinite");
  }

 private:
  std::string iface_;
  bool ok_ = false;
};

/// vcan2 with its queue plugged after kFrames classic frames, a sender and a receiver on it (the
/// qdisc first, so the channels are closed before it is removed).
struct PluggedVcan2 {
  static constexpr unsigned kFrames = 10;
  const PluggedQueue plug{"vcan2", kFrames* CAN_MTU};
  SocketCanChannel tx{"vcan2"};
  SocketCanChannel rx{"vcan2"};
};

/// Tests on a plugged vcan2 (root only: the qdisc).
class PluggedVcan2Test : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!Root()) GTEST_SKIP() << "needs root to attach a qdisc to vcan2";
    bus_ = std::make_unique<PluggedVcan2>();
    ASSERT_TRUE(bus_->plug.Ok()) << "tc qdisc add dev vcan2 root plug failed (sch_plug missing?)";
  }
  std::unique_ptr<PluggedVcan2> bus_;
};

TEST_F(PluggedVcan2Test, FullTransmitQueueIsBufferFullCountedAndNotSent) {
  constexpr unsigned kQueued = PluggedVcan2::kFrames;
  SocketCanChannel& tx = bus_->tx;
  SocketCanChannel& rx = bus_->rx;
  for (unsigned i = 0; i < kQueued; ++i) {
    ASSERT_EQ(tx.Send(CanFrame::Classic(0x321, {static_cast<std::uint8_t>(i)})), SendStatus::kOk)
        << "frame " << i << " should fit the queue";
  }
  // The queue is full: the kernel answers ENOBUFS, the channel reports and counts it.
  EXPECT_EQ(tx.Send(CanFrame::Classic(0x321, {0xEE})), SendStatus::kBufferFull);
  EXPECT_EQ(tx.Send(CanFrame::Classic(0x321, {0xEF})), SendStatus::kBufferFull);
  ChannelStats s = tx.Stats();
  EXPECT_EQ(s.tx_dropped_full, 2U);
  EXPECT_EQ(s.last_errno, ENOBUFS) << ErrnoText(s.last_errno);
  EXPECT_EQ(s.tx_frames, kQueued);
  EXPECT_EQ(s.tx_errors, 0U);
  // The frames that were accepted reach the other sockets, in order; the refused ones never do.
  ReceivedFrame rf;
  for (unsigned i = 0; i < kQueued; ++i) {
    ASSERT_TRUE(ReceiveWithin(rx, rf)) << "frame " << i;
    EXPECT_EQ(rf.frame.data[0], i);
  }
  EXPECT_TRUE(NothingArrives(rx)) << "a refused frame reached the bus";
  ASSERT_TRUE(bus_->plug.Release());
  EXPECT_EQ(tx.Send(CanFrame::Classic(0x321, {0x42})), SendStatus::kOk) << "usable once drained";
  ASSERT_TRUE(ReceiveWithin(rx, rf));
  EXPECT_EQ(rf.frame.data[0], 0x42);
  s = tx.Stats();
  EXPECT_EQ(s.tx_dropped_full, 2U);
  EXPECT_EQ(s.tx_frames, kQueued + 1);
}

TEST(SocketCanChannelTest, TenThousandFramesKeepCountAndOrder) {
  constexpr std::uint32_t kFrames = 10000;
  SocketCanOptions big;
  big.rcvbuf = 64U << 20;  // room for all 10000 frames (~1 kB of kernel memory each)
  SocketCanChannel rx("vcan2", big);
  SocketCanChannel tx("vcan2");
  std::printf("[          ] receive buffer %zu bytes\n", rx.ReceiveBufferBytes());

  std::vector<ReceivedFrame> got;
  got.reserve(kFrames);
  std::atomic<bool> done{false};
  std::thread receiver([&] {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    ReceivedFrame rf;
    while (got.size() < kFrames && std::chrono::steady_clock::now() < deadline) {
      if (rx.Receive(rf)) {
        got.push_back(rf);
      } else {
        rx.Wait(10ms);
      }
    }
    done = true;
  });
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t refused = 0;
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    CanFrame f = CanFrame::Classic(0x100 + (i % 0x600), {0, 0, 0, 0, 0, 0, 0, 0}, i % 3 == 0);
    PutLe<std::uint32_t>(f.data, 0, i);
    PutLe<std::uint32_t>(f.data, 4, ~i);
    SendStatus s = tx.Send(f);
    for (int tries = 0; s == SendStatus::kBufferFull && tries < 10000; ++tries) {
      ++refused;  // the transmit queue is full: give it time, then retry the same frame
      std::this_thread::sleep_for(100us);
      s = tx.Send(f);
    }
    ASSERT_EQ(s, SendStatus::kOk) << "frame " << i;
  }
  receiver.join();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "[          ] %u frames in %.3f s (%.0f frames/s), %llu sends refused (buffer full)\n",
      kFrames, secs, kFrames / secs, static_cast<unsigned long long>(refused));
  ASSERT_TRUE(done);
  EXPECT_EQ(rx.Stats().rx_dropped, 0U);
  ASSERT_EQ(got.size(), kFrames);
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    const CanFrame& f = got[i].frame;
    ASSERT_EQ(GetLe<std::uint32_t>(f.data, 0), i) << "frame out of order";
    ASSERT_EQ(GetLe<std::uint32_t>(f.data, 4), ~i);
    ASSERT_EQ(f.id, 0x100 + (i % 0x600));
    ASSERT_EQ(f.extended, i % 3 == 0);
    if (i > 0) {
      ASSERT_GE(got[i].stamp_ns, got[i - 1].stamp_ns);
    }
  }
  EXPECT_EQ(tx.Stats().tx_frames, kFrames);
  EXPECT_EQ(tx.Stats().tx_dropped_full, refused);
  EXPECT_EQ(rx.Stats().rx_frames, kFrames);
}

TEST(SocketCanChannelTest, OverflowingTheReceiveBufferIsCounted) {
  SocketCanOptions small;
  small.rcvbuf = 1;  // the kernel's minimum (a few frames)
  SocketCanChannel rx("vcan3", small);
  SocketCanChannel tx("vcan3");
  constexpr int kSent = 2000;
  for (int i = 0; i < kSent; ++i) {
    ASSERT_EQ(tx.Send(CanFrame::Classic(0x10, {static_cast<std::uint8_t>(i)})), SendStatus::kOk);
  }
  std::uint64_t received = 0;
  ReceivedFrame rf;
  while (rx.Receive(rf)) ++received;
  const ChannelStats s = rx.Stats();
  EXPECT_LT(received, static_cast<std::uint64_t>(kSent));
  // SO_RXQ_OVFL is reported with the frames that follow a drop; sending one more after the
  // drain carries the final count.
  ASSERT_EQ(tx.Send(CanFrame::Classic(0x11, {})), SendStatus::kOk);
  ASSERT_TRUE(ReceiveWithin(rx, rf));
  EXPECT_EQ(rx.Stats().rx_dropped + received, static_cast<std::uint64_t>(kSent))
      << "every frame was either received or counted as dropped (" << s.rx_dropped
      << " counted before the last frame)";
}

TEST(SocketCanChannelTest, RealTimeCallsDoNotAllocate) {
  boost::asio::io_context io;
  SocketCanChannel a(io, "vcan1");
  SocketCanChannel b(io, "vcan1");
  SocketCanPoller poller;
  poller.Add(a);
  poller.Add(b);
  const CanFrame f = CanFrame::Classic(0x77, {7, 7});
  ReceivedFrame rf;
  const long before = exo::test::AllocationCount();
  for (int i = 0; i < 100; ++i) {
    a.Send(f);
    b.Wait(1s);
    b.Receive(rf);
    poller.Wait(0ns);
    (void)a.Stats();
    (void)b.State();
  }
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
  EXPECT_EQ(b.Stats().rx_frames, 100U);
}

TEST(SocketCanChannelTest, BatchesKeepOrderAcrossManySystemCalls) {
  SocketCanOptions big;
  big.rcvbuf = 8U << 20;  // the 300 frames wait in the socket until the batch reads
  SocketCanChannel rx("vcan2", big);
  SocketCanChannel tx("vcan2");
  // 300 frames in one SendBatch: more than one sendmmsg (64 a call), one status each.
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 300; ++i) {
    CanFrame f = CanFrame::Classic(0x100 + (i % 0x500), {0, 0, 0, 0}, i % 5 == 0);
    PutLe<std::uint32_t>(f.data, 0, i);
    frames.push_back(f);
  }
  std::vector<SendStatus> status(frames.size(), SendStatus::kError);
  ASSERT_EQ(tx.SendBatch(frames, status), frames.size());
  for (std::size_t i = 0; i < status.size(); ++i) ASSERT_EQ(status[i], SendStatus::kOk) << i;
  EXPECT_EQ(tx.Stats().tx_frames, 300U);
  ASSERT_TRUE(rx.Wait(1s));
  // ReceiveBatch drains in calls of up to out.size(); a short batch means nothing is left.
  std::vector<ReceivedFrame> out(100);
  std::vector<ReceivedFrame> got;
  for (int calls = 0; calls < 10 && got.size() < frames.size(); ++calls) {
    const std::size_t n = rx.ReceiveBatch(out);
    got.insert(got.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  }
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].frame, frames[i]) << "frame " << i << " out of order or changed";
    ASSERT_FALSE(got[i].own);
    if (i > 0) {
      ASSERT_GE(got[i].stamp_ns, got[i - 1].stamp_ns);
    }
  }
  EXPECT_EQ(rx.ReceiveBatch(out), 0U);
  EXPECT_EQ(rx.Stats().rx_frames, 300U);
  EXPECT_EQ(rx.Stats().rx_dropped, 0U);
}

TEST_F(PluggedVcan2Test, SendBatchOnAFullQueueRefusesFrameForFrameAsSendWould) {
  constexpr unsigned kQueued = PluggedVcan2::kFrames;
  SocketCanChannel& tx = bus_->tx;
  SocketCanChannel& rx = bus_->rx;
  std::vector<CanFrame> frames;
  for (unsigned i = 0; i < kQueued + 3; ++i) {
    frames.push_back(CanFrame::Classic(0x321, {static_cast<std::uint8_t>(i)}));
  }
  CanFrame bad = frames[2];
  bad.len = 9;  // invalid: refused before the kernel, the others still tried
  frames.insert(frames.begin() + 2, bad);
  std::vector<SendStatus> status(frames.size(), SendStatus::kOk);
  EXPECT_EQ(tx.SendBatch(frames, status), kQueued);
  EXPECT_EQ(status[2], SendStatus::kInvalidFrame);
  unsigned ok = 0;
  for (std::size_t i = 0; i < status.size(); ++i) {
    if (i == 2) continue;
    if (ok < kQueued) {
      EXPECT_EQ(status[i], SendStatus::kOk) << i;
      ++ok;
    } else {
      EXPECT_EQ(status[i], SendStatus::kBufferFull) << i;
    }
  }
  const ChannelStats s = tx.Stats();
  EXPECT_EQ(s.tx_frames, kQueued);
  EXPECT_EQ(s.tx_dropped_full, 3U);
  EXPECT_EQ(s.tx_invalid, 1U);
  EXPECT_EQ(s.last_errno, ENOBUFS) << ErrnoText(s.last_errno);
  ASSERT_TRUE(bus_->plug.Release());
  ReceivedFrame rf;
  for (unsigned i = 0; i < kQueued; ++i) {
    ASSERT_TRUE(ReceiveWithin(rx, rf)) << "frame " << i;
    EXPECT_EQ(rf.frame.data[0], i) << "the accepted frames arrive in order";
  }
  EXPECT_TRUE(NothingArrives(rx)) << "a refused frame reached the bus";
}

TEST(SocketCanChannelTest, OwnFramesComeBackMarkedInTheOrderOfTheBus) {
  SocketCanOptions own;
  own.receive_own = true;
  SocketCanChannel a("vcan1", own);
  SocketCanChannel b("vcan1");
  SocketCanChannel watcher("vcan1");  // candump's view: every frame, none its own
  ASSERT_EQ(b.Send(CanFrame::Classic(0x201, {1})), SendStatus::kOk);
  const std::array<CanFrame, 2> mine{CanFrame::Classic(0x181, {2}), CanFrame::Classic(0x281, {3})};
  ASSERT_EQ(a.SendBatch(mine), 2U);
  ASSERT_EQ(b.Send(CanFrame::Classic(0x080, {})), SendStatus::kOk);
  std::array<ReceivedFrame, 8> got{};
  std::array<ReceivedFrame, 8> seen{};
  ASSERT_TRUE(a.Wait(1s));
  std::this_thread::sleep_for(20ms);  // all four delivered (vcan delivers within the send)
  ASSERT_EQ(a.ReceiveBatch(got), 4U);
  ASSERT_EQ(watcher.ReceiveBatch(seen), 4U);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(got[i].frame, seen[i].frame) << i;
    EXPECT_EQ(got[i].stamp_ns, seen[i].stamp_ns) << "one kernel timestamp for every reader";
    EXPECT_FALSE(seen[i].own);
  }
  EXPECT_FALSE(got[0].own);
  EXPECT_TRUE(got[1].own);
  EXPECT_TRUE(got[2].own);
  EXPECT_FALSE(got[3].own);
  EXPECT_EQ(a.Stats().rx_own_frames, 2U);
  EXPECT_EQ(a.Stats().rx_frames, 4U);
}

TEST(SocketCanChannelTest, BatchCallsDoNotAllocate) {
  SocketCanChannel a("vcan1");
  SocketCanChannel b("vcan1");
  const std::array<CanFrame, 10> frames{};
  std::array<ReceivedFrame, 16> out{};
  std::array<SendStatus, 10> status{};
  const long before = exo::test::AllocationCount();
  std::size_t got = 0;
  for (int i = 0; i < 50; ++i) {
    a.SendBatch(frames, status);
    b.Wait(1s);
    got += b.ReceiveBatch(out);
  }
  while (got < 500 && b.Wait(100ms)) got += b.ReceiveBatch(out);
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
  EXPECT_EQ(got, 500U);
}

}  // namespace
}  // namespace exo::hil
