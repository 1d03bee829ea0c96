// exo-make-arm: writes the URDF of one subject's arm, generated from config/subjects.yaml.
//
//   exo-make-arm --subject N [--subjects FILE] [--output FILE]
//
// Without --output the URDF goes to standard output. Exit status 0 on success, 1 on a
// configuration error (message on standard error), 2 on a usage error.

#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "exo/cli/tool_options.hpp"
#include "exo/model/human_arm.hpp"
#include "exo/support/input_files.hpp"

namespace {

constexpr exo::cli::ToolText kText{
    .name = "exo-make-arm",
    .synopsis = "exo-make-arm --subject N [--subjects config/subjects.yaml] [--output FILE]",
    .description =
        "Writes the URDF of subject N's arm, generated from the subjects file "
        "(docs/models.md).",
    .footer =
        "exit status: 0 the URDF was written; 1 configuration error (message on standard "
        "error);\n2 bad usage.",
    .column = 19,
};

}  // namespace

int main(int argc, char** argv) {
  std::string subjects_path = "config/subjects.yaml";
  std::string output;
  int subject_id = -1;
  try {
    const std::unique_ptr<CLI::App> app = exo::cli::MakeApp(kText);
    app->add_option("--subject", subject_id, "subject id of the subjects file; required")
        ->type_name("N")
        ->required()
        ->transform(exo::cli::IntegerIn(1, 1'000'000));  // the subjects file's ids
    app->add_option("--subjects", subjects_path, "the subjects file; default: config/subjects.yaml")
        ->type_name("FILE");
    app->add_option("--output", output, "write the URDF to FILE; default: standard output")
        ->type_name("FILE");
    if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
  } catch (const std::exception& e) {
    std::cerr << "exo-make-arm: " << e.what() << "\n";
    return 2;
  }
  try {
    // The output path before anything is generated (docs/architecture.md "Bad input").
    if (!output.empty()) exo::support::CheckOutputFile(output, "--output");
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
