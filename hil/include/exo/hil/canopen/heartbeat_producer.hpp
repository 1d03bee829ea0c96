#pragma once
/// @file
/// The heartbeat producer of a CANopen slave (CiA 301 7.2.8.3.2): the boot-up frame and the
/// periodic heartbeat (0x700 + node id, one byte NMT state) with the period of 0x1017. Part of
/// SlaveNode (slave_node.hpp), which reads 0x1017 and tells it the state; public so that it can
/// be tested alone. Run time: noexcept, no allocation.

#include <cstdint>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/types.hpp"

namespace exo::hil::canopen {

/// See the file comment. Times are on the owner's monotonic clock [ns].
class HeartbeatProducer {
 public:
  /// @param node_id 1..127. @param sink where the frames go; must outlive the producer.
  HeartbeatProducer(std::uint8_t node_id, FrameSink& sink) noexcept
      : node_id_(node_id), sink_(sink) {}

  /// Sets the period (0x1017 converted to ns; 0 = no periodic heartbeat) and schedules the
  /// next heartbeat one period after `now_ns`.
  void SetPeriod(std::int64_t period_ns, std::int64_t now_ns) noexcept {
    period_ns_ = period_ns > 0 ? period_ns : 0;
    next_ns_ = now_ns + period_ns_;
  }
  /// Sends a heartbeat carrying `state` now (kInitialising: the boot-up frame) and restarts the
  /// period from `now_ns`. @returns the sink's status.
  SendStatus Send(NmtState state, std::int64_t now_ns) noexcept;
  /// An NMT state change: with periodic production on, the new state is sent at once (and the
  /// period restarts); without it nothing is sent.
  void OnStateChange(NmtState state, std::int64_t now_ns) noexcept {
    if (period_ns_ > 0) (void)Send(state, now_ns);
  }
  /// Sends the periodic heartbeat when due: without drift while on time, from `now_ns` when a
  /// period or more late (no burst catches up).
  void Poll(NmtState state, std::int64_t now_ns) noexcept;

  /// The period [ns]; 0 = off.
  [[nodiscard]] std::int64_t PeriodNs() const noexcept { return period_ns_; }
  /// When the next periodic heartbeat is due [ns] (meaningful while the period is not 0).
  [[nodiscard]] std::int64_t NextDueNs() const noexcept { return next_ns_; }
  /// Heartbeat and boot-up frames handed to the sink (refused ones included).
  [[nodiscard]] std::uint64_t Sent() const noexcept { return sent_; }

 private:
  std::uint8_t node_id_;
  FrameSink& sink_;
  std::int64_t period_ns_ = 0;
  std::int64_t next_ns_ = 0;
  std::uint64_t sent_ = 0;
};

}  // namespace exo::hil::canopen
