// Fuzz target: exo-controller's configuration loaders over one file (config/controller.yaml):
// LoadControllerConfig() (exo/controller/runtime/controller_config.hpp), LoadSafetyConfig()
// (safety/supervisor_config.hpp, section `safety`) and LoadSignalConfig()
// (signals/signal_chain.hpp, section `signals`), each on its own, then the signal chain's
// period-dependent check when the controller's part loaded. The input is a configuration file
// (written to a scratch file: the loaders take a path). Each loader must load or throw
// exo::support::ConfigError naming the file; ValidateSignalConfig() may only throw ConfigError.
#include <cstddef>
#include <cstdint>
#include <exception>

#include "exo/controller/runtime/controller_config.hpp"
#include "exo/controller/safety/supervisor_config.hpp"
#include "exo/controller/signals/signal_chain.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTarget = "controller_config";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::controller;
  static exo::fuzz::ScratchFile file("controller.yaml");
  const auto& path = file.Write(data, size);
  ControllerConfig controller;
  const bool controller_ok = exo::fuzz::LoadsOrConfigError(
      kTarget, path, [&] { controller = LoadControllerConfig(path); });
  (void)exo::fuzz::LoadsOrConfigError(kTarget, path, [&] { (void)LoadSafetyConfig(path); });
  SignalConfig signals;
  const bool signals_ok =
      exo::fuzz::LoadsOrConfigError(kTarget, path, [&] { signals = LoadSignalConfig(path); });
  if (controller_ok && signals_ok) {
    try {
      ValidateSignalConfig(signals, controller.period_us * 1e-6);
    } catch (const exo::support::ConfigError&) {
    } catch (const std::exception& e) {
      exo::fuzz::Undocumented(kTarget, e);
    }
  }
  return 0;
}
