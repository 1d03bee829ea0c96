#pragma once
// A frame sink for the simbus tests: keeps every frame a device sends, in order.

#include <vector>

#include "exo/hil/can_channel.hpp"
#include "exo/hil/can_frame.hpp"
#include "exo/hil/canopen/frame_sink.hpp"

namespace exo::sim::test {

/// A sink that keeps what it gets.
class CaptureSink final : public hil::canopen::FrameSink {
 public:
  hil::SendStatus Send(const hil::CanFrame& frame) noexcept override {
    frames.push_back(frame);
    return hil::SendStatus::kOk;
  }
  std::vector<hil::CanFrame> frames;
};

}  // namespace exo::sim::test
