// Fuzz target: exo-sim's fault specification parser (ParseFaultSpec(),
// exo/sim/devices/fault_injection.hpp; `--fault` and sim.yaml's `faults`). The input is one
// spelling. It must parse or throw std::invalid_argument naming the spelling ("fault '...'");
// a parsed fault must start at a finite time >= 0 and have a finite duration and value.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string_view>

#include "exo/sim/devices/fault_injection.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::sim::devices;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const FaultSpec spec = ParseFaultSpec(text);
    if (!std::isfinite(spec.start_s) || spec.start_s < 0.0 || !std::isfinite(spec.duration_s) ||
        !std::isfinite(spec.value) || spec.target.empty()) {
      exo::fuzz::Fail("fault_spec", "accepted a fault without a target or with a bad number");
    }
  } catch (const std::invalid_argument& e) {
    exo::fuzz::CheckNamesSource("fault_spec", e, "fault '");
  } catch (const std::exception& e) {
    exo::fuzz::Undocumented("fault_spec", e);
  }
  return 0;
}
