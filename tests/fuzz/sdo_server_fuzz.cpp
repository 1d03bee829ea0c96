// Fuzz target: a CANopen node fed arbitrary frames: the emulated CiA 402 drive
// (exo/hil/cia402/drive.hpp) of config/devices/cst_drive.eds, node 3, with its SlaveNode's SDO
// server, NMT slave, SYNC, RPDOs, heartbeat consumer and the state machine behind them. The input
// is a sequence of frame records (fuzz_support.hpp FrameRecords); the selector advances the
// clock before the frame (0: not, 1: 1 ms, 2: 100 ms, 3: 2 s, past the SDO and heartbeat
// timeouts), and Poll() runs after each frame. Every frame the node sends must be a valid classic
// frame; nothing it does may throw (noexcept) or touch memory it does not own.
#include <cstddef>
#include <cstdint>
#include <string>

#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/drive.hpp"
#include "fuzz_support.hpp"

namespace {

class CheckingSink final : public exo::hil::canopen::FrameSink {
 public:
  exo::hil::SendStatus Send(const exo::hil::CanFrame& frame) noexcept override {
    if (!frame.Valid() || frame.fd || frame.error || frame.len > exo::hil::kCanMaxDlen) {
      exo::fuzz::Fail("sdo_server", "the node sent an invalid frame");
    }
    return exo::hil::SendStatus::kOk;
  }
};

constexpr std::uint8_t kNode = 3;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exo::hil::canopen::ObjectDictionary prototype = exo::hil::canopen::LoadEds(
      std::string(exo::fuzz::kSourceDir) + "/config/devices/cst_drive.eds", kNode);
  static constexpr std::int64_t kSteps[4] = {0, 1'000'000, 100'000'000, 2'000'000'000};
  CheckingSink sink;
  exo::hil::cia402::Cia402Drive drive(prototype, kNode, sink);
  std::int64_t now = 0;
  drive.Start(now);
  exo::fuzz::FrameRecords records(data, size);
  exo::hil::CanFrame frame;
  unsigned selector = 0;
  while (records.Next(frame, selector)) {
    now += kSteps[selector];
    drive.HandleFrame(frame, now);
    drive.Poll(now);
  }
  return 0;
}
