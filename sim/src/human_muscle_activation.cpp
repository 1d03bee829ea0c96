#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "exo/sim/human/muscle_activation.hpp"

namespace exo::sim::human {

double FlexorGroup::Strength() const noexcept {
  double sum = 0.0;
  const int n = std::clamp(num_muscles, 0, kMaxMuscles);
  for (int i = 0; i < n; ++i) {
    const Muscle& m = muscles[static_cast<std::size_t>(i)];
    sum += m.max_force_n * m.moment_arm_m;
  }
  return sum;
}

MuscleActivationParams LiteratureFlexorGroups() {
  // Maximum isometric forces [N]: Holzbaur, Murray and Delp 2005. Moment arms [m]: the
  // representative values of the header's comment.
  MuscleActivationParams p;
  p.elbow.muscles = {{{"BIClong", 624.3, 0.040},
                      {"BICshort", 435.6, 0.040},
                      {"BRA", 987.3, 0.020},
                      {"BRD", 261.3, 0.060}}};
  p.elbow.num_muscles = 4;
  p.shoulder.muscles = {{{"DELT1", 1142.6, 0.020},
                         {"PECM1", 983.4, 0.020},
                         {"CORB", 242.5, 0.015},
                         {"BIClong", 624.3, 0.020},
                         {"BICshort", 435.6, 0.015}}};
  p.shoulder.num_muscles = 5;
  return p;
}

namespace {

void Scale(FlexorGroup& group, double max_nm, const char* joint) {
  if (!std::isfinite(max_nm) || max_nm <= 0.0) {
    throw std::runtime_error(std::string("muscle activation: the ") + joint +
                             " maximum flexion torque must be finite and > 0, got " +
                             std::to_string(max_nm));
  }
  const double factor = max_nm / group.Strength();
  for (int i = 0; i < group.num_muscles; ++i) {
    group.muscles[static_cast<std::size_t>(i)].max_force_n *= factor;
  }
}

void Check(const FlexorGroup& group, const char* joint) {
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error(std::string("muscle activation: ") + joint + " flexors: " + what);
  };
  if (group.num_muscles < 1 || group.num_muscles > FlexorGroup::kMaxMuscles) {
    fail(std::to_string(group.num_muscles) + " muscles (expected 1 .. " +
         std::to_string(FlexorGroup::kMaxMuscles) + ")");
  }
  for (int i = 0; i < group.num_muscles; ++i) {
    const Muscle& m = group.muscles[static_cast<std::size_t>(i)];
    if (!std::isfinite(m.max_force_n) || m.max_force_n < 0.0 || !std::isfinite(m.moment_arm_m) ||
        m.moment_arm_m < 0.0) {
      fail(std::string(m.name) + ": force and moment arm must be finite and >= 0");
    }
  }
  if (!(group.Strength() > 0.0)) fail("no strength (sum of F r is 0)");
}

}  // namespace

MuscleActivationParams ScaledFlexorGroups(double elbow_max_flexion_nm,
                                          double shoulder_max_flexion_nm) {
  MuscleActivationParams p = LiteratureFlexorGroups();
  Scale(p.elbow, elbow_max_flexion_nm, "elbow");
  Scale(p.shoulder, shoulder_max_flexion_nm, "shoulder");
  return p;
}

MuscleActivationModel::MuscleActivationModel(const MuscleActivationParams& params)
    : params_(params) {
  Check(params_.elbow, "elbow");
  Check(params_.shoulder, "shoulder");
}

double MuscleActivationModel::GroupActivation(const FlexorGroup& group,
                                              double flexion_nm) noexcept {
  if (!std::isfinite(flexion_nm) || flexion_nm <= 0.0) return 0.0;
  const double strength = group.Strength();
  if (!(strength > 0.0)) return 0.0;
  return std::min(1.0, flexion_nm / strength);
}

MuscleActivation MuscleActivationModel::Compute(double elbow_flexion_nm,
                                                double shoulder_flexion_nm) const noexcept {
  return {100.0 * GroupActivation(params_.elbow, elbow_flexion_nm),
          100.0 * GroupActivation(params_.shoulder, shoulder_flexion_nm)};
}

}  // namespace exo::sim::human
