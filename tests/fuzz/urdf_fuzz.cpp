// Fuzz target: the URDF loading path of exo::model: LoadUrdfString() (urdfdom, then
// ValidateUrdf(), exo/model/urdf_loader.hpp), the exoskeleton's segment lengths of
// config/exoskeleton.yaml applied to it (ApplySegmentLengths(), exo/model/exoskeleton_config.hpp),
// and the 9-joint model built from it (Model<9>::FromUrdf(), exo/model/model.hpp), whose mass
// matrix at the zero pose must then be finite. The input is a URDF document. Each step must
// succeed or throw std::runtime_error naming the source.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>

#include "exo/model/dynamics.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/model.hpp"
#include "exo/model/urdf_loader.hpp"
#include "fuzz_support.hpp"

namespace {

constexpr const char* kTarget = "urdf";
constexpr const char* kSource = "fuzz.urdf";

// Runs `step`: true when it returned, false when it threw std::runtime_error naming `source`.
template <typename Step>
bool Succeeds(Step&& step) {
  try {
    step();
    return true;
  } catch (const std::runtime_error& e) {
    exo::fuzz::CheckNamesSource(kTarget, e, kSource);
    return false;
  } catch (const std::exception& e) {
    exo::fuzz::Undocumented(kTarget, e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::model;
  static const ExoskeletonConfig exoskeleton =
      LoadExoskeletonConfig(std::string(exo::fuzz::kSourceDir) + "/config/exoskeleton.yaml");
  const std::string xml(reinterpret_cast<const char*>(data), size);
  std::shared_ptr<urdf::ModelInterface> urdf;
  if (!Succeeds([&] { urdf = LoadUrdfString(xml, kSource); })) return 0;
  (void)Succeeds([&] { ApplySegmentLengths(exoskeleton, *urdf, kSource); });
  (void)Succeeds([&] {
    const Model<9> model = Model<9>::FromUrdf(*urdf, kSource);
    Data<9> state;
    if (!MassMatrix(model, state, Model<9>::JointVector::Zero()).allFinite()) {
      exo::fuzz::Fail(kTarget, "accepted a model whose mass matrix is not finite");
    }
  });
  return 0;
}
