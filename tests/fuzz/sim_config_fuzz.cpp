// Fuzz target: exo-sim's configuration loader (exo/sim/devices/sim_config.hpp, config/sim.yaml)
// through its text entry point ParseSimConfig(), paths relative to config/. The input is a
// configuration file. It must load or throw SimConfigError (exo::support::ConfigError) naming
// the source; an accepted configuration must give a positive, finite physics sub-step.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "exo/sim/devices/sim_config.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTarget = "sim_config";
constexpr const char* kSource = "fuzz_sim.yaml";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::sim::devices;
  const std::string text(reinterpret_cast<const char*>(data), size);
  SimConfig config;
  if (!exo::fuzz::LoadsOrConfigError(kTarget, kSource, [&] {
        config = ParseSimConfig(text, kSource, std::string(exo::fuzz::kSourceDir) + "/config");
      })) {
    return 0;
  }
  const double step = config.SubStep();
  if (!std::isfinite(step) || step <= 0.0) exo::fuzz::Fail(kTarget, "accepted a bad sub-step");
  return 0;
}
