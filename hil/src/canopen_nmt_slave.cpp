#include "exo/hil/canopen/nmt_slave.hpp"

namespace exo::hil::canopen {

std::optional<NmtCommand> NmtSlave::Accept(const CanFrame& frame) noexcept {
  if (frame.remote || frame.len != 2 || !IsNmtCommand(frame.data[0])) {
    ++stats_.dropped;
    return std::nullopt;
  }
  const std::uint8_t target = frame.data[1];
  if (target != 0 && target != node_id_) return std::nullopt;
  ++stats_.commands;
  return static_cast<NmtCommand>(frame.data[0]);
}

}  // namespace exo::hil::canopen
