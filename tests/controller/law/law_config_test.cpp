// config/controller_law.yaml: the repository's file loads, and each kind of mistake fails with
// a message naming the file, the key and what was expected.

#include "exo/controller/law/law_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "exo/controller/law/methods.hpp"
#include "law_test_util.hpp"

namespace exo::controller {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string RepositoryText() {
  std::ifstream in(test::LawConfigPath());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes the repository's file with `from` replaced by `to` (which must occur) and returns
/// the loader's error message ("" when it loaded).
std::string LoadError(const std::string& from, const std::string& to,
                      std::string* path_out = nullptr) {
  std::string text = RepositoryText();
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "test bug: '" << from << "' is not in the file";
  if (at == std::string::npos) return "";
  text.replace(at, from.size(), to);
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) /
      (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".yaml");
  std::ofstream(path) << text;
  if (path_out != nullptr) *path_out = path.string();
  try {
    LoadControlLawConfig(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(LawConfigTest, RepositoryFileLoadsAndMatchesTheSimulatorsFriction) {
  const ControlLawConfig& c = test::DefaultConfig();
  EXPECT_EQ(c.source, test::LawConfigPath());
  // exo::sim's default drive: f_s = 3 %, f_c = 2 %, b = 0.2 % of the URDF effort per rad/s
  // (sim/src/joint_drive_model.cpp); the compensation uses the same numbers.
  const std::array<double, kJoints> effort = {60, 40, 40, 40, 18, 18, 8.3, 3.3, 3.3};
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_NEAR(c.feedforward.friction[i].coulomb, 0.02 * effort[i], 1e-12) << i;
    EXPECT_NEAR(c.feedforward.friction[i].stiction, 0.03 * effort[i], 1e-12) << i;
    EXPECT_NEAR(c.feedforward.friction[i].viscous, 0.002 * effort[i], 1e-12) << i;
  }
  // Every method can be built from it.
  for (const Method m :
       {Method::kFeedForward, Method::kVirtualMass, Method::kBas, Method::kFcm, Method::kBasFcm}) {
    EXPECT_EQ(MakeControlLaw(m, c, test::Exoskeleton())->method(), m);
  }
}

TEST(LawConfigTest, ParseMethodAcceptsTheFiveNames) {
  EXPECT_EQ(ParseMethod("ff", "x"), Method::kFeedForward);
  EXPECT_EQ(ParseMethod("vmc", "x"), Method::kVirtualMass);
  EXPECT_EQ(ParseMethod("bas", "x"), Method::kBas);
  EXPECT_EQ(ParseMethod("fcm", "x"), Method::kFcm);
  EXPECT_EQ(ParseMethod("bas+fcm", "x"), Method::kBasFcm);
  for (const Method m :
       {Method::kFeedForward, Method::kVirtualMass, Method::kBas, Method::kFcm, Method::kBasFcm}) {
    EXPECT_EQ(ParseMethod(ToString(m), "x"), m);
  }
}

TEST(LawConfigTest, UnknownMethodNamesWhereAndTheChoices) {
  try {
    ParseMethod("bas+vmc", "config/controller.yaml: method");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "config/controller.yaml: method: unknown method 'bas+vmc' (expected ff, vmc, "
                 "bas, fcm, bas+fcm)");
  }
  EXPECT_THROW(ParseMethod("BAS", "x"), std::runtime_error);  // names are case-sensitive
  EXPECT_THROW(ParseMethod("", "x"), std::runtime_error);
}

TEST(LawConfigTest, MissingGainNamesTheKey) {
  // The bas section's gain line, whatever its tuned values.
  std::string path;
  const std::string text = RepositoryText();
  const std::size_t from = text.find("  gain: [", text.find("\nbas:"));
  const std::string e =
      LoadError(text.substr(from, text.find('\n', from) - from), "  # gain removed", &path);
  EXPECT_THAT(e, AllOf(HasSubstr(path + ":30: bas.gain: missing"), HasSubstr("9 numbers")));
}

TEST(LawConfigTest, NegativeFmaxNamesTheKey) {
  std::string path;
  const std::string e = LoadError("    ua: [30.0, 30.0]", "    ua: [30.0, -5.0]", &path);
  EXPECT_THAT(e, AllOf(HasSubstr(path + ":31: bas.f_max.ua[1]: expected a value in (0, 200] N"),
                       HasSubstr("got -5")));
}

TEST(LawConfigTest, ZeroFmaxNamesTheKey) {
  const std::string e = LoadError("    ha: [15.0, 15.0]", "    ha: [0, 15.0]");
  EXPECT_THAT(e, HasSubstr(":33: bas.f_max.ha[0]: expected a value in (0, 200] N, got 0"));
}

TEST(LawConfigTest, WrongListLengthNamesTheKey) {
  const std::string e = LoadError("coulomb: [1.2, 0.8, 0.8, 0.8, 0.36, 0.36, 0.166, 0.066, 0.066]",
                                  "coulomb: [1.2, 0.8, 0.8, 0.8, 0.36, 0.36, 0.166, 0.066]");
  EXPECT_THAT(e, AllOf(HasSubstr("friction.coulomb: expected a list of 9 numbers"),
                       HasSubstr("got 8 entries")));
  const std::string p = LoadError("    fa: [25.0, 25.0]", "    fa: [25.0]");
  EXPECT_THAT(p, HasSubstr("bas.f_max.fa: expected a list of 2 numbers (F_y, F_z in N), got 1"));
}

TEST(LawConfigTest, UnknownKeyNamesIt) {
  const std::string e = LoadError("  lambda_wrist:", "  lambda_wirst:");
  EXPECT_THAT(e, HasSubstr("fcm.lambda_wirst: unknown key (expected one of: threshold, f_mc_c"));
  const std::string top = LoadError("vmc:", "vmcc:");
  EXPECT_THAT(top, HasSubstr("vmcc: unknown key"));
}

TEST(LawConfigTest, NonNumberNamesTheKey) {
  const std::string e = LoadError("lambda_elbow: 1.0", "lambda_elbow: fast");
  EXPECT_THAT(e, HasSubstr("fcm.lambda_elbow: expected a number, got 'fast' (lambda_c^e > 0)"));
}

TEST(LawConfigTest, OutOfRangeValuesNameTheKey) {
  EXPECT_THAT(LoadError("inertia_scale: 0.05", "inertia_scale: 0.5"),
              HasSubstr("feedforward.inertia_scale: expected a value in [0, 0.1], got 0.5"));
  EXPECT_THAT(
      LoadError("stiction: [1.8,", "stiction: [1.0,"),
      HasSubstr("friction.stiction[0]: expected a value in [friction.coulomb[0] (1.2 N m), 20]"));
  EXPECT_THAT(LoadError("lambda_wrist: 1.0", "lambda_wrist: -1.0"),
              HasSubstr("fcm.lambda_wrist: expected a value in (0, 10], got -1"));
  // rho's line whatever its tuned values (scripts/tune-gains writes them).
  const std::string text = RepositoryText();
  const std::size_t rho = text.find("inertia_reduction: [");
  EXPECT_THAT(LoadError(text.substr(rho, text.find(']', rho) + 1 - rho),
                        "inertia_reduction: [0.95, 0, 0, 0, 0, 0, 0, 0, 0]"),
              HasSubstr("vmc.inertia_reduction[0]: expected a value in [0, 0.9], got 0.95"));
  EXPECT_THAT(LoadError("breakaway_fraction: [1.0,", "breakaway_fraction: [1.5,"),
              HasSubstr("friction.breakaway_fraction[0]: expected a value in [0, 1], got 1.5"));
  EXPECT_THAT(LoadError("breakaway_torque: [1.8,", "breakaway_torque: [0,"),
              HasSubstr("friction.breakaway_torque[0]: expected a value in (0, 20] N m, got 0"));
}

TEST(LawConfigTest, MissingFileAndBrokenYamlNameTheFile) {
  try {
    LoadControlLawConfig("/nonexistent/controller_law.yaml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/controller_law.yaml: (file): does not exist");
  }
  EXPECT_THAT(LoadError("vmc:", "vmc: [:"), HasSubstr("not valid YAML"));
}

TEST(LawConfigTest, FactoryValidatesConfigurationsBuiltInCode) {
  ControlLawConfig c = test::DefaultConfig();
  c.source = "in-code";
  c.bas.f_max[1][0] = -1.0;
  try {
    MakeControlLaw(Method::kBas, c, test::Exoskeleton());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("in-code: bas.f_max.fa[0]: expected a value in (0, 200] N"));
  }
}

TEST(LawConfigTest, GainsBeyondTheirPhysicalRangeAreRefusedWithTheLine) {
  // Before 2026-12-24 any gain >= 0 passed: ff.gain 1e300 reached the drives' torque limits.
  // The ff section's gain line, whatever its tuned values (scripts/tune-gains writes them).
  std::string path;
  const std::string text = RepositoryText();
  const std::size_t ff = text.find("\nff:");
  const std::size_t from = text.find("  gain: [", ff);
  const std::string line = text.substr(from, text.find(']', from) + 1 - from);
  const std::string e =
      LoadError(line, "  gain: [1e300, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]", &path);
  EXPECT_THAT(e, HasSubstr(path + ":27: ff.gain[0]: expected a value in [0, 5] N m per N m"));
  EXPECT_THAT(LoadError("  lambda_elbow: 1.0", "  lambda_elbow: 50"),
              HasSubstr("fcm.lambda_elbow: expected a value in (0, 10], got 50"));
  EXPECT_THAT(LoadError("breakaway_torque: [1.8,", "breakaway_torque: [30,"),
              HasSubstr("friction.breakaway_torque[0]: expected a value in (0, 20] N m, got 30"));
}

}  // namespace
}  // namespace exo::controller
