// exo-make-arm: writes the URDF of one subject's arm, generated from config/subjects.yaml.
//
//   exo-make-arm --subject N [--subjects FILE] [--output FILE]
//
// Without --output the URDF goes to standard output. Exit status 0 on success, 1 on a
// configuration error (message on standard error), 2 on a usage error.

#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>

#include "exo/model/human_arm.hpp"

namespace {

constexpr std::string_view kUsage =
    "usage: exo-make-arm --subject N [--subjects config/subjects.yaml] [--output FILE]\n";

}  // namespace

int main(int argc, char** argv) {
  std::string subjects_path = "config/subjects.yaml";
  std::string output;
  int subject_id = -1;
  bool have_subject = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--subject" && has_value) {
      try {
        subject_id = std::stoi(argv[++i]);
        have_subject = true;
      } catch (const std::exception&) {
        std::cerr << "exo-make-arm: --subject expects an integer\n" << kUsage;
        return 2;
      }
    } else if (arg == "--subjects" && has_value) {
      subjects_path = argv[++i];
    } else if (arg == "--output" && has_value) {
      output = argv[++i];
    } else if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else {
      std::cerr << "exo-make-arm: unexpected argument '" << arg << "'\n" << kUsage;
      return 2;
    }
  }
  if (!have_subject) {
    std::cerr << "exo-make-arm: --subject is required\n" << kUsage;
    return 2;
  }
  try {
    const exo::model::SubjectsFile file = exo::model::LoadSubjects(subjects_path);
    const exo::model::Subject& subject = exo::model::FindSubject(file, subject_id);
    const std::string urdf = exo::model::GenerateArmUrdf(subject, file.settings);
    if (output.empty()) {
      std::cout << urdf;
      return std::cout ? 0 : 1;
    }
    std::ofstream out(output, std::ios::binary);
    out << urdf;
    if (!out) {
      std::cerr << "exo-make-arm: " << output << ": cannot write\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-make-arm: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
