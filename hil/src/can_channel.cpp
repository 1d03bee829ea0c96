#include "exo/hil/can_channel.hpp"

namespace exo::hil {

std::size_t CanChannel::SendBatch(std::span<const CanFrame> frames,
                                  std::span<SendStatus> status) noexcept {
  std::size_t ok = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const SendStatus s = Send(frames[i]);
    if (status.size() >= frames.size()) status[i] = s;
    if (s == SendStatus::kOk) ++ok;
  }
  return ok;
}

std::size_t CanChannel::ReceiveBatch(std::span<ReceivedFrame> out) noexcept {
  std::size_t n = 0;
  while (n < out.size() && Receive(out[n])) ++n;
  return n;
}

std::string_view ToString(SendStatus s) noexcept {
  switch (s) {
    case SendStatus::kOk: return "ok";
    case SendStatus::kBufferFull: return "transmit buffer full";
    case SendStatus::kBusOff: return "bus-off";
    case SendStatus::kInvalidFrame: return "invalid frame";
    case SendStatus::kError: return "OS error";
  }
  return "unknown";
}

std::string_view ToString(BusState s) noexcept {
  switch (s) {
    case BusState::kErrorActive: return "error active";
    case BusState::kErrorWarning: return "error warning";
    case BusState::kErrorPassive: return "error passive";
    case BusState::kBusOff: return "bus-off";
  }
  return "unknown";
}

BusState NextBusState(BusState previous, const CanFrame& f) noexcept {
  if (!f.error) return previous;
  if ((f.id & can_err::kBusOff) != 0U) return BusState::kBusOff;
  if ((f.id & can_err::kRestarted) != 0U) return BusState::kErrorActive;
  if ((f.id & can_err::kCtrl) != 0U) {
    const std::uint8_t c = f.data[1];
    if ((c & (can_err::kCtrlRxPassive | can_err::kCtrlTxPassive)) != 0U) {
      return BusState::kErrorPassive;
    }
    if ((c & (can_err::kCtrlRxWarning | can_err::kCtrlTxWarning)) != 0U) {
      return BusState::kErrorWarning;
    }
    if ((c & can_err::kCtrlActive) != 0U) return BusState::kErrorActive;
  }
  return previous;
}

}  // namespace exo::hil
