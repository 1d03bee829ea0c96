// Fuzz target: the bus map loader (exo/hil/bus_map.hpp, config/can/bus_map.yaml) through its
// text entry point ParseBusMap(). The input is a bus map. It must load or throw BusMapError
// (exo::support::ConfigError) naming the source; a map it accepts must satisfy
// ValidateBusMap() and be one the frame decoder (exo-candecode) takes.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string_view>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/cia402/frame_decoder.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTarget = "bus_map";
constexpr const char* kSource = "fuzz_bus_map.yaml";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::hil;
  BusMap map;
  if (!exo::fuzz::LoadsOrConfigError(kTarget, kSource, [&] {
        map = ParseBusMap(std::string_view(reinterpret_cast<const char*>(data), size), kSource);
      })) {
    return 0;
  }
  try {
    ValidateBusMap(map, kSource);
    cia402::FrameDecoder decoder(map);
  } catch (const std::exception& e) {
    exo::fuzz::Fail(kTarget, std::string("an accepted map is refused: ") + e.what());
  }
  return 0;
}
