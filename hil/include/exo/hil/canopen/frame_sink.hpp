#pragma once
/// @file
/// Where CANopen nodes put the frames they emit: a one-method interface, so a node can send to a
/// CanChannel (ChannelSink), a fault injector, a log, or a test's capture buffer alike.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "exo/hil/can_channel.hpp"
#include "exo/hil/can_frame.hpp"

namespace exo::hil::canopen {

/// Receives every frame a SlaveNode, Master or SdoClient emits, in emission order.
class FrameSink {
 public:
  FrameSink() = default;
  FrameSink(const FrameSink&) = delete;
  FrameSink& operator=(const FrameSink&) = delete;
  virtual ~FrameSink() = default;
  /// Takes one frame. Real-time path: must not block, throw or allocate (test sinks may).
  virtual SendStatus Send(const CanFrame& frame) noexcept = 0;
};

/// Sends to a CanChannel (SocketCanChannel, VirtualBus::Channel). The channel must outlive it.
class ChannelSink final : public FrameSink {
 public:
  explicit ChannelSink(CanChannel& channel) noexcept : channel_(channel) {}
  SendStatus Send(const CanFrame& frame) noexcept override { return channel_.Send(frame); }

 private:
  CanChannel& channel_;
};

/// Told the outcome of each frame a BatchingSink sent (e.g. to count the bus load of what went
/// out). Real-time path: noexcept.
class FlushListener {
 public:
  FlushListener() = default;
  FlushListener(const FlushListener&) = delete;
  FlushListener& operator=(const FlushListener&) = delete;
  virtual ~FlushListener() = default;
  /// `frames[i]` had outcome `status[i]`, in emission order.
  virtual void OnFlushed(std::span<const CanFrame> frames,
                         std::span<const SendStatus> status) noexcept = 0;
};

/// Collects the frames its emitters send and hands them to a CanChannel in one
/// CanChannel::SendBatch() at Flush() (sendmmsg on SocketCAN: one system call for a cycle's
/// frames, and one wake-up of the reader on the other side instead of one per frame). The
/// emission order is the order on the bus. When kCapacity frames are waiting, Send() flushes
/// first, so nothing is lost and nothing is reordered.
///
/// Error accounting: Send() returns kOk for a queued frame; whether the channel took it is
/// known at Flush(), where each refusal is counted by the channel (ChannelStats, as Send()
/// would), here (Stats().refused) and told to the FlushListener. An emitter that counts its own
/// refused sends (SlaveNode, Master) therefore does not see these: read the channel's counters.
///
/// Whoever owns it must Flush() at the points where the frames must be on the bus (the end of
/// a cycle's sending, before a wait). Real-time safe; single-threaded; the channel (and the
/// listener) must outlive it.
class BatchingSink final : public FrameSink {
 public:
  static constexpr std::size_t kCapacity = 64;

  /// Counters (monotonic).
  struct Stats {
    std::uint64_t sent = 0;     ///< frames the channel took
    std::uint64_t refused = 0;  ///< frames the channel refused (full, bus-off, invalid, error)
    std::uint64_t flushes = 0;  ///< SendBatch() calls
  };

  explicit BatchingSink(CanChannel& channel, FlushListener* listener = nullptr) noexcept
      : channel_(channel), listener_(listener) {}
  /// Queues `frame` (flushing first when kCapacity are waiting). @returns kOk.
  SendStatus Send(const CanFrame& frame) noexcept override {
    if (count_ == kCapacity) (void)Flush();
    frames_[count_++] = frame;
    return SendStatus::kOk;
  }
  /// Sends every waiting frame, in order, in one SendBatch(). @returns the frames refused.
  std::size_t Flush() noexcept {
    if (count_ == 0) return 0;
    const std::span<const CanFrame> f(frames_.data(), count_);
    const std::span<SendStatus> st(status_.data(), count_);
    const std::size_t ok = channel_.SendBatch(f, st);
    stats_.sent += ok;
    stats_.refused += count_ - ok;
    ++stats_.flushes;
    if (listener_ != nullptr) listener_->OnFlushed(f, st);
    count_ = 0;
    return f.size() - ok;
  }
  /// Frames waiting for Flush().
  [[nodiscard]] std::size_t pending() const noexcept { return count_; }
  [[nodiscard]] const Stats& stats() const noexcept { return stats_; }
  [[nodiscard]] CanChannel& channel() noexcept { return channel_; }

 private:
  CanChannel& channel_;
  FlushListener* listener_;
  std::array<CanFrame, kCapacity> frames_{};
  std::array<SendStatus, kCapacity> status_{};
  std::size_t count_ = 0;
  Stats stats_;
};

}  // namespace exo::hil::canopen
