// config/exoskeleton.yaml: segment lengths reach the kinematics; bad settings fail naming the
// file, the key and the joint.

#include "exo/model/exoskeleton_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "exo/model/kinematics.hpp"
#include "model_test_util.hpp"
#include "scratch_dir.hpp"

namespace exo::model {
namespace {

using ::testing::HasSubstr;

/// Writes a config next to a copy of the repository's URDF path and returns its path.
std::string WriteConfig(const std::string& name, const std::string& segments) {
  const std::filesystem::path path = ::exo::test::ScratchDir() / name;
  std::ofstream(path) << "urdf: " << test::SourcePath("urdf/exoskeleton.urdf") << "\n"
                      << "segment_lengths:\n"
                      << segments;
  return path.string();
}

std::string ConfigError(const std::string& segments) {
  const std::string path = WriteConfig("exo_config_bad.yaml", segments);
  std::string message;
  try {
    LoadConfiguredExoskeleton(path);
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  return message;
}

TEST(ExoskeletonConfigTest, SegmentLengthsSetTheJointDistances) {
  const std::string path =
      WriteConfig("exo_config_lengths.yaml",
                  "  shoulder_width: {joint: SH1, length: 0.15, min: 0.14, max: 0.2}\n"
                  "  upper_arm: {joint: EL2, length: 0.29, min: 0.27, max: 0.36}\n"
                  "  forearm: {joint: WR2, length: 0.25, min: 0.23, max: 0.3}\n");
  const Model<9> exo = Model<9>::FromUrdf(*LoadConfiguredExoskeleton(path), path);
  std::filesystem::remove(path);
  Data<9> data;
  test::RandomStates random(51);
  ForwardKinematics(exo, data, random.Positions(exo));
  auto distance = [&](const char* a, const char* b) {
    return (data.position_world[exo.JointIndex(a)] - data.position_world[exo.JointIndex(b)]).norm();
  };
  // Rigid distances between joint centres, round-off only.
  EXPECT_NEAR(distance("SC2", "SH1"), 0.15, 1e-14);
  EXPECT_NEAR(distance("EL1", "EL2"), 0.29, 1e-14);
  EXPECT_NEAR(distance("WR1", "WR2"), 0.25, 1e-14);
}

TEST(ExoskeletonConfigTest, RepositoryConfigFitsVolunteerOne) {
  const Model<9>& exo = test::Exoskeleton();
  Data<9> data;
  ForwardKinematics(exo, data, test::Vector9::Zero());
  EXPECT_NEAR(
      (data.position_world[exo.JointIndex("EL1")] - data.position_world[exo.JointIndex("EL2")])
          .norm(),
      0.318, 1e-14);
  EXPECT_NEAR(
      (data.position_world[exo.JointIndex("EL2")] - data.position_world[exo.JointIndex("WR2")])
          .norm(),
      0.261, 1e-14);
}

TEST(ExoskeletonConfigTest, UnknownJointNamesTheFileKeyAndJoint) {
  const std::string message =
      ConfigError("  upper_arm: {joint: EL3, length: 0.3, min: 0.27, max: 0.36}\n");
  EXPECT_THAT(message, HasSubstr("exo_config_bad.yaml:3: segment_lengths.upper_arm.joint: joint "
                                 "'EL3' is not in"));
  EXPECT_THAT(message, HasSubstr("(joints: "));
}

TEST(ExoskeletonConfigTest, LengthOutsideTheStrokeIsRejected) {
  EXPECT_THAT(ConfigError("  upper_arm: {joint: EL2, length: 0.4, min: 0.27, max: 0.36}\n"),
              HasSubstr("exo_config_bad.yaml:3: segment_lengths.upper_arm.length: 0.4 m is "
                        "outside the adjustable range [0.27, 0.36] m"));
}

TEST(ExoskeletonConfigTest, SegmentWithoutLengthToScaleIsRejected) {
  EXPECT_THAT(ConfigError("  elbow: {joint: EL1, length: 0.3, min: 0.27, max: 0.36}\n"),
              HasSubstr("joint 'EL1' has a zero origin translation"));
}

TEST(ExoskeletonConfigTest, MisspelledKeysAndMissingValuesAreRejected) {
  EXPECT_THAT(ConfigError("  upper_arm: {joint: EL2, lenght: 0.3, min: 0.27, max: 0.36}\n"),
              HasSubstr("exo_config_bad.yaml:3: segment_lengths.upper_arm.lenght: unknown key"));
  EXPECT_THAT(ConfigError("  upper_arm: {joint: EL2, min: 0.27, max: 0.36}\n"),
              HasSubstr("length: missing"));
  EXPECT_THAT(ConfigError("  upper_arm: {joint: EL2, length: long, min: 0.27, max: 0.36}\n"),
              HasSubstr("segment_lengths.upper_arm.length: expected a number, got 'long'"));
  try {
    LoadExoskeletonConfig("/nonexistent/exoskeleton.yaml");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/exoskeleton.yaml: (file): does not exist"));
  }
}

}  // namespace
}  // namespace exo::model
