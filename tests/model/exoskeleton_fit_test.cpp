// The per-subject fit (exo::model::FitExoskeleton, docs/models.md "Per-subject fit"): the
// adjustable segments of config/exoskeleton.yaml set to each volunteer's segment lengths within
// the tubes' strokes, the fitted exoskeleton's joint centres on the subject's, the written
// configuration read back as the same chain, and the fit tool's file.

#include "exo/model/exoskeleton_fit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/model/kinematics.hpp"
#include "exo/model/urdf_loader.hpp"
#include "model_test_util.hpp"

namespace exo::model {
namespace {

using test::Model9;
using test::Vector9;

ExoskeletonConfig Base() {
  return LoadExoskeletonConfig(test::SourcePath("config/exoskeleton.yaml"));
}

/// The fitted exoskeleton as the simulator and the controller build it (the written file read
/// back through LoadConfiguredExoskeleton).
Model9 FittedExoskeleton(int subject) {
  const ExoskeletonFit fit =
      FitExoskeleton(Base(), FindSubject(test::Subjects(), subject), test::Subjects().settings);
  const std::string path = ::testing::TempDir() + "exo_fit_" + std::to_string(subject) + ".yaml";
  std::ofstream(path) << WriteExoskeletonConfig(fit, Base().urdf_path, "the test");
  const auto urdf = LoadConfiguredExoskeleton(path);
  std::remove(path.c_str());
  return Model9::FromUrdf(*urdf, "fitted exoskeleton");
}

TEST(ExoskeletonFitTest, LengthsAreTheSubjectsSegmentsWithinTheStroke) {
  // The volunteer table (typed here, not read): upper arm and forearm [m], and the clavicle
  // 0.095 x stature.
  const std::array<std::array<double, 3>, 5> expected{{{0.095 * 1.75, 0.318, 0.261},
                                                       {0.095 * 1.77, 0.323, 0.267},
                                                       {0.095 * 1.65, 0.293, 0.255},
                                                       {0.095 * 1.63, 0.290, 0.251},
                                                       {0.095 * 1.80, 0.332, 0.273}}};
  for (int id = 1; id <= 5; ++id) {
    const ExoskeletonFit fit =
        FitExoskeleton(Base(), FindSubject(test::Subjects(), id), test::Subjects().settings);
    ASSERT_EQ(fit.segments.size(), 3U);
    for (std::size_t i = 0; i < 3; ++i) {
      const SegmentLength& s = fit.config.segments[i];
      SCOPED_TRACE("subject " + std::to_string(id) + " " + s.name);
      // Every volunteer is inside the strokes, so the fit is the segment itself (to rounding).
      EXPECT_NEAR(s.length, expected[static_cast<std::size_t>(id - 1)][i], 1e-12);
      EXPECT_FALSE(fit.segments[i].clamped);
      EXPECT_GE(s.length, s.min);
      EXPECT_LE(s.length, s.max);
    }
  }
}

TEST(ExoskeletonFitTest, ClampsToTheStroke) {
  Subject tall = FindSubject(test::Subjects(), 5);
  tall.upper_arm = 0.42;  // beyond the upper-arm tube's 0.36 m
  tall.forearm = 0.20;    // below the forearm tube's 0.23 m
  const ExoskeletonFit fit = FitExoskeleton(Base(), tall, test::Subjects().settings);
  EXPECT_DOUBLE_EQ(fit.config.segments[1].length, 0.36);
  EXPECT_TRUE(fit.segments[1].clamped);
  EXPECT_DOUBLE_EQ(fit.segments[1].wanted, 0.42);
  EXPECT_DOUBLE_EQ(fit.config.segments[2].length, 0.23);
  EXPECT_TRUE(fit.segments[2].clamped);
  EXPECT_NE(WriteExoskeletonConfig(fit, "x.urdf", "tall").find("outside the stroke, clamped"),
            std::string::npos);
}

TEST(ExoskeletonFitTest, SegmentWithoutAHumanCounterpartFails) {
  ExoskeletonConfig base = Base();
  base.segments[0].name = "hand_length";
  try {
    FitExoskeleton(base, FindSubject(test::Subjects(), 1), test::Subjects().settings);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("segment_lengths.hand_length: no human segment"),
              std::string::npos)
        << e.what();
  }
}

TEST(ExoskeletonFitTest, FittedJointCentresAndAxesAreTheSubjects) {
  // In the zero (donning) pose every joint pair that shares a centre: the glenohumeral centre
  // (SH1..EL1 against the shoulder's three), the elbow (EL2) and the wrist (WR2, WR3).
  const std::array<std::pair<const char*, const char*>, 6> centres{{
      {"SH1", "shoulder_flexion"},
      {"EL1", "shoulder_rotation"},
      {"EL2", "elbow_flexion"},
      {"WR1", "forearm_pronation"},
      {"WR2", "wrist_flexion"},
      {"WR3", "wrist_deviation"},
  }};
  for (int id = 1; id <= 5; ++id) {
    SCOPED_TRACE("subject " + std::to_string(id));
    const Model9 exo = FittedExoskeleton(id);
    const Model9 arm = test::HumanArm(id);
    const Model9& unfitted = test::Exoskeleton();
    Data<9> exo_data, arm_data, unfitted_data;
    ForwardKinematics(exo, exo_data, Vector9::Zero());
    ForwardKinematics(arm, arm_data, Vector9::Zero());
    ForwardKinematics(unfitted, unfitted_data, Vector9::Zero());
    double worst_unfitted = 0.0;
    for (const auto& [e, h] : centres) {
      const int ei = exo.JointIndex(e);
      const int hi = arm.JointIndex(h);
      // The fit sets the segment lengths exactly (the strokes reach every volunteer) along
      // directions the exoskeleton's URDF shares with the arm generator, so the centres
      // coincide to rounding: 1e-9 m is six orders below a millimetre and far above the 1e-16 m
      // of double arithmetic over three segments (the unfitted file's 0.166 m shoulder width
      // is 0.25 mm off even subject 1's 0.16625 m).
      EXPECT_LT((exo_data.position_world[ei] - arm_data.position_world[hi]).norm(), 1e-9) << e;
      // The one-to-one joints' axes (SH1 is the gimbal's, not the flexion axis).
      if (std::string(e) != "SH1") {
        EXPECT_TRUE(exo_data.axis_world[ei].isApprox(arm_data.axis_world[hi], 1e-12)) << e;
      }
      worst_unfitted = std::max(
          worst_unfitted, (unfitted_data.position_world[ei] - arm_data.position_world[hi]).norm());
    }
    std::printf("subject %d: worst joint-centre distance, unfitted exoskeleton %.1f mm\n", id,
                worst_unfitted * 1e3);
    // Without the fit (subject 1's exoskeleton) the smaller subjects' wrists are centimetres
    // off: subject 3's upper arm and forearm are 25 + 6 mm shorter than subject 1's. So the
    // check above can fail.
    if (id == 3 || id == 4) {
      EXPECT_GT(worst_unfitted, 0.025);
    }
  }
}

}  // namespace
}  // namespace exo::model
