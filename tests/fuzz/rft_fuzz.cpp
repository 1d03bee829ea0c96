// Fuzz target: the Robotous RFT host-side response decoder and sensor-side command decoder
// (exo/hil/rft/robotous_rft.hpp) of the default upper-arm sensor. The input is a sequence of
// frame records (fuzz_support.hpp FrameRecords); the selector replaces the id with the
// sensor's own (0 keep, 1 response 1, 2 response 2, 3 command) so that most frames reach the
// decoder. A decoded reading must be finite and within the int16 wire range.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "exo/hil/rft/robotous_rft.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::hil::rft;
  static const RobotousRft rft(RftParams{});
  const RftIds& ids = rft.params().ids;
  FtDecodeState state;
  exo::fuzz::FrameRecords records(data, size);
  exo::hil::CanFrame frame;
  unsigned selector = 0;
  while (records.Next(frame, selector)) {
    if (selector != 0 && !frame.error) {
      frame.extended = false;
      frame.id = selector == 1 ? ids.response1 : selector == 2 ? ids.response2 : ids.command;
    }
    FtReading reading;
    if (rft.Decode(frame, state, reading) == DecodeStatus::kReading) {
      for (int i = 0; i < 6; ++i) {
        const double limit =
            (i < 3 ? 32768.0 / kRftForceCountsPerN : 32768.0 / kRftTorqueCountsPerNm);
        if (!std::isfinite(reading.wrench[i]) || std::abs(reading.wrench[i]) > limit) {
          exo::fuzz::Fail("rft", "reading outside the wire range");
        }
      }
    }
    if (state.identity_length > kRftSerialChars) exo::fuzz::Fail("rft", "identity too long");
    (void)rft.DecodeCommand(frame);
  }
  return 0;
}
