// Fuzz target: the control law's configuration loader (exo/controller/law/law_config.hpp,
// config/controller_law.yaml). The input is a law file (written to a scratch file: the loader
// takes a path). It must load or throw exo::support::ConfigError naming the file; what it
// accepts must pass ValidateControlLawConfig().
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "exo/controller/law/law_config.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTarget = "law_config";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::controller;
  static exo::fuzz::ScratchFile file("controller_law.yaml");
  const auto& path = file.Write(data, size);
  ControlLawConfig config;
  if (!exo::fuzz::LoadsOrConfigError(kTarget, path, [&] { config = LoadControlLawConfig(path); })) {
    return 0;
  }
  try {
    ValidateControlLawConfig(config);
  } catch (const std::exception& e) {
    exo::fuzz::Fail(kTarget, std::string("an accepted file fails validation: ") + e.what());
  }
  return 0;
}
