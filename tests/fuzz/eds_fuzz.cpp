// Fuzz target: the CiA 306 EDS loader (exo/hil/canopen/eds.hpp: IniFile and the CiA 306 rules),
// then a SlaveNode over the dictionary it built. The input is an EDS file (written to a
// scratch file: the loader takes a path). LoadEdsDevice() must build a dictionary or throw
// EdsError naming the file; SlaveNode's constructor may refuse the dictionary with OdError (a
// missing mandatory object, a communication object of the wrong type), and a node it accepts
// must start and run.
#include <cstddef>
#include <cstdint>
#include <exception>

#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/slave_node.hpp"
#include "fuzz_support.hpp"

namespace {

constexpr const char* kTarget = "eds";

class NullSink final : public exo::hil::canopen::FrameSink {
 public:
  exo::hil::SendStatus Send(const exo::hil::CanFrame& /*frame*/) noexcept override {
    return exo::hil::SendStatus::kOk;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::hil::canopen;
  static exo::fuzz::ScratchFile file("fuzz.eds");
  const auto& path = file.Write(data, size);
  EdsDevice device;
  try {
    device = LoadEdsDevice(path, 5);
  } catch (const EdsError& e) {
    exo::fuzz::CheckNamesSource(kTarget, e, path);
    return 0;
  } catch (const std::exception& e) {
    exo::fuzz::Undocumented(kTarget, e);
  }
  NullSink sink;
  try {
    SlaveNode node(device.od, 5, sink);
    node.Start(0);
    node.Poll(1'000'000'000);
  } catch (const OdError& e) {
    return 0;
  } catch (const std::exception& e) {
    exo::fuzz::Undocumented(kTarget, e);
  }
  return 0;
}
