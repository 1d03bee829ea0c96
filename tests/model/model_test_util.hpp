#pragma once
// Shared fixtures of the model suite: the repository's URDFs and configuration, and random
// states within the joint limits.

#include <random>
#include <string>

#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/human_arm.hpp"
#include "exo/model/model.hpp"
#include "exo/model/urdf_loader.hpp"

namespace exo::model::test {

using Model9 = Model<9>;
using Vector9 = Model9::JointVector;

inline std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

/// The exoskeleton as configured by config/exoskeleton.yaml (segment lengths applied).
inline std::shared_ptr<urdf::ModelInterface> ConfiguredExoskeletonUrdf() {
  return LoadConfiguredExoskeleton(SourcePath("config/exoskeleton.yaml"));
}

inline const Model9& Exoskeleton() {
  static const Model9 model = Model9::FromUrdf(*ConfiguredExoskeletonUrdf(), "exoskeleton");
  return model;
}

inline const SubjectsFile& Subjects() {
  static const SubjectsFile file = LoadSubjects(SourcePath("config/subjects.yaml"));
  return file;
}

/// URDF text of a subject's arm from config/subjects.yaml.
inline std::string ArmUrdfText(int subject) {
  return GenerateArmUrdf(FindSubject(Subjects(), subject), Subjects().settings);
}

inline std::shared_ptr<urdf::ModelInterface> ArmUrdf(int subject) {
  return LoadUrdfString(ArmUrdfText(subject), "human arm, subject " + std::to_string(subject));
}

inline Model9 HumanArm(int subject) { return Model9::FromUrdf(*ArmUrdf(subject), "human arm"); }

/// Uniform positions within the limits, velocities up to +-max_v, accelerations up to +-max_a.
class RandomStates {
 public:
  explicit RandomStates(unsigned seed) : rng_(seed) {}
  Vector9 Positions(const Model9& model) {
    Vector9 q;
    for (int i = 0; i < 9; ++i) {
      q(i) = model.lower_limit()(i) + Unit() * (model.upper_limit()(i) - model.lower_limit()(i));
    }
    return q;
  }
  Vector9 Symmetric(double bound) {
    Vector9 v;
    for (int i = 0; i < 9; ++i) v(i) = (2.0 * Unit() - 1.0) * bound;
    return v;
  }

 private:
  double Unit() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  std::mt19937 rng_;
};

}  // namespace exo::model::test
