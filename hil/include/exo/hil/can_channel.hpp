#pragma once
/// @file
/// The transport interface every CAN user of exohil talks to: one CAN interface ("channel"),
/// opened once, then sent to and received from without exceptions or allocation.
///
/// Two implementations: SocketCanChannel (socketcan_channel.hpp, a real Linux CAN interface such
/// as vcan0 or can0, on Boost.Asio) and VirtualBus::Channel (virtual_bus.hpp, in-process, for unit
/// tests). Code above this layer cannot tell them apart.
///
/// Lifecycle (as ros2_control's hardware interfaces): construct = open (may throw, naming the
/// interface and the reason); then SetFilters() (configuration, may throw); then the real-time
/// calls Send(), SendBatch(), Receive(), ReceiveBatch(), Wait() (noexcept, never allocate,
/// return status and count drops); destroy = close.
///
/// Batches (docs/simulator.md "Closed-loop throughput"): SendBatch() and ReceiveBatch() move
/// many frames per call. Their outcome is frame for frame what the same sequence of Send() or
/// Receive() calls would give (order, status, counters); a channel whose transport has a cheaper
/// way (sendmmsg / recvmmsg on SocketCAN) overrides them, the others inherit the loops. Channels
/// cannot be copied or moved: two owners of one hardware handle is a bug.

#include <chrono>
#include <cstdint>
#include <span>
#include <string_view>

#include "exo/hil/can_frame.hpp"

namespace exo::hil {

/// Receive filter with SocketCAN semantics: a frame passes when
/// (frame_id & mask) == (id & mask). `id` and `mask` hold the identifier plus the flag bits
/// kFilterEff / kFilterRtr (as CAN_EFF_FLAG / CAN_RTR_FLAG do); `invert` passes the complement.
struct CanFilter {
  static constexpr std::uint32_t kFilterEff = 0x80000000U;  ///< match the extended flag
  static constexpr std::uint32_t kFilterRtr = 0x40000000U;  ///< match the remote flag
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool invert = false;

  /// Exactly one 11-bit data-frame identifier.
  static constexpr CanFilter Exact(std::uint32_t std_id) noexcept {
    return {std_id, kCanSffMask | kFilterEff | kFilterRtr, false};
  }
  /// True when `f` passes this filter (error frames are governed separately).
  [[nodiscard]] constexpr bool Matches(const CanFrame& f) const noexcept {
    const std::uint32_t key = f.id | (f.extended ? kFilterEff : 0U) | (f.remote ? kFilterRtr : 0U);
    const bool hit = (key & mask) == (id & mask);
    return invert ? !hit : hit;
  }
};

/// A frame as received: the frame and the time the interface received it.
struct ReceivedFrame {
  CanFrame frame;
  /// Receive time on the system clock [ns since the Unix epoch]: the kernel's SO_TIMESTAMPNS
  /// on SocketCAN, the send time on the virtual bus.
  std::int64_t stamp_ns = 0;
  /// The frame is one this channel sent, handed back because the channel was opened to
  /// receive its own frames (SocketCanOptions::receive_own; MSG_CONFIRM from the kernel): for
  /// bus logs, never for the protocol.
  bool own = false;
};

/// Outcome of Send().
enum class SendStatus : std::uint8_t {
  kOk,            ///< queued for transmission
  kBufferFull,    ///< the transmit queue is full (ENOBUFS / EAGAIN): frame dropped, counted
  kBusOff,        ///< the controller is bus-off: frame dropped, counted
  kInvalidFrame,  ///< the frame breaks CanFrame's invariants (or FD on a classic channel)
  kError,         ///< any other OS error: frame dropped, counted; see ChannelStats::last_errno
};

/// Controller state as last reported by error frames (classic CAN fault confinement).
enum class BusState : std::uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

/// Counters kept by every channel. Monotonic; never reset while the channel is open.
struct ChannelStats {
  std::uint64_t tx_frames = 0;          ///< frames accepted for transmission
  std::uint64_t rx_frames = 0;          ///< data and remote frames delivered to Receive()
  std::uint64_t rx_own_frames = 0;      ///< of those, this channel's own (ReceivedFrame::own)
  std::uint64_t rx_error_frames = 0;    ///< error frames delivered to Receive()
  std::uint64_t tx_dropped_full = 0;    ///< Send() refused: transmit buffer full
  std::uint64_t tx_dropped_busoff = 0;  ///< Send() refused: bus-off
  std::uint64_t tx_invalid = 0;         ///< Send() refused: invalid frame
  std::uint64_t tx_errors = 0;          ///< Send() refused: other OS error
  std::uint64_t rx_dropped = 0;         ///< frames lost before Receive() (queue full, kernel drop)
  std::uint64_t rx_filtered = 0;        ///< frames that did not pass the receive filters
  int last_errno = 0;                   ///< errno of the last failed OS call, 0 if none
};

/// One CAN interface. See the file comment for the lifecycle.
class CanChannel {
 public:
  CanChannel() = default;
  CanChannel(const CanChannel&) = delete;
  CanChannel& operator=(const CanChannel&) = delete;
  CanChannel(CanChannel&&) = delete;
  CanChannel& operator=(CanChannel&&) = delete;
  virtual ~CanChannel() = default;

  /// Interface name, e.g. "vcan0". Real-time safe.
  [[nodiscard]] virtual std::string_view Name() const noexcept = 0;

  /// Replaces the receive filters; an empty span receives everything. Error frames are always
  /// received. Configuration call: throws std::runtime_error naming the interface on failure.
  virtual void SetFilters(std::span<const CanFilter> filters) = 0;

  /// Queues one frame for transmission without blocking. Real-time safe.
  virtual SendStatus Send(const CanFrame& frame) noexcept = 0;

  /// Takes the next received frame if there is one, without blocking. Real-time safe.
  /// @returns true and fills `out` when a frame was taken; false when none is waiting.
  virtual bool Receive(ReceivedFrame& out) noexcept = 0;

  /// Queues `frames` for transmission in their order, without blocking. Real-time safe.
  /// `status`, when not empty, must be as long as `frames` and receives each frame's outcome
  /// (what Send() would have returned for it). A refused frame is counted as Send() counts it
  /// and the frames after it are still tried.
  /// @returns the number of frames queued (SendStatus::kOk).
  virtual std::size_t SendBatch(std::span<const CanFrame> frames,
                                std::span<SendStatus> status = {}) noexcept;

  /// Takes up to `out.size()` waiting frames, oldest first, without blocking. Real-time safe.
  /// @returns how many were taken; fewer than `out.size()` means none is left waiting.
  virtual std::size_t ReceiveBatch(std::span<ReceivedFrame> out) noexcept;

  /// Blocks until a frame can be received or `timeout` has passed.
  /// @returns true when Receive() will now return a frame.
  virtual bool Wait(std::chrono::nanoseconds timeout) noexcept = 0;

  /// Controller state as last reported by an error frame. Real-time safe.
  [[nodiscard]] virtual BusState State() const noexcept = 0;

  /// Counters since open. Real-time safe.
  [[nodiscard]] virtual ChannelStats Stats() const noexcept = 0;
};

/// Human-readable name of a SendStatus ("ok", "buffer full", ...).
std::string_view ToString(SendStatus s) noexcept;
/// Human-readable name of a BusState ("error active", ...).
std::string_view ToString(BusState s) noexcept;

/// Derives the controller state an error frame reports, given the previous one.
/// Non-error frames leave the state unchanged.
BusState NextBusState(BusState previous, const CanFrame& error_frame) noexcept;

}  // namespace exo::hil
