#pragma once
/// @file
/// SocketCanChannel: the CanChannel of a real Linux SocketCAN interface (vcan0, can0, ...), built
/// on Boost.Asio; SocketCanPoller: one wait over several such channels.
///
/// Design. The socket is a `boost::asio::generic::raw_protocol::socket` opened as
/// (PF_CAN, CAN_RAW) and bound to one interface, registered with the io_context the caller passes
/// (channels that belong together share one io_context, hence one epoll instance and one event
/// loop for asynchronous users, see Socket()). Opening, options and binding go through Asio; the
/// real-time calls use the descriptor directly, because Asio exposes neither recvmsg's ancillary
/// data (the kernel receive timestamp, the drop counter) nor a wait that is allocation-free:
///  - SendBatch() / ReceiveBatch(): sendmmsg / recvmmsg of up to 64 frames a call, with the
///    same per-frame outcome and counters as Send() / Receive() (CanChannel's contract); they
///    are socket calls, not driver calls, so they work on every SocketCAN driver (vcan, gs_usb,
///    PEAK, Kvaser). With receive_own the frames this socket sent come back marked
///    ReceivedFrame::own (MSG_CONFIRM), in the interface's order and with the kernel's
///    timestamp: what a bus log needs to hold the same lines as candump.
///  - Receive(): recvmsg(MSG_DONTWAIT) of one struct can_frame / canfd_frame with the cmsgs
///    SO_TIMESTAMPNS (-> ReceivedFrame::stamp_ns, CLOCK_REALTIME, ns) and SO_RXQ_OVFL (the
///    kernel's count of frames dropped because the socket's receive buffer was full ->
///    ChannelStats::rx_dropped; it arrives with the first frame queued after a drop).
///  - Send(): send(MSG_DONTWAIT); ENOBUFS/EAGAIN -> kBufferFull, other errors (ENETDOWN when the
///    interface went down) -> kError with ChannelStats::last_errno; while error frames report
///    bus-off, Send() refuses with kBusOff without calling the kernel.
///  - Wait() and SocketCanPoller::Wait(): ppoll(2), one system call and no clock read (the
///    kernel hands back the time left for a wait that must go on). Asio's
///    socket.async_wait(wait_read) + io_context.run_for() was the alternative and is not used:
///    Asio's epoll reactor is edge-triggered and async_wait does no readiness check of its own, so
///    a frame already queued before the wait (e.g. left over after a Receive() loop stopped early)
///    would not wake it; every async_wait allocates an operation (recycled only for one or two at a
///    time per thread); and running an io_context from Wait() would fight with a thread that runs
///    the same context. poll() on the descriptor has none of these problems and costs one system
///    call.
/// Error frames are always enabled (CAN_RAW_ERR_FILTER = CAN_ERR_MASK); Receive() returns them as
/// CanFrame{error = true} and folds them into State() with NextBusState(). Bus-off ends with a
/// CAN_ERR_RESTARTED error frame, or with the first data or remote frame received after it (a
/// bus-off controller receives nothing, and a down/up of the interface restarts it silently).
///
/// Lifecycle (as CanChannel): construct = open, bind, configure (throws std::runtime_error naming
/// the interface and the reason: no such interface, not a CAN interface, interface down, FD
/// requested on a classic-MTU interface, an option refused); SetFilters() (configuration, may
/// throw); then Send(), Receive(), Wait(), State(), Stats() (noexcept, no allocation); destroy =
/// close. The io_context must outlive the channel. One thread may call Send() while another calls
/// Receive()/Wait() (counters and the bus state are atomics); Receive() and Wait() themselves
/// belong to one consumer thread. Not copyable, not movable.
///
/// Linux only. Needs the kernel modules can, can-raw and (for vcan) vcan; on machines without them
/// run under scripts/vcan-run.

#include <linux/can.h>
#include <sys/socket.h>

#include <array>
#include <atomic>
#include <boost/asio/generic/raw_protocol.hpp>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "exo/hil/can_channel.hpp"

namespace exo::hil {

/// Socket options of a SocketCanChannel, fixed at open.
struct SocketCanOptions {
  /// Enable CAN FD (CAN_RAW_FD_FRAMES): FD frames can be sent and are received. Opening fails
  /// when the interface's MTU is the classic 16 (vcan: `ip link set vcanX mtu 72`).
  bool fd = false;
  /// Also receive the frames this socket sent (CAN_RAW_RECV_OWN_MSGS).
  bool receive_own = false;
  /// Frames sent here are seen by the other sockets of this host on the same interface
  /// (CAN_RAW_LOOPBACK). Off: only other nodes on the bus see them.
  bool loopback = true;
  /// Socket receive buffer [bytes] (the kernel doubles it for bookkeeping); 0 keeps the default
  /// (net.core.rmem_default, ~200 kB, a few hundred frames). SO_RCVBUFFORCE is tried first so
  /// root / CAP_NET_ADMIN may exceed net.core.rmem_max; without the capability the value is
  /// capped at rmem_max. See SocketCanChannel::ReceiveBufferBytes().
  std::size_t rcvbuf = 0;
  /// Socket send buffer [bytes]; 0 keeps the default. Bounds the frames queued in the kernel
  /// before Send() reports kBufferFull.
  std::size_t sndbuf = 0;
};

/// Conversion between CanFrame and the kernel's frame layout. A struct canfd_frame holds both
/// kinds: a classic frame is its first CAN_MTU (16) bytes, an FD frame all CANFD_MTU (72).
namespace socketcan {

/// Fills `out` from `f` (flags EFF/RTR into can_id, FD flags BRS/ESI plus CANFD_FDF, len,
/// payload zero past len). @returns the number of bytes to send, CAN_MTU or CANFD_MTU, or 0 when
/// `f` is invalid (CanFrame::Valid()) or an error frame.
std::size_t ToKernel(const CanFrame& f, ::canfd_frame& out) noexcept;

/// Fills `out` from `size` bytes of `in` as received (CAN_MTU: classic, data/remote/error by the
/// CAN_ERR_FLAG / CAN_RTR_FLAG bits; CANFD_MTU: FD). An FD length that no DLC can express is
/// rounded up (zero padded) as a controller would put it on the wire; an error frame gets len 8.
/// @returns false for any other size.
bool FromKernel(const ::canfd_frame& in, std::size_t size, CanFrame& out) noexcept;

/// The kernel filter for `f` (CAN_INV_FILTER in can_id when inverted).
::can_filter ToKernel(const CanFilter& f) noexcept;

}  // namespace socketcan

/// A CanChannel on a SocketCAN interface. See the file comment.
class SocketCanChannel final : public CanChannel {
 public:
  using Options = SocketCanOptions;
  using Socket = boost::asio::generic::raw_protocol::socket;

  /// Opens `interface` (e.g. "vcan0") on `io`, which must outlive the channel.
  /// @throws std::runtime_error naming the interface and the reason (errno text).
  SocketCanChannel(boost::asio::io_context& io, std::string_view interface,
                   const SocketCanOptions& options = SocketCanOptions{});
  /// As above with an io_context of the channel's own.
  explicit SocketCanChannel(std::string_view interface,
                            const SocketCanOptions& options = SocketCanOptions{});
  ~SocketCanChannel() override;

  [[nodiscard]] std::string_view Name() const noexcept override;
  /// CAN_RAW_FILTER; empty = everything. At most CAN_RAW_FILTER_MAX (512) filters. Frames the
  /// kernel filters out are not counted (ChannelStats::rx_filtered stays 0).
  void SetFilters(std::span<const CanFilter> filters) override;
  SendStatus Send(const CanFrame& frame) noexcept override;
  bool Receive(ReceivedFrame& out) noexcept override;
  /// sendmmsg(2) of up to 64 frames per call; see CanChannel::SendBatch.
  std::size_t SendBatch(std::span<const CanFrame> frames,
                        std::span<SendStatus> status = {}) noexcept override;
  /// recvmmsg(2) of up to 64 frames per call; see CanChannel::ReceiveBatch.
  std::size_t ReceiveBatch(std::span<ReceivedFrame> out) noexcept override;
  /// poll(2) for readability. A pending socket error (e.g. ENETDOWN after the interface went
  /// down) is taken into ChannelStats::last_errno and the wait goes on.
  bool Wait(std::chrono::nanoseconds timeout) noexcept override;
  [[nodiscard]] BusState State() const noexcept override;
  [[nodiscard]] ChannelStats Stats() const noexcept override;

  /// The options given at open.
  [[nodiscard]] const SocketCanOptions& GetOptions() const noexcept { return options_; }
  /// Kernel interface index.
  [[nodiscard]] int InterfaceIndex() const noexcept { return ifindex_; }
  /// The interface MTU at open: 16 (CAN_MTU, classic) or 72 (CANFD_MTU).
  [[nodiscard]] int Mtu() const noexcept { return mtu_; }
  /// The socket's receive buffer as the kernel reports it (SO_RCVBUF) [bytes].
  [[nodiscard]] std::size_t ReceiveBufferBytes() const;
  /// The descriptor, for poll()/epoll users. Do not close it or change its options.
  [[nodiscard]] int NativeHandle() const noexcept { return fd_; }
  /// The Asio socket, for asynchronous users (e.g. async_wait(wait_read) in an event loop that
  /// then calls Receive() until it returns false). Do not read from it directly: Receive() and
  /// Wait() belong to one consumer.
  [[nodiscard]] Socket& AsioSocket() noexcept { return socket_; }

 private:
  friend class SocketCanPoller;
  SocketCanChannel(std::unique_ptr<boost::asio::io_context> own, boost::asio::io_context* io,
                   std::string_view interface, const SocketCanOptions& options);
  /// Takes the socket's pending error (SO_ERROR) into the stats.
  void TakeSocketError() noexcept;
  void NoteErrno(int err) noexcept;
  /// Converts `frame` into `k` (`size` bytes); kOk, or the refusal (counted) Send() returns.
  SendStatus Precheck(const CanFrame& frame, ::canfd_frame& k, std::size_t& size) noexcept;
  /// Counts a failed send with errno `err`; returns its status.
  SendStatus CountSendError(int err) noexcept;
  /// Fills `out` from one received message (`n` bytes of `k`, ancillary data in `msg`) and
  /// counts it; false (counted as a drop) when it is not a CAN frame.
  bool TakeMessage(const msghdr& msg, const ::canfd_frame& k, std::size_t n,
                   ReceivedFrame& out) noexcept;

  std::unique_ptr<boost::asio::io_context> own_io_;  // only for the io-less constructor
  Socket socket_;
  std::string name_;
  SocketCanOptions options_;
  int fd_ = -1;
  int ifindex_ = 0;
  int mtu_ = 0;
  std::uint32_t last_ovfl_ = 0;  // last SO_RXQ_OVFL value (the kernel's 32-bit drop counter)

  std::atomic<BusState> state_{BusState::kErrorActive};
  std::atomic<std::uint64_t> tx_frames_{0};
  std::atomic<std::uint64_t> rx_frames_{0};
  std::atomic<std::uint64_t> rx_own_frames_{0};
  std::atomic<std::uint64_t> rx_error_frames_{0};
  std::atomic<std::uint64_t> tx_dropped_full_{0};
  std::atomic<std::uint64_t> tx_dropped_busoff_{0};
  std::atomic<std::uint64_t> tx_invalid_{0};
  std::atomic<std::uint64_t> tx_errors_{0};
  std::atomic<std::uint64_t> rx_dropped_{0};
  std::atomic<int> last_errno_{0};
};

/// Waits on several SocketCanChannels at once with one timeout and tells which are readable.
///
///     boost::asio::io_context io;
///     SocketCanChannel a(io, "vcan0"), b(io, "vcan1");
///     SocketCanPoller poller;
///     poller.Add(a);                          // index 0
///     poller.Add(b);                          // index 1
///     if (poller.Wait(1ms) > 0 && poller.Readable(1)) { ReceivedFrame rf; while (b.Receive(rf))
///     ... }
///
/// Add() is configuration (may throw); Wait() is noexcept and allocation-free (one poll(2) over
/// the descriptors). The channels must outlive the poller; channels that are polled together are
/// normally opened on one io_context. Not thread-safe: one thread waits.
class SocketCanPoller {
 public:
  static constexpr std::size_t kMaxChannels = 64;

  SocketCanPoller() = default;
  SocketCanPoller(const SocketCanPoller&) = delete;
  SocketCanPoller& operator=(const SocketCanPoller&) = delete;

  /// Adds a channel. @returns its index (0, 1, ... in the order added).
  /// @throws std::length_error beyond kMaxChannels, std::invalid_argument if added twice.
  std::size_t Add(SocketCanChannel& channel);

  /// Waits until at least one channel is readable or `timeout` has passed (0: just look).
  /// @returns how many channels are readable; Readable(i) / ReadyMask() tell which.
  std::size_t Wait(std::chrono::nanoseconds timeout) noexcept;

  /// True when channel `index` was readable at the end of the last Wait().
  [[nodiscard]] bool Readable(std::size_t index) const noexcept {
    return index < count_ && ((ready_ >> index) & 1U) != 0U;
  }
  /// Bit i set: channel i readable at the end of the last Wait().
  [[nodiscard]] std::uint64_t ReadyMask() const noexcept { return ready_; }
  [[nodiscard]] std::size_t Size() const noexcept { return count_; }
  [[nodiscard]] SocketCanChannel& Channel(std::size_t index) const noexcept {
    return *channels_[index];
  }

 private:
  std::array<SocketCanChannel*, kMaxChannels> channels_{};
  std::size_t count_ = 0;
  std::uint64_t ready_ = 0;
};

}  // namespace exo::hil
