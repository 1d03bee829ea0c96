#include "exo/model/human_arm.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"
namespace exo::model {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// One row of de Leva (1996), Table 4: mass fraction of body mass, centre of mass as a fraction
/// of the segment length from the proximal joint centre, radii of gyration about the sagittal
/// (anteroposterior), transverse (mediolateral) and longitudinal axes as fractions of the length.
struct DeLevaRow {
  double mass_fraction;
  double com_fraction;
  double r_sagittal;
  double r_transverse;
  double r_longitudinal;
};

struct DeLevaSex {
  DeLevaRow upper_arm;  // SJC-EJC
  DeLevaRow forearm;    // EJC-WJC
  DeLevaRow hand;       // WJC-MET3
  double hand_length;   // mean WJC-MET3 length of the sample [m]
  double stature;       // mean stature of the sample [m]
};

// de Leva P. (1996) Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters.
// J. Biomech. 29(9):1223-1230, Table 4.
constexpr DeLevaSex kDeLevaMale{{0.0271, 0.5772, 0.285, 0.269, 0.158},
                                {0.0162, 0.4574, 0.276, 0.265, 0.121},
                                {0.0061, 0.7900, 0.628, 0.513, 0.401},
                                0.0862,
                                1.741};
constexpr DeLevaSex kDeLevaFemale{{0.0255, 0.5754, 0.278, 0.260, 0.148},
                                  {0.0138, 0.4559, 0.261, 0.257, 0.094},
                                  {0.0056, 0.7474, 0.531, 0.454, 0.335},
                                  0.0780,
                                  1.735};

/// Joint table of the generated arm: name, axis (in the zero pose, thorax axes), limits [deg].
/// Ranges: AAOS normal values for the shoulder, elbow, forearm and wrist (flexion 180,
/// extension 60, abduction 180, internal rotation 70, external rotation 90, elbow flexion 150,
/// pronation and supination 80 from neutral, wrist flexion 80, extension 70, ulnar deviation 30,
/// radial deviation 20); sternoclavicular elevation 45, depression 10, protraction and
/// retraction 20 (Neumann, Kinesiology of the Musculoskeletal System).
struct JointRow {
  const char* name;
  std::array<double, 3> axis;
  double lower_deg;
  double upper_deg;
};
constexpr std::array<JointRow, 9> kJoints{{
    {"sc_elevation", {-1, 0, 0}, -10, 45},
    {"sc_protraction", {0, 0, 1}, -20, 20},
    {"shoulder_flexion", {0, -1, 0}, -60, 180},
    {"shoulder_abduction", {-1, 0, 0}, -30, 180},
    {"shoulder_rotation", {0, 0, 1}, -90, 70},
    {"elbow_flexion", {0, -1, 0}, 0, 150},
    {"forearm_pronation", {0, 0, 1}, -80, 80},
    {"wrist_flexion", {1, 0, 0}, -70, 80},
    {"wrist_deviation", {0, 1, 0}, -20, 30},
}};

using support::YamlReader;

/// "a, b, c" of `items`.
template <typename Range, typename ToString>
std::string JoinList(const Range& items, ToString to_string) {
  std::string list;
  for (const auto& item : items) {
    if (!list.empty()) list += ", ";
    list += to_string(item);
  }
  return list;
}

/// A number in (0, hi]: "expected a number > 0", "expected a number in [0, HI]".
double PositiveUpTo(const YamlReader& r, const YAML::Node& v, const std::string& key, double hi) {
  (void)r.Positive(v, key);
  return r.Number(v, key, 0.0, hi);
}

/// `node[key]` if there (else `value` unchanged), a number in (0, hi]; `where` is the key of
/// `node`.
void ReadPositive(const YamlReader& r, const YAML::Node& node, const std::string& where,
                  const char* key, double& value, double hi) {
  if (const YAML::Node v = node[key]) value = PositiveUpTo(r, v, YamlReader::Child(where, key), hi);
}

/// `node[key]`, which must be there, a number in (0, hi].
double RequirePositive(const YamlReader& r, const YAML::Node& node, const std::string& where,
                       const char* key, double hi) {
  return PositiveUpTo(r, r.Required(node, where, key, "a number > 0"),
                      YamlReader::Child(where, key), hi);
}

// The physical ranges of the shared settings (docs/models.md), and why: the clavicle is 0.095 of
// the stature (twice that is no human shoulder); a virtual link is a massless joint separator
// (above 1 kg or 0.5 m it is a segment); the URDF velocity limit and the motor model's torque
// bound are beyond any person's (the paper's fastest joint, 9.45 rad/s; the strongest flexion,
// some 100 N m) with room.
constexpr double kMaxClaviclePerHeight = 0.2;
constexpr double kMaxVirtualLinkMass = 1.0;      // kg
constexpr double kMaxVirtualLinkGyration = 0.5;  // m
constexpr double kMaxJointVelocity = 50.0;       // rad/s
constexpr double kMaxJointTorque = 300.0;        // N m
constexpr double kMaxSegment = 0.6;              // m, as the subjects' segment plausibility

void ReadSettings(const YamlReader& r, const YAML::Node& node, ArmModelSettings& s) {
  const std::string where = "model";
  r.CheckKeys(
      node, where,
      {"clavicle_per_height", "clavicle_direction", "virtual_link", "max_velocity", "max_torque"});
  ReadPositive(r, node, where, "clavicle_per_height", s.clavicle_per_height, kMaxClaviclePerHeight);
  if (const YAML::Node d = node["clavicle_direction"]) {
    const std::vector<double> v = r.Numbers(d, "model.clavicle_direction", 3, "x, y, z");
    s.clavicle_direction = Eigen::Vector3d(v[0], v[1], v[2]);
    if (!(s.clavicle_direction.norm() > 1e-9)) {
      r.Fail(d, "model.clavicle_direction", "expected a direction, got the zero vector");
    }
  }
  if (const YAML::Node v = node["virtual_link"]) {
    r.CheckKeys(v, "model.virtual_link", {"mass", "gyration"});
    s.virtual_link_mass = RequirePositive(r, v, "model.virtual_link", "mass", kMaxVirtualLinkMass);
    s.virtual_link_gyration =
        RequirePositive(r, v, "model.virtual_link", "gyration", kMaxVirtualLinkGyration);
  }
  ReadPositive(r, node, where, "max_velocity", s.max_velocity, kMaxJointVelocity);
  if (const YAML::Node t = node["max_torque"]) {
    std::vector<std::string> names;
    names.reserve(kJoints.size());
    for (const JointRow& j : kJoints) names.emplace_back(j.name);
    r.CheckKeys(t, "model.max_torque", names);
    for (std::size_t i = 0; i < kJoints.size(); ++i) {
      ReadPositive(r, t, "model.max_torque", kJoints[i].name, s.max_torque[i], kMaxJointTorque);
    }
  }
}

Subject ReadSubject(const YamlReader& r, const YAML::Node& node, const std::string& where) {
  r.CheckKeys(node, where,
              {"id", "label", "sex", "height", "mass", "upper_arm", "forearm", "hand", "clavicle",
               "strength"});
  Subject s;
  s.id = static_cast<int>(r.Integer(r.Required(node, where, "id", "an integer"),
                                    YamlReader::Child(where, "id"), 1, 1'000'000));
  if (const YAML::Node label = node["label"]) {
    s.label = r.String(label, YamlReader::Child(where, "label"));
  }
  const YAML::Node sex_node = r.Required(node, where, "sex", "male or female");
  const std::string sex = r.String(sex_node, YamlReader::Child(where, "sex"));
  if (sex == "male") {
    s.sex = Sex::kMale;
  } else if (sex == "female") {
    s.sex = Sex::kFemale;
  } else {
    r.Fail(sex_node, YamlReader::Child(where, "sex"), "expected male or female, got '" + sex + "'");
  }
  constexpr double kHuge = 1e9;  // the plausibility below gives the ranges and their message
  s.height = RequirePositive(r, node, where, "height", kHuge);
  s.mass = RequirePositive(r, node, where, "mass", kHuge);
  s.upper_arm = RequirePositive(r, node, where, "upper_arm", kHuge);
  s.forearm = RequirePositive(r, node, where, "forearm", kHuge);
  if (node["hand"]) s.hand = RequirePositive(r, node, where, "hand", kMaxSegment);
  if (node["clavicle"]) s.clavicle = RequirePositive(r, node, where, "clavicle", kMaxSegment);
  // Plausibility, so a value typed in mm or cm is caught: adults 1.2-2.3 m, 25-250 kg,
  // segments 0.1-0.6 m.
  const auto plausible = [&](const char* key, double value, double lo, double hi,
                             const char* unit) {
    if (value < lo || value > hi) {
      r.Fail(node[key], YamlReader::Child(where, key),
             std::string("expected ") + unit + " (" + support::FormatNumber(lo) + "-" +
                 support::FormatNumber(hi) + "), got " + support::FormatNumber(value));
    }
  };
  plausible("height", s.height, 1.2, 2.3, "metres");
  plausible("mass", s.mass, 25.0, 250.0, "kilograms");
  plausible("upper_arm", s.upper_arm, 0.1, 0.6, "metres");
  plausible("forearm", s.forearm, 0.1, 0.6, "metres");
  if (node["strength"]) {
    // A fraction of the shared max_torque: from a frail adult's (0.2) to a strong athlete's
    // (2), docs/models.md.
    s.strength = RequirePositive(r, node, where, "strength", kHuge);
    plausible("strength", s.strength, 0.2, 2.0, "a fraction of model.max_torque");
  }
  return s;
}

std::string Num(double value) {
  if (std::abs(value) < 1e-15) value = 0.0;  // no "-0"
  std::ostringstream out;
  out << std::setprecision(9) << value;
  return out.str();
}

SegmentInertia MakeSegment(const DeLevaRow& row, double length, double body_mass,
                           bool palm_normal_is_y) {
  SegmentInertia s;
  s.length = length;
  s.mass = row.mass_fraction * body_mass;
  s.com = Eigen::Vector3d(0.0, 0.0, -row.com_fraction * length);
  const double sag = s.mass * std::pow(row.r_sagittal * length, 2);
  const double tra = s.mass * std::pow(row.r_transverse * length, 2);
  const double lon = s.mass * std::pow(row.r_longitudinal * length, 2);
  // de Leva's axes are those of the anatomical position (palm forward). In our zero pose the
  // forearm is neutral (palm towards the body), which turns forearm and hand by 90 degrees about
  // their long axis: their sagittal axis then lies along y.
  s.inertia = palm_normal_is_y ? Eigen::Vector3d(tra, sag, lon) : Eigen::Vector3d(sag, tra, lon);
  return s;
}

void WriteInertial(std::ostringstream& out, double mass, const Eigen::Vector3d& com,
                   const Eigen::Vector3d& inertia) {
  out << "    <inertial>\n"
      << "      <origin xyz=\"" << Num(com.x()) << " " << Num(com.y()) << " " << Num(com.z())
      << "\" rpy=\"0 0 0\"/>\n"
      << "      <mass value=\"" << Num(mass) << "\"/>\n"
      << "      <inertia ixx=\"" << Num(inertia.x()) << "\" ixy=\"0\" ixz=\"0\" iyy=\""
      << Num(inertia.y()) << "\" iyz=\"0\" izz=\"" << Num(inertia.z()) << "\"/>\n"
      << "    </inertial>\n";
}

}  // namespace

SubjectsFile LoadSubjects(const std::string& path) {
  const YamlReader r = YamlReader::FromFile(path);
  const YAML::Node& root = r.root();
  SubjectsFile file;
  file.source = path;
  r.CheckKeys(root, "", {"model", "subjects"});
  if (const YAML::Node model = root["model"]) ReadSettings(r, model, file.settings);
  const YAML::Node list = r.Required(root, "", "subjects", "a list of subjects");
  if (!list.IsSequence() || list.size() == 0) {
    r.Fail(list, "subjects", "expected a non-empty list of subjects");
  }
  std::set<int> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = YamlReader::Item("subjects", i);
    Subject s = ReadSubject(r, list[i], where);
    if (!ids.insert(s.id).second) {
      r.Fail(list[i]["id"], where + ".id", "subject id " + std::to_string(s.id) + " is used twice");
    }
    file.subjects.push_back(std::move(s));
  }
  return file;
}

const Subject& FindSubject(const SubjectsFile& file, int id) {
  for (const Subject& s : file.subjects) {
    if (s.id == id) return s;
  }
  const std::string ids =
      JoinList(file.subjects, [](const Subject& s) { return std::to_string(s.id); });
  throw std::runtime_error(file.source + ": no subject with id " + std::to_string(id) +
                           " (ids: " + ids + ")");
}

ArmSegments ComputeArmSegments(const Subject& subject, const ArmModelSettings& settings) {
  const DeLevaSex& table = subject.sex == Sex::kMale ? kDeLevaMale : kDeLevaFemale;
  ArmSegments arm;
  arm.clavicle = subject.clavicle.value_or(settings.clavicle_per_height * subject.height);
  const double hand = subject.hand.value_or(table.hand_length * subject.height / table.stature);
  arm.upper_arm = MakeSegment(table.upper_arm, subject.upper_arm, subject.mass, false);
  arm.forearm = MakeSegment(table.forearm, subject.forearm, subject.mass, true);
  arm.hand = MakeSegment(table.hand, hand, subject.mass, true);
  return arm;
}

std::string GenerateArmUrdf(const Subject& subject, const ArmModelSettings& settings) {
  const ArmSegments arm = ComputeArmSegments(subject, settings);
  const Eigen::Vector3d clavicle = arm.clavicle * settings.clavicle_direction.normalized();
  const double vm = settings.virtual_link_mass;
  const double vi = vm * settings.virtual_link_gyration * settings.virtual_link_gyration;
  const Eigen::Vector3d virtual_inertia(vi, vi, vi);

  // Child link of each joint, the joint origin in the parent link, and the link's inertial.
  struct LinkRow {
    const char* name;
    Eigen::Vector3d origin;
    bool is_segment;
    const SegmentInertia* segment;
  };
  const std::array<LinkRow, 9> links{{
      {"clavicle_elevation", Eigen::Vector3d::Zero(), false, nullptr},
      {"clavicle", Eigen::Vector3d::Zero(), false, nullptr},
      {"humerus_flexion", clavicle, false, nullptr},
      {"humerus_abduction", Eigen::Vector3d::Zero(), false, nullptr},
      {"upper_arm", Eigen::Vector3d::Zero(), true, &arm.upper_arm},
      {"forearm_flexion", Eigen::Vector3d(0, 0, -arm.upper_arm.length), false, nullptr},
      {"forearm", Eigen::Vector3d::Zero(), true, &arm.forearm},
      {"carpus", Eigen::Vector3d(0, 0, -arm.forearm.length), false, nullptr},
      {"hand", Eigen::Vector3d::Zero(), true, &arm.hand},
  }};

  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
      << "<!-- Generated by exo::controller::GenerateArmUrdf (exo-make-arm) from "
         "config/subjects.yaml; do not edit. -->\n"
      << "<!-- Subject " << subject.id << (subject.label.empty() ? "" : ": " + subject.label)
      << "; " << (subject.sex == Sex::kMale ? "male" : "female") << ", height "
      << Num(subject.height) << " m, mass " << Num(subject.mass) << " kg. Segments: de Leva "
      << "(1996) Table 4. -->\n"
      << "<robot name=\"human_arm_subject" << subject.id << "\">\n"
      << "  <link name=\"thorax\"/>\n";
  const char* parent = "thorax";
  for (std::size_t i = 0; i < kJoints.size(); ++i) {
    const JointRow& j = kJoints[i];
    const LinkRow& l = links[i];
    out << "  <link name=\"" << l.name << "\">\n";
    if (l.is_segment) {
      WriteInertial(out, l.segment->mass, l.segment->com, l.segment->inertia);
    } else {
      WriteInertial(out, vm, Eigen::Vector3d::Zero(), virtual_inertia);
    }
    out << "  </link>\n"
        << "  <joint name=\"" << j.name << "\" type=\"revolute\">\n"
        << "    <parent link=\"" << parent << "\"/>\n"
        << "    <child link=\"" << l.name << "\"/>\n"
        << "    <origin xyz=\"" << Num(l.origin.x()) << " " << Num(l.origin.y()) << " "
        << Num(l.origin.z()) << "\" rpy=\"0 0 0\"/>\n"
        << "    <axis xyz=\"" << Num(j.axis[0]) << " " << Num(j.axis[1]) << " " << Num(j.axis[2])
        << "\"/>\n"
        << "    <limit lower=\"" << Num(j.lower_deg * kDeg) << "\" upper=\""
        << Num(j.upper_deg * kDeg) << "\" velocity=\"" << Num(settings.max_velocity)
        << "\" effort=\"" << Num(settings.max_torque[i] * subject.strength) << "\"/>\n"
        << "  </joint>\n";
    parent = l.name;
  }
  // The third metacarpal head, distal end of the hand segment (a frame, no mass).
  out << "  <link name=\"hand_end\"/>\n"
      << "  <joint name=\"hand_end_fixed\" type=\"fixed\">\n"
      << "    <parent link=\"hand\"/>\n"
      << "    <child link=\"hand_end\"/>\n"
      << "    <origin xyz=\"0 0 " << Num(-arm.hand.length) << "\" rpy=\"0 0 0\"/>\n"
      << "  </joint>\n"
      << "</robot>\n";
  return out.str();
}

}  // namespace exo::model
