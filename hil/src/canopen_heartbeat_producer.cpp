#include "exo/hil/canopen/heartbeat_producer.hpp"
#include "exo/hil/canopen/nmt.hpp"

namespace exo::hil::canopen {

SendStatus HeartbeatProducer::Send(NmtState state, std::int64_t now_ns) noexcept {
  ++sent_;
  const SendStatus status = sink_.Send(HeartbeatFrame(node_id_, state));
  next_ns_ = now_ns + period_ns_;
  return status;
}

void HeartbeatProducer::Poll(NmtState state, std::int64_t now_ns) noexcept {
  if (period_ns_ <= 0 || now_ns < next_ns_) return;
  const std::int64_t due_ns = next_ns_;
  ++sent_;
  (void)sink_.Send(HeartbeatFrame(node_id_, state));
  next_ns_ = now_ns - due_ns < period_ns_ ? due_ns + period_ns_ : now_ns + period_ns_;
}

}  // namespace exo::hil::canopen
