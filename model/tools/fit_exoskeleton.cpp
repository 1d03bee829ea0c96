// exo-fit-exoskeleton: writes the exoskeleton configuration fitted to one subject: every
// adjustable segment of the base configuration (config/exoskeleton.yaml) set to the subject's
// segment length (config/subjects.yaml), clamped to the tube's stroke (docs/models.md
// "Per-subject fit"). exo-sim and exo-controller read the written file as their `exoskeleton`.
//
//   exo-fit-exoskeleton --subject N [--subjects FILE] [--exoskeleton FILE] [--output FILE]
//
// The written file names the URDF by its absolute path, so it can live anywhere. Without
// --output it goes to standard output. Exit status 0 on success, 1 on a configuration error
// (message on standard error), 2 on a usage error.

#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "exo/cli/tool_options.hpp"
#include "exo/model/exoskeleton_fit.hpp"
#include "exo/support/input_files.hpp"

namespace {

constexpr exo::cli::ToolText kText{
    .name = "exo-fit-exoskeleton",
    .synopsis =
        "exo-fit-exoskeleton --subject N [--subjects config/subjects.yaml]\n"
        "                    [--exoskeleton config/exoskeleton.yaml] [--output FILE]",
    .description =
        "Writes the exoskeleton configuration fitted to subject N: each adjustable segment set "
        "to the subject's segment length, clamped to its stroke (docs/models.md).",
    .footer =
        "exit status: 0 the configuration was written; 1 configuration error (message on "
        "standard\nerror); 2 bad usage.",
    .column = 19,
};

}  // namespace

int main(int argc, char** argv) {
  std::string subjects_path = "config/subjects.yaml";
  std::string exoskeleton_path = "config/exoskeleton.yaml";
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
    app->add_option("--exoskeleton", exoskeleton_path,
                    "the base configuration (URDF, segments, strokes); default: "
                    "config/exoskeleton.yaml")
        ->type_name("FILE");
    app->add_option("--output", output, "write the configuration to FILE; default: standard output")
        ->type_name("FILE");
    if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
  } catch (const std::exception& e) {
    std::cerr << "exo-fit-exoskeleton: " << e.what() << "\n";
    return 2;
  }
  try {
    if (!output.empty()) exo::support::CheckOutputFile(output, "--output");
    const exo::model::SubjectsFile file = exo::model::LoadSubjects(subjects_path);
    const exo::model::Subject& subject = exo::model::FindSubject(file, subject_id);
    const exo::model::ExoskeletonConfig base = exo::model::LoadExoskeletonConfig(exoskeleton_path);
    const exo::model::ExoskeletonFit fit = exo::model::FitExoskeleton(base, subject, file.settings);
    const std::string urdf = std::filesystem::absolute(base.urdf_path).lexically_normal().string();
    const std::string text = exo::model::WriteExoskeletonConfig(
        fit, urdf, "subject " + std::to_string(subject_id) + " of " + subjects_path);
    for (const exo::model::FittedSegment& s : fit.segments) {
      if (s.clamped) {
        std::cerr << "exo-fit-exoskeleton: subject " << subject_id << ": " << s.name << " "
                  << s.wanted << " m is outside the stroke; set to " << s.length << " m\n";
      }
    }
    if (output.empty()) {
      std::cout << text;
      return std::cout ? 0 : 1;
    }
    std::ofstream out(output, std::ios::binary);
    out << text;
    if (!out) {
      std::cerr << "exo-fit-exoskeleton: " << output << ": cannot write\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-fit-exoskeleton: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
