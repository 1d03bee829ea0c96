// MuscleActivationModel: the equal-activation torque share of the elbow and shoulder flexor
// groups against values computed by hand from the literature table of muscle_activation.hpp.
#include "exo/sim/human/muscle_activation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "human_test_util.hpp"

namespace exo::sim::human {
namespace {

using ::testing::HasSubstr;

// Exact decimal arithmetic done by hand, so only round-off separates the two: 1e-12 N m on
// sums of about 78 N m.
constexpr double kSumTolerance = 1e-12;

TEST(MuscleActivationModelTest, LiteratureStrengthsAreTheSumsOfForceTimesMomentArm) {
  const MuscleActivationParams p = LiteratureFlexorGroups();
  // Elbow: 624.3 x 0.040 + 435.6 x 0.040 + 987.3 x 0.020 + 261.3 x 0.060
  //      = 24.972 + 17.424 + 19.746 + 15.678 = 77.820 N m.
  EXPECT_NEAR(p.elbow.Strength(), 77.820, kSumTolerance);
  // Shoulder: 1142.6 x 0.020 + 983.4 x 0.020 + 242.5 x 0.015 + 624.3 x 0.020 + 435.6 x 0.015
  //         = 22.852 + 19.668 + 3.6375 + 12.486 + 6.534 = 65.1775 N m.
  EXPECT_NEAR(p.shoulder.Strength(), 65.1775, kSumTolerance);
  EXPECT_EQ(p.elbow.num_muscles, 4);
  EXPECT_EQ(p.shoulder.num_muscles, 5);
  EXPECT_EQ(p.shoulder.muscles[0].name, "DELT1");
}

TEST(MuscleActivationModelTest, UnscaledActivationIsTorqueOverGroupStrength) {
  const MuscleActivationModel model(LiteratureFlexorGroups());
  // 38.91 N m of elbow flexion = half of 77.82 N m: 50 %; 13.0355 N m of shoulder flexion =
  // 0.2 x 65.1775: 20 %.
  const MuscleActivation a = model.Compute(38.91, 13.0355);
  EXPECT_NEAR(a.biceps_pct, 50.0, 1e-12);
  EXPECT_NEAR(a.anterior_deltoid_pct, 20.0, 1e-12);
  // Extension torque is the extensors': the flexors stay at 0 %.
  const MuscleActivation ext = model.Compute(-12.0, -0.5);
  EXPECT_EQ(ext.biceps_pct, 0.0);
  EXPECT_EQ(ext.anterior_deltoid_pct, 0.0);
  // More than the group can give clips at 100 %; a non-finite torque gives 0.
  EXPECT_EQ(model.Compute(200.0, 66.0).biceps_pct, 100.0);
  EXPECT_EQ(model.Compute(200.0, 66.0).anterior_deltoid_pct, 100.0);
  EXPECT_EQ(model.Compute(std::numeric_limits<double>::quiet_NaN(), 1.0).biceps_pct, 0.0);
}

TEST(MuscleActivationModelTest, ScaledToTheSubjectTheActivationIsTorqueOverMaximumTorque) {
  // Subject 1's effort limits (config/subjects.yaml max_torque): 70 N m at both joints.
  const Model9& arm = *test::Arm(1);
  const double elbow_max = arm.effort_limit()(arm.JointIndex("elbow_flexion"));
  const double shoulder_max = arm.effort_limit()(arm.JointIndex("shoulder_flexion"));
  ASSERT_EQ(elbow_max, 70.0);
  ASSERT_EQ(shoulder_max, 70.0);
  const MuscleActivationModel model(ScaledFlexorGroups(elbow_max, shoulder_max));
  EXPECT_NEAR(model.params().elbow.Strength(), 70.0, kSumTolerance);
  EXPECT_NEAR(model.params().shoulder.Strength(), 70.0, kSumTolerance);
  // Every force of a group scaled alike: BRA 987.3 x 70 / 77.82 = 888.075045 N.
  EXPECT_NEAR(model.params().elbow.muscles[2].max_force_n, 987.3 * 70.0 / 77.82, 1e-9);
  // 7 N m at the elbow = 10 %, 35 N m at the shoulder = 50 %.
  const MuscleActivation a = model.Compute(7.0, 35.0);
  EXPECT_NEAR(a.biceps_pct, 10.0, 1e-12);
  EXPECT_NEAR(a.anterior_deltoid_pct, 50.0, 1e-12);
  // Each muscle then carries its share a F_i r_i: the elbow's shares add up to the torque.
  double sum = 0.0;
  for (int i = 0; i < model.params().elbow.num_muscles; ++i) {
    const Muscle& m = model.params().elbow.muscles[static_cast<std::size_t>(i)];
    sum += 0.10 * m.max_force_n * m.moment_arm_m;
  }
  EXPECT_NEAR(sum, 7.0, kSumTolerance);
}

TEST(MuscleActivationModelTest, BadParametersAreRefusedNamingTheGroup) {
  EXPECT_THROW((void)ScaledFlexorGroups(0.0, 70.0), std::runtime_error);
  MuscleActivationParams p = LiteratureFlexorGroups();
  p.shoulder.num_muscles = 0;
  try {
    const MuscleActivationModel model(p);
    ADD_FAILURE() << "a group without muscles was taken";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("shoulder flexors: 0 muscles"));
  }
  p = LiteratureFlexorGroups();
  p.elbow.muscles[1].moment_arm_m = -0.01;
  EXPECT_THROW((void)MuscleActivationModel{p}, std::runtime_error);
}

}  // namespace
}  // namespace exo::sim::human
