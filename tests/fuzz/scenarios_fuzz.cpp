// Fuzz target: the scenario loader (exo/sim/human/scenario.hpp, config/scenarios/*.yaml). The
// input is a scenario file (written to a scratch file: the loader takes a path). It must load or
// throw exo::support::ConfigError naming the file; every scenario it accepts must have a name
// and a finite, positive duration.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "exo/sim/human/scenario.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::sim;
  static exo::fuzz::ScratchFile file("scenario.yaml");
  const auto& path = file.Write(data, size);
  std::vector<human::Scenario> scenarios;
  if (!exo::fuzz::LoadsOrConfigError("scenarios", path,
                                     [&] { scenarios = human::LoadScenarioFile(path); })) {
    return 0;
  }
  for (const auto& s : scenarios) {
    if (s.name.empty() || !std::isfinite(s.task.duration) || s.task.duration <= 0.0) {
      exo::fuzz::Fail("scenarios", "accepted a scenario without a name or a duration");
    }
  }
  return 0;
}
