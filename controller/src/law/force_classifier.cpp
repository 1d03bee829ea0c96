#include "exo/controller/law/force_classifier.hpp"

namespace exo::controller {
namespace {

Wrench Masked(const Wrench& w, std::uint8_t mask) noexcept {
  Wrench out;
  for (int i = 0; i < 6; ++i) out(i) = ((mask >> i) & 1U) != 0U ? w(i) : 0.0;
  return out;
}

}  // namespace

void ForceClassifier::Classify(const std::array<Wrench, kCuffs>& wrench,
                               ClassifiedForces& out) const noexcept {
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const ClassMasks& m = kClassTable[c];
    CuffComponents& o = out.cuff[c];
    o.major = Masked(wrench[c], m.major);
    o.assistant = Masked(wrench[c], m.assistant);
    o.coordination_uncoupled = Masked(wrench[c], m.coordination_uncoupled);
    o.coordination_coupled = Masked(wrench[c], m.coordination_coupled);
    o.redundant = redundant_gain_ * Masked(wrench[c], m.redundant);
  }
}

}  // namespace exo::controller
