#include "exo/model/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/support/config_error.hpp"
#include "exo/support/format.hpp"
#include "exo/support/input_files.hpp"

namespace exo::model {
namespace {

/// Collects urdfdom's console_bridge messages while a parse runs.
class CapturingOutputHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages_.empty()) messages_ += "; ";
      messages_ += text;
    }
  }
  [[nodiscard]] const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

/// console_bridge's handler is process-global: serialise parses that swap it.
std::mutex& ParseMutex() {
  static std::mutex mutex;
  return mutex;
}

[[noreturn]] void Fail(std::string_view source, const std::string& what) {
  throw std::runtime_error(std::string(source) + ": " + what);
}

using support::FormatNumber;

void ValidateInertial(const urdf::Link& link, std::string_view source) {
  const urdf::Inertial& in = *link.inertial;
  const std::string where = "link '" + link.name + "': <inertial>";
  if (!std::isfinite(in.mass) || !(in.mass > 0.0)) {
    Fail(source, where + " mass " + FormatNumber(in.mass) + " kg must be positive");
  }
  const std::array<double, 6> values{in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz};
  for (double v : values) {
    if (!std::isfinite(v)) Fail(source, where + " inertia has a non-finite element");
  }
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia);
  const Eigen::Vector3d& moments = solver.eigenvalues();  // ascending
  const std::string listed = " (principal moments " + FormatNumber(moments(0)) + ", " +
                             FormatNumber(moments(1)) + ", " + FormatNumber(moments(2)) +
                             " kg m^2)";
  if (!(moments(0) > 0.0)) {
    Fail(source, where + " inertia is not positive definite" + listed);
  }
  // Triangle inequality of a rigid body: the largest principal moment cannot exceed the sum of
  // the other two. Allow a relative 1e-9 for values rounded when the file was written.
  if (moments(2) > (moments(0) + moments(1)) * (1.0 + 1e-9)) {
    Fail(source, where + " inertia violates the triangle inequality I1 + I2 >= I3" + listed);
  }
}

/// True when `link` or any link attached to it through fixed joints only has an <inertial>.
bool CarriesMass(const urdf::Link& link) {
  if (link.inertial) return true;
  // urdfdom fills child_joints and child_links in step, one entry per child.
  for (std::size_t i = 0; i < link.child_joints.size() && i < link.child_links.size(); ++i) {
    if (link.child_joints[i]->type == urdf::Joint::FIXED && CarriesMass(*link.child_links[i])) {
      return true;
    }
  }
  return false;
}

void ValidateJoint(const urdf::ModelInterface& model, const urdf::Joint& joint,
                   std::string_view source) {
  const std::string where = "joint '" + joint.name + "'";
  switch (joint.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
    case urdf::Joint::FIXED: break;
    default:
      Fail(source, where + ": type is not supported (expected revolute, continuous or fixed)");
  }
  if (joint.type == urdf::Joint::FIXED) return;
  const urdf::Vector3& a = joint.axis;
  const double norm = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
  if (!std::isfinite(norm) || norm < 1e-9) {
    Fail(source, where + ": <axis xyz> must be a non-zero vector");
  }
  if (joint.type == urdf::Joint::REVOLUTE) {
    if (!joint.limits) Fail(source, where + ": a revolute joint needs a <limit> element");
    const urdf::JointLimits& lim = *joint.limits;
    if (!(lim.lower <= lim.upper)) {
      Fail(source, where + ": <limit> lower " + FormatNumber(lim.lower) + " rad exceeds upper " +
                       FormatNumber(lim.upper) + " rad");
    }
    if (!(lim.velocity > 0.0)) {
      Fail(source, where + ": <limit> velocity must be positive [rad/s]");
    }
    if (!(lim.effort > 0.0)) Fail(source, where + ": <limit> effort must be positive [N m]");
  }
  const urdf::LinkConstSharedPtr child = model.getLink(joint.child_link_name);
  if (child && !CarriesMass(*child)) {
    Fail(source, where + ": child link '" + joint.child_link_name +
                     "' has no <inertial>, itself or through fixed links, so the joint has no "
                     "inertia to move");
  }
}

/// The numeric attributes of the URDF elements exohil reads (urdfdom turns some malformed
/// numbers, "nan" among them, into 0 without a word, which later reads as a wrong value).
struct NumericAttributes {
  const char* element;
  std::array<const char*, 6> attributes;  ///< nullptr-terminated when fewer
};
constexpr std::array<NumericAttributes, 7> kNumeric{{
    {"mass", {"value", nullptr}},
    {"inertia", {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}},
    {"origin", {"xyz", "rpy", nullptr}},
    {"axis", {"xyz", nullptr}},
    {"limit", {"lower", "upper", "effort", "velocity", nullptr}},
    {"dynamics", {"damping", "friction", nullptr}},
    {"safety_controller",
     {"soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity", nullptr}},
}};

/// Whether every whitespace-separated token of `text` is a finite decimal number.
bool FiniteNumbers(const char* text) {
  const char* p = text;
  bool any = false;
  while (*p != '\0') {
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
    if (*p == '\0') break;
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p || !std::isfinite(v)) return false;
    if (*end != '\0' && *end != ' ' && *end != '\t' && *end != '\n' && *end != '\r') return false;
    any = true;
    p = end;
  }
  return any;
}

/// "link 'x'" / "joint 'y'": the element's link or joint, for the message.
std::string Owner(const TiXmlElement* e) {
  for (const TiXmlNode* n = e; n != nullptr; n = n->Parent()) {
    const TiXmlElement* el = n->ToElement();
    if (el == nullptr) continue;
    const std::string value = el->ValueStr();
    if (value == "link" || value == "joint") {
      const char* name = el->Attribute("name");
      return value + " '" + (name != nullptr ? name : "?") + "': ";
    }
  }
  return {};
}

void CheckNumbers(const TiXmlElement* e, std::string_view source) {
  for (; e != nullptr; e = e->NextSiblingElement()) {
    for (const NumericAttributes& kind : kNumeric) {
      if (e->ValueStr() != kind.element) continue;
      for (const char* name : kind.attributes) {
        if (name == nullptr) break;
        const char* text = e->Attribute(name);
        if (text == nullptr || FiniteNumbers(text)) continue;
        Fail(std::string(source) + ":" + std::to_string(e->Row()),
             Owner(e) + "<" + kind.element + " " + name + "=\"" + text +
                 "\">: expected finite numbers");
      }
    }
    CheckNumbers(e->FirstChildElement(), source);
  }
}

/// Numbers urdfdom would read wrongly, with the line (docs/models.md "URDF checks").
void CheckNumericAttributes(const std::string& xml, std::string_view source) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    Fail(std::string(source) + ":" + std::to_string(doc.ErrorRow()),
         std::string("not valid XML: ") + doc.ErrorDesc());
  }
  CheckNumbers(doc.RootElement(), source);
}

[[noreturn]] void FailNotATree(std::string_view source, const std::string& what,
                               const std::string& rest) {
  Fail(source, what + rest + " (expected the joints to form a tree)");
}

/// The joints must form a tree: urdfdom (ros/urdfdom#154) accepts a link that is the child of
/// two joints (the last one wins as its parent, both list it as a child) and with it loops, which
/// every recursive walk over child_links (CarriesMass(), BuildKinematicTree()) would follow
/// forever.
void ValidateTree(const urdf::ModelInterface& model, std::string_view source) {
  std::map<std::string, std::string> parent_joint;  // child link -> the joint whose child it is
  for (const auto& [name, joint] : model.joints_) {
    const auto [it, first] = parent_joint.emplace(joint->child_link_name, name);
    if (!first) {
      FailNotATree(source, "link '" + joint->child_link_name + "' is the child of joints '",
                   it->second + "' and '" + name + "'");
    }
  }
  // With one parent per link, a walk up from any link reaches the root within as many steps as
  // there are links, unless it is in a loop.
  for (const auto& [child, joint_name] : parent_joint) {
    std::string link = child;
    for (std::size_t steps = 0; parent_joint.count(link) != 0; ++steps) {
      if (steps > model.links_.size()) {
        FailNotATree(source, "joint '" + joint_name + "': link '", child + "' is its own ancestor");
      }
      link = model.joints_.at(parent_joint.at(link))->parent_link_name;
    }
  }
}

/// Drops the links' references to their children: a model with a loop holds itself through
/// them and would never be freed.
void BreakLoops(urdf::ModelInterface& model) {
  for (auto& [name, link] : model.links_) {
    link->child_links.clear();
    link->child_joints.clear();
  }
}

}  // namespace

void ValidateUrdf(const urdf::ModelInterface& model, std::string_view source) {
  if (!model.getRoot()) Fail(source, "the URDF has no root link");
  ValidateTree(model, source);
  for (const auto& [name, link] : model.links_) {
    if (link->inertial) ValidateInertial(*link, source);
  }
  for (const auto& [name, joint] : model.joints_) ValidateJoint(model, *joint, source);
}

std::shared_ptr<urdf::ModelInterface> LoadUrdfString(const std::string& xml,
                                                     std::string_view source) {
  CheckNumericAttributes(xml, source);
  std::shared_ptr<urdf::ModelInterface> model;
  CapturingOutputHandler handler;
  {
    const std::lock_guard<std::mutex> lock(ParseMutex());
    console_bridge::useOutputHandler(&handler);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      console_bridge::restorePreviousOutputHandler();
      Fail(source, std::string("urdfdom rejected the URDF: ") + e.what());
    }
    console_bridge::restorePreviousOutputHandler();
  }
  if (!model) {
    Fail(source,
         "urdfdom rejected the URDF: " +
             (handler.messages().empty() ? std::string("(no message)") : handler.messages()));
  }
  try {
    ValidateUrdf(*model, source);
  } catch (const std::runtime_error&) {
    BreakLoops(*model);
    throw;
  }
  return model;
}

std::shared_ptr<urdf::ModelInterface> LoadUrdfFile(const std::string& path) {
  std::string text;
  try {
    text = support::ReadInputFile(path, "a URDF document");
  } catch (const support::ConfigError& e) {
    throw std::runtime_error(e.what());  // this file's documented error type
  }
  return LoadUrdfString(text, path);
}

}  // namespace exo::model
