// exo-kinematics (model/tools/exo_kinematics.cpp), run as a process the way exo-bench runs it:
// its rows against exo::model's kinematics of the configured exoskeleton, its velocities against
// central differences of its own positions along a path, and its refusal of bad rows.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "exo/model/kinematics.hpp"
#include "model_test_util.hpp"
#include "scratch_dir.hpp"

namespace exo::model {
namespace {

using test::Vector9;

struct ToolRun {
  int status = -1;
  std::vector<std::string> lines;  ///< standard output
  std::string errors;              ///< standard error
};

/// Runs exo-kinematics with `input` on standard input.
ToolRun RunTool(const std::string& input, const std::string& name) {
  const std::filesystem::path dir = ::exo::test::ScratchDir();
  const std::filesystem::path in = dir / (name + ".in");
  const std::filesystem::path out = dir / (name + ".out");
  const std::filesystem::path err = dir / (name + ".err");
  std::ofstream(in) << input;
  const std::string command = std::string(EXO_KINEMATICS) + " --exoskeleton " +
                              test::SourcePath("config/exoskeleton.yaml") + " < " + in.string() +
                              " > " + out.string() + " 2> " + err.string();
  ToolRun run;
  // The tests run single-threaded, so std::system's environment access is safe here.
  const int raw = std::system(command.c_str());  // NOLINT(concurrency-mt-unsafe)
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream o(out);
  for (std::string line; std::getline(o, line);) run.lines.push_back(line);
  std::ifstream e(err);
  std::ostringstream text;
  text << e.rdbuf();
  run.errors = text.str();
  return run;
}

std::vector<double> Fields(const std::string& line) {
  std::vector<double> v;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) v.push_back(std::stod(f));
  return v;
}

std::string Row(const Vector9& q, const Vector9* qd) {
  std::ostringstream s;
  s.precision(17);
  for (int i = 0; i < 9; ++i) s << (i == 0 ? "" : ",") << q(i);
  if (qd != nullptr) {
    for (int i = 0; i < 9; ++i) s << "," << (*qd)(i);
  }
  return s.str() + "\n";
}

TEST(KinematicsToolTest, RowsMatchTheModelOfTheConfiguredExoskeleton) {
  const test::Model9& model = test::Exoskeleton();
  test::RandomStates random(11);
  std::vector<Vector9> qs;
  std::string input = "# a comment line, skipped\n\n";
  for (int k = 0; k < 20; ++k) {
    qs.push_back(random.Positions(model));
    input += Row(qs.back(), nullptr);
  }
  const ToolRun run = RunTool(input, "kinematics_tool_rows");
  ASSERT_EQ(run.status, 0) << run.errors;
  ASSERT_EQ(run.lines.size(), qs.size() + 1);
  EXPECT_EQ(run.lines[0], "p_x,p_y,p_z,q_w,q_x,q_y,q_z");
  Data<9> data;
  const int frame = model.FrameIndex("cuff_ha");
  for (std::size_t k = 0; k < qs.size(); ++k) {
    ForwardKinematics(model, data, qs[k]);
    Eigen::Isometry3d pose;
    ASSERT_EQ(FramePlacement(model, data, frame, pose), ModelStatus::kOk);
    const std::vector<double> f = Fields(run.lines[k + 1]);
    ASSERT_EQ(f.size(), 7U);
    // %.9g printing: 9 significant digits of values below 1 m, so 1e-8 m.
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(f[a], pose.translation()(a), 1e-8);
    const Eigen::Quaterniond printed(f[3], f[4], f[5], f[6]);
    EXPECT_NEAR(printed.norm(), 1.0, 1e-8);
    EXPECT_NEAR(printed.angularDistance(Eigen::Quaterniond(pose.linear())), 0.0, 1e-7);
  }
}

TEST(KinematicsToolTest, VelocitiesMatchDifferencesOfItsOwnPositions) {
  // A smooth path q(t) = q0 + a sin(w t): the tool's twist at t against central differences
  // of its own poses at t +- h.
  const test::Model9& model = test::Exoskeleton();
  test::RandomStates random(5);
  const Vector9 q0 = random.Positions(model);
  Vector9 a;
  a << 0.1, -0.1, 0.3, 0.2, -0.3, 0.4, 0.2, -0.2, 0.1;
  const double w = 3.0;
  const double h = 1e-5;
  std::string input;
  std::vector<double> times = {0.1, 0.4, 0.9, 1.3};
  for (double t : times) {
    const Vector9 qd = a * w * std::cos(w * t);
    for (double tt : {t - h, t, t + h}) {
      const Vector9 q = q0 + a * std::sin(w * tt);
      input += Row(q, &qd);
    }
  }
  const ToolRun run = RunTool(input, "kinematics_tool_twist");
  ASSERT_EQ(run.status, 0) << run.errors;
  ASSERT_EQ(run.lines.size(), 3 * times.size() + 1);
  EXPECT_EQ(run.lines[0], "p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,w_x,w_y,w_z");
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::vector<double> minus = Fields(run.lines[3 * k + 1]);
    const std::vector<double> mid = Fields(run.lines[3 * k + 2]);
    const std::vector<double> plus = Fields(run.lines[3 * k + 3]);
    ASSERT_EQ(mid.size(), 13U);
    // Positions printed to 1e-9 m over 2h = 2e-5 s: 1e-4 m/s of print error, plus O(h^2).
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(mid[7 + i], (plus[i] - minus[i]) / (2 * h), 2e-4) << "t " << times[k];
    }
    const Eigen::Quaterniond qp(plus[3], plus[4], plus[5], plus[6]);
    const Eigen::Quaterniond qm(minus[3], minus[4], minus[5], minus[6]);
    const Eigen::AngleAxisd delta(qp.normalized() * qm.normalized().inverse());
    const Eigen::Vector3d omega = delta.angle() * delta.axis() / (2 * h);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(mid[10 + i], omega(i), 2e-3) << "t " << times[k];
  }
}

TEST(KinematicsToolTest, RefusesABadRowNamingTheLine) {
  const Vector9 q = Vector9::Zero();
  ToolRun run = RunTool(Row(q, nullptr) + "0,0,0\n", "kinematics_tool_short");
  EXPECT_EQ(run.status, 1);
  EXPECT_NE(run.errors.find("line 2: 3 fields, expected 9 positions"), std::string::npos)
      << run.errors;
  run = RunTool(Row(q, nullptr) + "0,0,x,0,0,0,0,0,0\n", "kinematics_tool_text");
  EXPECT_EQ(run.status, 1);
  EXPECT_NE(run.errors.find("line 2: field 3 'x' is not a finite number"), std::string::npos)
      << run.errors;
  const Vector9 qd = Vector9::Zero();
  run = RunTool(Row(q, nullptr) + Row(q, &qd), "kinematics_tool_mixed");
  EXPECT_EQ(run.status, 1);
  EXPECT_NE(run.errors.find("line 2: 18 fields, the first row had 9"), std::string::npos)
      << run.errors;
}

}  // namespace
}  // namespace exo::model
