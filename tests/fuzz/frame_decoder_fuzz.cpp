// Fuzz target: the CiA 301 / CiA 402 / RFT frame decoder behind exo-candecode
// (exo/hil/cia402/frame_decoder.hpp) over the default bus map. The input is a sequence of
// frame records (fuzz_support.hpp FrameRecords; the selector picks the interface: the map's
// buses, one it does not know, or none), fed to one decoder in order (it keeps the sensors'
// response pairing across frames). Every description must be one line of text.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/cia402/frame_decoder.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exo::hil::BusMap map = exo::hil::DefaultBusMap();
  static const std::vector<std::string> ifaces = [] {
    std::vector<std::string> names;
    for (const auto& bus : map.buses) names.push_back(bus.name);
    names.resize(3, "can9");  // a bus the map does not know
    names.emplace_back();     // no interface given
    return names;
  }();
  exo::hil::cia402::FrameDecoder decoder(map);
  exo::fuzz::FrameRecords records(data, size);
  exo::hil::CanFrame frame;
  unsigned selector = 0;
  while (records.Next(frame, selector)) {
    const std::string line = decoder.Describe(ifaces[selector], frame);
    if (line.empty() || line.find_first_of("\n\r") != std::string::npos) {
      exo::fuzz::Fail("frame_decoder", "description is not one line: '" + line + "'");
    }
  }
  return 0;
}
