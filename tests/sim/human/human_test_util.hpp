#pragma once
// Shared fixtures of the human suite: the repository's subjects and scenarios, the generated
// arm as exo::model model and as URDF for Bullet.

#include <map>
#include <memory>
#include <string>

#include "exo/model/human_arm.hpp"
#include "exo/model/urdf_loader.hpp"
#include "exo/sim/human/scenario.hpp"

namespace exo::sim::human::test {

inline std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

inline const model::SubjectsFile& Subjects() {
  static const model::SubjectsFile file = model::LoadSubjects(SourcePath("config/subjects.yaml"));
  return file;
}

inline std::shared_ptr<urdf::ModelInterface> ArmUrdf(int subject) {
  return model::LoadUrdfString(
      model::GenerateArmUrdf(model::FindSubject(Subjects(), subject), Subjects().settings),
      "human arm, subject " + std::to_string(subject));
}

/// The subject's arm model (cached).
inline std::shared_ptr<const Model9> Arm(int subject) {
  static std::map<int, std::shared_ptr<const Model9>> cache;
  auto& slot = cache[subject];
  if (!slot) slot = std::make_shared<const Model9>(Model9::FromUrdf(*ArmUrdf(subject), "arm"));
  return slot;
}

inline const std::vector<Scenario>& AllScenarios() {
  static const std::vector<Scenario> all = LoadScenarioDirectory(SourcePath("config/scenarios"));
  return all;
}

}  // namespace exo::sim::human::test
