// Scenario files: the repository's set loads; bad files fail naming the file, line and key.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "human_test_util.hpp"

namespace exo::sim::human {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

TEST(ScenarioTest, RepositoryScenariosLoad) {
  const auto& all = test::AllScenarios();
  // 6 pendulum motions x 7 speeds + slider, circle, square, punch, fast circle.
  EXPECT_EQ(all.size(), 47U);
  const Scenario& e = FindScenario(all, "elbow_flexion@3.5");
  EXPECT_EQ(e.task.kind, TaskKind::kElbowFlexion);
  EXPECT_DOUBLE_EQ(e.task.peak_speed, 3.5);
  EXPECT_NEAR(e.task.duration, 5 * PendulumPeriod(e.task), 1e-12);
  EXPECT_EQ(FindScenario(all, "slider_track").task.duration, 21.0);
  EXPECT_THROW(FindScenario(all, "nope"), std::runtime_error);
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& text) {
  const std::string path = Write("bad_scenario.yaml", text);
  try {
    LoadScenarioFile(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(ScenarioTest, BadFilesNameFileLineAndKey) {
  EXPECT_THAT(ErrorOf("name: a\ntask: juggling\nduration_s: 3\n"),
              AllOf(HasSubstr("bad_scenario.yaml:2"), HasSubstr("task"),
                    HasSubstr("unknown task 'juggling'"), HasSubstr("slider_track")));
  EXPECT_THAT(ErrorOf("name: a\ntask: elbow_flexion\npeak_speed: [1.0, 4.0]\ncycles: 5\n"),
              AllOf(HasSubstr("bad_scenario.yaml:3"), HasSubstr("peak_speed"),
                    HasSubstr("outside 0.5 .. 3.5")));
  EXPECT_THAT(ErrorOf("name: a\ntask: punch\nduration_s: 3\nspeeed: 2\n"),
              AllOf(HasSubstr(":4"), HasSubstr("speeed"), HasSubstr("unknown key")));
  EXPECT_THAT(ErrorOf("name: a\ntask: slider_track\n"),
              AllOf(HasSubstr("duration_s"), HasSubstr("missing duration")));
  EXPECT_THAT(ErrorOf("name: a\ntask: elbow_flexion\npeak_speed: 1\nduration_s: 3\nside_m: 2\n"),
              AllOf(HasSubstr(":5"), HasSubstr("side_m"), HasSubstr("not a parameter")));
  EXPECT_THAT(ErrorOf("name: a\ntask: trace_circle\nduration_s: x\n"),
              AllOf(HasSubstr(":3"), HasSubstr("duration_s"), HasSubstr("expected a number")));
  EXPECT_THAT(ErrorOf("name: a\ntask: trace_circle\nduration_s: 9\nplane: diagonal\n"),
              AllOf(HasSubstr("plane"), HasSubstr("frontal, sagittal or horizontal")));
  EXPECT_THAT(ErrorOf("name: a\ntask: punch\nduration_s: 3\nstraps: {ua: {offset_mm: [1, 2]}}\n"),
              AllOf(HasSubstr("straps.ua.offset_mm"), HasSubstr("list of 3 numbers")));
  EXPECT_THAT(ErrorOf("name: a\ntask: punch\nduration_s: 3\nstraps: {xx: {}}\n"),
              AllOf(HasSubstr("straps.xx"), HasSubstr("unknown key")));
  EXPECT_THAT(ErrorOf("name: [a\n"), HasSubstr("(file): not valid YAML"));
  EXPECT_THAT(ErrorOf("name: a\ntask: shoulder_rotation\npeak_speed: 1\ncycles: 2\n"
                      "amplitude_deg: 10\ncenter_deg: 0\nduration_s: 3\n"),
              HasSubstr("either duration_s or cycles"));
}

// Found by the scenarios fuzz target (tests/fuzz): a key that is not a scalar (YAML's "? [x, y]")
// escaped as yaml-cpp's bad conversion, naming neither the file nor the key.
TEST(ScenarioTest, NonScalarKeyIsAnUnknownKeyNamingFileAndLine) {
  EXPECT_THAT(ErrorOf("name: a\ntask: punch\nduration_s: 3\n? [x, y]\n: 1\n"),
              AllOf(HasSubstr("bad_scenario.yaml:4"), HasSubstr("unknown key")));
}

// Found by the scenarios fuzz target in CI: a tagged empty scalar ("name: !x") read as the
// empty string, and a scenario without a name was accepted.
TEST(ScenarioTest, EmptyNameIsRefusedNamingFileAndLine) {
  EXPECT_THAT(ErrorOf("name: !x\ntask: punch\nduration_s: 3\n"),
              AllOf(HasSubstr("bad_scenario.yaml:1"), HasSubstr("name")));
  EXPECT_THAT(ErrorOf("name: ''\ntask: punch\nduration_s: 3\n"),
              AllOf(HasSubstr("bad_scenario.yaml:1"), HasSubstr("name")));
}

TEST(ScenarioTest, StrapOverridesPassThrough) {
  const std::string path = Write(
      "straps.yaml",
      "name: s\ntask: slider_track\nduration_s: 21\n"
      "straps:\n  ua: {offset_mm: [1, 2, 3], offset_deg: [0, 5, 0], stiffness_n_per_mm: [2, 3, "
      "4]}\n  ha: {damping_nms_per_rad: [0.1, 0.1, 0.1]}\n");
  const Scenario s = LoadScenarioFile(path).at(0);
  ASSERT_TRUE(s.straps.ua.has_value());
  EXPECT_EQ(*s.straps.ua->offset_mm, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(*s.straps.ua->offset_deg, Eigen::Vector3d(0, 5, 0));
  EXPECT_EQ(*s.straps.ua->stiffness_n_per_mm, Eigen::Vector3d(2, 3, 4));
  EXPECT_FALSE(s.straps.ua->damping_ns_per_m.has_value());
  EXPECT_FALSE(s.straps.fa.has_value());
  EXPECT_EQ(*s.straps.ha->damping_nms_per_rad, Eigen::Vector3d(0.1, 0.1, 0.1));
}

TEST(ScenarioTest, TaskRejectsARangeOutsideTheJoint) {
  TaskParameters p = DefaultTaskParameters(TaskKind::kElbowFlexion);
  p.pendulum[0].amplitude = 2.0;  // 75 deg +- 115 deg
  EXPECT_THROW(Task(p, test::Arm(1), "too wide"), std::runtime_error);
  p = DefaultTaskParameters(TaskKind::kElbowFlexion);
  p.peak_speed = 3.6;
  EXPECT_THROW(Task(p, test::Arm(1), "too fast"), std::runtime_error);
}

}  // namespace
}  // namespace exo::sim::human
