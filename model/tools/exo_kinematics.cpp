// exo-kinematics: the exoskeleton's forward kinematics for rows of joint positions (and
// velocities), as exo-bench needs it to turn the drives' encoder readings into the hand's path and
// speed (docs/experiments.md "Speed").
//
//   exo-kinematics [--exoskeleton config/exoskeleton.yaml] [--frame cuff_ha] < rows.csv
//
// Input, one row per line: 9 joint positions [rad] in chain order (SC1 .. WR3), optionally
// followed by the 9 joint velocities [rad/s], comma separated; empty lines and lines starting
// with '#' are skipped. Output, one line per input row, after a header line:
//   p_x,p_y,p_z           frame origin in the base frame (SC joint: x anterior, y left, z up) [m]
//   q_w,q_x,q_y,q_z       frame orientation in the base frame (unit quaternion)
//   v_x,v_y,v_z           velocity of the frame origin, base axes [m/s] (with velocities only)
//   w_x,w_y,w_z           angular velocity, base axes [rad/s] (with velocities only)
// The same model the controller uses: the exoskeleton URDF with config/exoskeleton.yaml's segment
// lengths applied, through exo::model::ForwardKinematics / FramePlacement / FrameJacobian.
// Exit status 0 every row converted; 1 configuration error or a bad row (the message names the
// line and what was expected; nothing after it is written); 2 bad usage.

#include <Eigen/Geometry>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "exo/cli/tool_options.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/model/model.hpp"

namespace {

constexpr exo::cli::ToolText kText{
    .name = "exo-kinematics",
    .synopsis = "exo-kinematics [--exoskeleton FILE] [--frame NAME] < rows.csv",
    .description =
        "Forward kinematics of the configured exoskeleton: for each input row of 9 joint\n"
        "positions [rad] (optionally followed by 9 velocities [rad/s]) one output row with the\n"
        "frame's position [m], orientation quaternion and, given velocities, its velocity [m/s]\n"
        "and angular velocity [rad/s], base axes (docs/experiments.md).",
    .footer =
        "exit status: 0 every row converted; 1 configuration error or bad row (message on\n"
        "standard error, naming the line); 2 bad usage.",
    .column = 22,
};

constexpr int kJoints = 9;
constexpr std::size_t kPositionFields = 9;       ///< a row of positions
constexpr std::size_t kWithVelocityFields = 18;  ///< a row of positions and velocities
using Model9 = exo::model::Model<kJoints>;

/// Splits `line` at commas into numbers; false (with `why`) when a field is not a finite number.
bool ParseRow(const std::string& line, std::vector<double>& out, std::string& why) {
  out.clear();
  std::size_t start = 0;
  while (start <= line.size()) {
    std::size_t end = line.find(',', start);
    if (end == std::string::npos) end = line.size();
    const std::string field = line.substr(start, end - start);
    char* stop = nullptr;
    errno = 0;
    const double v = std::strtod(field.c_str(), &stop);
    const char* rest = stop == nullptr ? field.c_str() : stop;
    const bool parsed = rest != field.c_str();
    while (*rest == ' ' || *rest == '\t' || *rest == '\r') ++rest;
    if (field.empty() || !parsed || *rest != '\0' || errno != 0 || !std::isfinite(v)) {
      why = "field " + std::to_string(out.size() + 1) + " '" + field + "' is not a finite number";
      return false;
    }
    out.push_back(v);
    start = end + 1;
  }
  if (out.size() != kPositionFields && out.size() != kWithVelocityFields) {
    why = std::to_string(out.size()) + " fields, expected 9 positions [rad] or 9 positions and " +
          "9 velocities";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string exoskeleton = "config/exoskeleton.yaml";
  std::string frame_name = "cuff_ha";
  try {
    const std::unique_ptr<CLI::App> app = exo::cli::MakeApp(kText);
    app->add_option("--exoskeleton", exoskeleton,
                    "the exoskeleton configuration; default: config/exoskeleton.yaml")
        ->type_name("FILE");
    app->add_option("--frame", frame_name,
                    "URDF link whose placement and twist are written; default: cuff_ha")
        ->type_name("NAME");
    if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
  } catch (const std::exception& e) {
    std::cerr << "exo-kinematics: " << e.what() << "\n";
    return 2;
  }
  try {
    const auto urdf = exo::model::LoadConfiguredExoskeleton(exoskeleton);
    const Model9 model = Model9::FromUrdf(*urdf, exoskeleton);
    const int frame = model.FrameIndex(frame_name);
    exo::model::Data<kJoints> data;
    Eigen::Matrix<double, 6, kJoints> jacobian;
    Model9::JointVector q;
    Model9::JointVector qd;
    Eigen::Isometry3d pose;
    std::vector<double> row;
    std::string line;
    std::string why;
    std::size_t fields = 0;  // of the first row: every row has as many
    for (long number = 1; std::getline(std::cin, line); ++number) {
      if (line.empty() || line[0] == '#') continue;
      if (!ParseRow(line, row, why)) {
        std::cerr << "exo-kinematics: standard input line " << number << ": " << why << "\n";
        return 1;
      }
      const bool with_velocity = row.size() == kWithVelocityFields;
      if (fields == 0) {
        fields = row.size();
        std::printf("p_x,p_y,p_z,q_w,q_x,q_y,q_z%s\n",
                    with_velocity ? ",v_x,v_y,v_z,w_x,w_y,w_z" : "");
      } else if (row.size() != fields) {
        std::cerr << "exo-kinematics: standard input line " << number << ": " << row.size()
                  << " fields, the first row had " << fields << "\n";
        return 1;
      }
      for (int i = 0; i < kJoints; ++i) q(i) = row[static_cast<std::size_t>(i)];
      exo::model::ForwardKinematics(model, data, q);
      exo::model::FramePlacement(model, data, frame, pose);
      const Eigen::Quaterniond rotation(pose.linear());
      const Eigen::Vector3d& p = pose.translation();
      std::printf("%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", p.x(), p.y(), p.z(), rotation.w(),
                  rotation.x(), rotation.y(), rotation.z());
      if (with_velocity) {
        for (int i = 0; i < kJoints; ++i) {
          qd(i) = row[kPositionFields + static_cast<std::size_t>(i)];
        }
        exo::model::FrameJacobian(model, data, frame, exo::model::JointRange{0, kJoints},
                                  exo::model::ReferenceFrame::kWorldAligned, jacobian);
        const Eigen::Matrix<double, 6, 1> twist = jacobian * qd;
        for (int a = 0; a < 6; ++a) std::printf(",%.9g", twist(a));
      }
      std::printf("\n");
    }
    if (std::fflush(stdout) != 0) {
      std::cerr << "exo-kinematics: cannot write standard output\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-kinematics: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
