// Fuzz target: the subjects loader (exo/model/human_arm.hpp, config/subjects.yaml), then the
// arm segments of every subject it accepts (what exo-make-arm builds the arm's URDF from).
// The input is a subjects file (written to a scratch file: the loader takes a path). It must
// load or throw exo::support::ConfigError naming the file; every accepted subject must give
// finite, positive segment lengths and masses.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "exo/model/human_arm.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTarget = "subjects";

bool Finite(const exo::model::SegmentInertia& s) {
  return std::isfinite(s.length) && s.length > 0.0 && std::isfinite(s.mass) && s.mass > 0.0 &&
         s.com.allFinite() && s.inertia.allFinite();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace exo::model;
  static exo::fuzz::ScratchFile file("subjects.yaml");
  const auto& path = file.Write(data, size);
  SubjectsFile subjects;
  if (!exo::fuzz::LoadsOrConfigError(kTarget, path, [&] { subjects = LoadSubjects(path); })) {
    return 0;
  }
  for (const Subject& subject : subjects.subjects) {
    const ArmSegments arm = ComputeArmSegments(subject, subjects.settings);
    if (!std::isfinite(arm.clavicle) || !Finite(arm.upper_arm) || !Finite(arm.forearm) ||
        !Finite(arm.hand)) {
      exo::fuzz::Fail(kTarget, "an accepted subject gives a non-finite or empty segment");
    }
  }
  return 0;
}
