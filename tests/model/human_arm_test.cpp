// The generated human arm: the volunteer table's segment lengths, de Leva's masses, centres of
// mass and radii of gyration for that body weight, one YAML entry per new subject, and the
// checked-in URDF of subject 1 equal to what the generator writes.

#include "exo/model/human_arm.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "exo/model/kinematics.hpp"
#include "model_test_util.hpp"
#include "scratch_dir.hpp"

namespace exo::model {
namespace {

using ::testing::HasSubstr;

/// The seed paper's table "Volunteers physical information", typed here independently of
/// config/subjects.yaml: height [cm], weight [kg], upper arm [mm], forearm [mm], male.
struct Volunteer {
  double height_cm, weight_kg, upper_arm_mm, forearm_mm;
  int id;
  bool male;
};
constexpr Volunteer kTable[] = {{175, 65, 318, 261, 1, true},
                                {177, 75, 323, 267, 2, true},
                                {165, 51, 293, 255, 3, false},
                                {163, 48, 290, 251, 4, false},
                                {180, 80, 332, 273, 5, true}};

double Distance(const Data<9>& data, int a, int b) {
  return (data.position_world[a] - data.position_world[b]).norm();
}

TEST(HumanArmTest, SegmentLengthsAreThoseOfTheVolunteerTable) {
  for (const Volunteer& v : kTable) {
    const test::Model9 arm = test::HumanArm(v.id);
    Data<9> data;
    test::RandomStates random(static_cast<unsigned>(v.id));
    ForwardKinematics(arm, data, random.Positions(arm));  // any pose: lengths are rigid
    const int shoulder = arm.JointIndex("shoulder_rotation");
    const int elbow = arm.JointIndex("elbow_flexion");
    const int wrist = arm.JointIndex("wrist_flexion");
    // Distances between joint centres through a chain of rotations: round-off ~1e-16 m.
    EXPECT_NEAR(Distance(data, shoulder, elbow), v.upper_arm_mm / 1000.0, 1e-14) << v.id;
    EXPECT_NEAR(Distance(data, elbow, wrist), v.forearm_mm / 1000.0, 1e-14) << v.id;
  }
}

TEST(HumanArmTest, SegmentMassesAndInertiasAreDeLevasForTheBodyWeight) {
  // de Leva (1996) Table 4, typed independently of the generator: mass fraction, COM fraction
  // from the proximal joint, radii of gyration (sagittal, transverse, longitudinal).
  struct Row {
    double mass, com, r_sag, r_trans, r_long;
  };
  const Row male[3] = {{0.0271, 0.5772, 0.285, 0.269, 0.158},
                       {0.0162, 0.4574, 0.276, 0.265, 0.121},
                       {0.0061, 0.7900, 0.628, 0.513, 0.401}};
  const Row female[3] = {{0.0255, 0.5754, 0.278, 0.260, 0.148},
                         {0.0138, 0.4559, 0.261, 0.257, 0.094},
                         {0.0056, 0.7474, 0.531, 0.454, 0.335}};
  const char* links[3] = {"upper_arm", "forearm", "hand"};
  for (const Volunteer& v : kTable) {
    const auto urdf = test::ArmUrdf(v.id);
    // Hand length: de Leva's mean WJC-MET3 (86.2 mm of 1741 mm stature, 78.0 of 1735) scaled.
    const double lengths[3] = {v.upper_arm_mm / 1000.0, v.forearm_mm / 1000.0,
                               (v.male ? 0.0862 / 1.741 : 0.0780 / 1.735) * v.height_cm / 100.0};
    for (int k = 0; k < 3; ++k) {
      const Row& row = v.male ? male[k] : female[k];
      const urdf::Inertial& in = *urdf->getLink(links[k])->inertial;
      const double l = lengths[k];
      // The URDF holds 9 significant digits: relative 1e-8 covers the rounding.
      EXPECT_NEAR(in.mass, row.mass * v.weight_kg, 1e-8 * in.mass) << links[k];
      EXPECT_NEAR(in.origin.position.z, -row.com * l, 1e-9) << links[k];
      // Upper arm keeps de Leva's anatomical axes (sagittal axis = x); forearm and hand are
      // turned to the neutral forearm of the zero pose (sagittal axis = y).
      const double sag = in.mass * std::pow(row.r_sag * l, 2);
      const double trans = in.mass * std::pow(row.r_trans * l, 2);
      EXPECT_NEAR(k == 0 ? in.ixx : in.iyy, sag, 1e-8 * sag) << links[k];
      EXPECT_NEAR(k == 0 ? in.iyy : in.ixx, trans, 1e-8 * trans) << links[k];
      EXPECT_NEAR(in.izz, in.mass * std::pow(row.r_long * l, 2), 1e-8 * in.izz) << links[k];
    }
  }
}

TEST(HumanArmTest, CheckedInSubjectOneUrdfIsWhatTheGeneratorWrites) {
  std::ifstream in(test::SourcePath("urdf/human_arm_subject1.urdf"));
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), test::ArmUrdfText(1))
      << "urdf/human_arm_subject1.urdf is stale: regenerate it with\n  exo-make-arm --subject 1 "
         "--subjects config/subjects.yaml --output urdf/human_arm_subject1.urdf";
}

TEST(HumanArmTest, CommandLineToolWritesTheSameUrdf) {
  const std::filesystem::path out = ::exo::test::ScratchDir() / "exo_make_arm_test_subject2.urdf";
  const std::string command = std::string(EXO_MAKE_ARM) + " --subject 2 --subjects " +
                              test::SourcePath("config/subjects.yaml") + " --output " +
                              out.string();
  // The test runs single-threaded, so std::system's environment access is safe here.
  ASSERT_EQ(std::system(command.c_str()), 0) << command;  // NOLINT(concurrency-mt-unsafe)
  std::ifstream in(out);
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), test::ArmUrdfText(2));
  std::filesystem::remove(out);
}

TEST(HumanArmTest, MakeArmRefusesASubjectThatIsNoIdAndAnOutputItCannotWrite) {
  // Issue 15: "--subject 1.5" once wrote subject 1's arm with exit 0; an --output in a missing
  // folder was noticed only after the URDF was generated. Both are usage / input errors now.
  const std::filesystem::path out = ::exo::test::ScratchDir() / "arm.urdf";
  const std::string base = std::string(EXO_MAKE_ARM) + " --subjects " +
                           test::SourcePath("config/subjects.yaml") + " 2>/dev/null";
  // The test runs single-threaded, so std::system's environment access is safe here.
  const int fraction =
      std::system((base + " --subject 1.5 --output " + out.string()).c_str());  // NOLINT
  EXPECT_TRUE(WIFEXITED(fraction) && WEXITSTATUS(fraction) == 2) << fraction;
  const int zero = std::system((base + " --subject 0 --output " + out.string()).c_str());  // NOLINT
  EXPECT_TRUE(WIFEXITED(zero) && WEXITSTATUS(zero) == 2) << zero;
  EXPECT_FALSE(std::filesystem::exists(out));
  const int folder =
      std::system((base + " --subject 1 --output /nonexistent/arm.urdf").c_str());  // NOLINT
  EXPECT_TRUE(WIFEXITED(folder) && WEXITSTATUS(folder) == 1) << folder;
}

/// Writes `yaml` to a temporary file and returns its path.
std::string TempYaml(const std::string& name, const std::string& yaml) {
  const std::filesystem::path path = ::exo::test::ScratchDir() / name;
  std::ofstream(path) << yaml;
  return path.string();
}

TEST(HumanArmTest, ANewSubjectIsOneYamlEntry) {
  const std::string path = TempYaml(
      "exo_subjects_new.yaml",
      "subjects:\n"
      "  - {id: 42, sex: female, height: 1.58, mass: 55, upper_arm: 0.28, forearm: 0.24}\n");
  const SubjectsFile file = LoadSubjects(path);
  const test::Model9 arm = test::Model9::FromUrdf(
      *LoadUrdfString(GenerateArmUrdf(FindSubject(file, 42), file.settings), "subject 42"),
      "subject 42");
  EXPECT_NEAR(arm.total_mass(), 55 * (0.0255 + 0.0138 + 0.0056) + 6 * 0.05, 1e-9);
  std::filesystem::remove(path);
}

std::string SubjectsError(const std::string& yaml) {
  const std::string path = TempYaml("exo_subjects_bad.yaml", yaml);
  try {
    LoadSubjects(path);
  } catch (const std::runtime_error& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  return "";
}

TEST(HumanArmTest, BadSubjectEntriesNameTheKey) {
  // Each message names the file and the line of the offending value (issue 15: the subjects
  // file's messages once had no line).
  EXPECT_THAT(SubjectsError("subjects:\n  - {id: 1, sex: male, height: 175, mass: 65, "
                            "upper_arm: 0.3, forearm: 0.26}\n"),
              HasSubstr("exo_subjects_bad.yaml:2: subjects[0].height: expected metres"));
  EXPECT_THAT(SubjectsError("subjects:\n  - {id: 1, sex: male, height: 1.75, mass: 65, "
                            "upper_arm: 318, forearm: 0.26}\n"),
              HasSubstr("subjects[0].upper_arm: expected metres"));
  EXPECT_THAT(SubjectsError("subjects:\n  - {id: 1, sex: other, height: 1.75, mass: 65, "
                            "upper_arm: 0.3, forearm: 0.26}\n"),
              HasSubstr("subjects[0].sex: expected male or female"));
  EXPECT_THAT(SubjectsError("subjects:\n  - {id: 1, sex: male, height: 1.75, weight: 65, "
                            "upper_arm: 0.3, forearm: 0.26}\n"),
              HasSubstr("subjects[0].weight: unknown key"));
  EXPECT_THAT(SubjectsError("subjects:\n  - {id: 1, sex: male, height: 1.75, mass: 65, "
                            "upper_arm: 0.3, forearm: 0.26}\n  - {id: 1, sex: male, height: "
                            "1.75, mass: 65, upper_arm: 0.3, forearm: 0.26}\n"),
              HasSubstr("exo_subjects_bad.yaml:3: subjects[1].id: subject id 1 is used twice"));
  EXPECT_THAT(SubjectsError("model:\n  max_torque: {elbow: 30}\nsubjects:\n  - {id: 1, sex: "
                            "male, height: 1.75, mass: 65, upper_arm: 0.3, forearm: 0.26}\n"),
              HasSubstr("model.max_torque.elbow: unknown key"));
  try {
    (void)FindSubject(test::Subjects(), 6);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no subject with id 6 (ids: 1, 2, 3, 4, 5)"));
  }
}

}  // namespace
}  // namespace exo::model
