#include "exo/controller/law/law_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::controller {
namespace {

constexpr std::array<const char*, kCuffs> kCuffKeys = {"ua", "fa", "ha"};

using support::FormatNumber;
using support::YamlReader;

/// The control-law file's shapes on top of the shared reader: required mappings, numbers and
/// lists ("missing (expected ...)" at the parent's line), per-joint lists and cuff force pairs.
class LawReader {
 public:
  explicit LawReader(const YamlReader& r) : r_(r) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key,
                         const std::string& what) const {
    r_.Fail(node, key, what);
  }

  /// `parent[field]` as a mapping whose keys are all in `allowed`.
  YAML::Node Map(const YAML::Node& parent, const std::string& field, const std::string& key,
                 std::initializer_list<std::string_view> allowed) const {
    const YAML::Node node = parent[field];
    if (!node) r_.Fail(parent, key, "missing (expected a mapping with " + Join(allowed) + ")");
    r_.CheckKeys(node, key, allowed);
    return node;
  }

  double Number(const YAML::Node& parent, const std::string& field, const std::string& key,
                const std::string& what) const {
    const YAML::Node node = parent[field];
    if (!node) r_.Fail(parent, key, "missing (expected " + what + ")");
    try {
      return r_.Number(node, key);
    } catch (const support::ConfigError& e) {
      throw support::ConfigError(std::string(e.what()) + " (" + what + ")");
    }
  }

  /// A list of exactly `n` numbers.
  std::vector<double> List(const YAML::Node& parent, const std::string& field,
                           const std::string& key, std::size_t n, const std::string& what) const {
    const YAML::Node node = parent[field];
    if (!node) {
      r_.Fail(parent, key,
              "missing (expected a list of " + std::to_string(n) + " numbers (" + what + "))");
    }
    return r_.Numbers(node, key, n, what);
  }

  JointVector Joints(const YAML::Node& parent, const std::string& field, const std::string& key,
                     const std::string& unit) const {
    const std::vector<double> v =
        List(parent, field, key, kJoints, unit + " per joint, SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3");
    JointVector out;
    for (int i = 0; i < kJoints; ++i) out(i) = v[static_cast<std::size_t>(i)];
    return out;
  }

  /// {ua: [F_y, F_z], fa: [...], ha: [...]} [N].
  CuffForcePair Pairs(const YAML::Node& parent, const std::string& field,
                      const std::string& key) const {
    const YAML::Node node = Map(parent, field, key, {"ua", "fa", "ha"});
    CuffForcePair out{};
    for (std::size_t c = 0; c < kCuffs; ++c) {
      const std::vector<double> v =
          List(node, kCuffKeys[c], key + "." + kCuffKeys[c], 2, "F_y, F_z in N");
      out[c] = {v[0], v[1]};
    }
    return out;
  }

 private:
  static std::string Join(std::initializer_list<std::string_view> names) {
    std::string s;
    for (const std::string_view n : names) s.append(s.empty() ? "" : ", ").append(n);
    return s;
  }

  const YamlReader& r_;
};

/// Range checks, shared by the loader and ValidateControlLawConfig(). Every value has a
/// physical range (docs/control-law.md "Configuration", column "range"); the bounds are named
/// constants below, each with why. With the file's reader (the loader) a message carries the
/// line of the value; without (a configuration built in code) it names the source and key.
class Checker {
 public:
  Checker(const std::string& source, const YamlReader* file) : source_(source), file_(file) {}

  void InRange(double v, double lo, double hi, const std::string& key,
               const std::string& unit) const {
    if (!(v >= lo && v <= hi)) {
      Fail(key, "expected a value in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]" + unit +
                    ", got " + FormatNumber(v));
    }
  }
  /// In (0, hi].
  void Positive(double v, double hi, const std::string& key, const std::string& unit) const {
    if (!(v > 0.0 && v <= hi)) {
      Fail(key,
           "expected a value in (0, " + FormatNumber(hi) + "]" + unit + ", got " + FormatNumber(v));
    }
  }
  /// Every joint in [lo, hi] (lo = 0), or in (0, hi] (`strictly_positive`).
  void Joints(const JointVector& v, double hi, const std::string& key, const std::string& unit,
              bool strictly_positive) const {
    for (int i = 0; i < kJoints; ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      if (strictly_positive) {
        Positive(v(i), hi, k, unit);
      } else {
        InRange(v(i), 0.0, hi, k, unit);
      }
    }
  }
  void Pairs(const CuffForcePair& p, double hi, const std::string& key) const {
    for (std::size_t c = 0; c < kCuffs; ++c) {
      for (std::size_t a = 0; a < 2; ++a) {
        Positive(p[c][a], hi, key + "." + kCuffKeys[c] + "[" + std::to_string(a) + "]", " N");
      }
    }
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    if (file_ != nullptr) file_->Fail(file_->Find(key), key, what);
    throw support::ConfigError(source_ + ": " + key + ": " + what);
  }

 private:
  const std::string& source_;
  const YamlReader* file_;
};

// The physical ranges (docs/control-law.md "Configuration", column "range"). The force-feedback
// gains are tuned by scripts/tune-gains (docs/control-law.md "Tuning") to half of each joint
// group's stability boundary on the strapped person; the boundaries it found lie between 1 and
// 3.5 (ff, bas, fcm, bas+fcm). The bound of 5 refuses a gain beyond every boundary found, where
// the exoskeleton would push back five times the person's own push: a typo guard. Whether a
// gain below it is stable is the tuning check's (exo_tuning_check_vcan) and, on the bench, the
// supervisor's. The fixed-arm sweep's limits (ff and bas 0.6, fcm 0.3) were the stiff worst
// case of a person who is not there.
constexpr double kMaxFfGain = 5.0;
constexpr double kMaxBasGain = 5.0;
constexpr double kMaxFcmGain = 5.0;
// The feed-forward scales weigh model terms: 1 is the model's own size, above it the
// exoskeleton pushes beyond its own weight and friction.
constexpr double kMaxScale = 1.0;
// Friction torques: the largest drive gives 0.3 N m x 100 = 30 N m at the joint; a friction
// model above 20 N m would spend most of it on friction compensation alone.
constexpr double kMaxFrictionNm = 20.0;
// Velocities of the friction curve [rad/s]: above 5 rad/s the curve's shape is beyond any
// joint's working speed (the paper's fastest joint, 9.45 rad/s peak, is a punch).
constexpr double kMaxFrictionVelocity = 5.0;
constexpr double kMaxViscous = 5.0;  // N m s/rad: 5 N m at 1 rad/s, the friction bound's order
// Cuff forces [N]: saturation, thresholds and coordination forces beyond 200 N are beyond what a
// strap transmits to an arm without harm (and beyond the sensors' 50 N default range).
constexpr double kMaxCuffForce = 200.0;
constexpr double kMaxLambda = 10.0;  // the FCM's weights: 1 in the paper
// The inertia feed-forward s_M on M qdd_hat = tau_net, and VMC's inertia reduction rho (the same
// term per joint): the part of the exoskeleton's inertia the drives carry. It closes a loop
// through the previous cycle's command (tau_net holds tau_applied): u_k = s u_{k-1} + ...,
// the strap force fed back with 1 / (1 - s) (docs/control-law.md "The acceleration estimate").
// s_M's bound is the closed-loop sweep's largest value that settled at the default gains (ff
// and bas+fcm diverged at 0.125). rho is VMC's one gain, tuned by scripts/tune-gains like every
// method's (docs/control-law.md "Tuning"); its bound 0.9 keeps the apparent inertia
// (1 - rho) M at least a tenth of the exoskeleton's (rho >= 1 would make it zero or negative).
constexpr double kMaxInertiaScale = 0.1;
constexpr double kMaxInertiaReduction = 0.9;
// The breakaway assistance supplies at most the missing static friction (fraction <= 1); the
// person's torque of full assistance has the friction torques' bound.
constexpr double kMaxBreakawayFraction = 1.0;

}  // namespace

std::string_view ToString(Method m) noexcept {
  switch (m) {
    case Method::kFeedForward: return "ff";
    case Method::kVirtualMass: return "vmc";
    case Method::kBas: return "bas";
    case Method::kFcm: return "fcm";
    case Method::kBasFcm: return "bas+fcm";
  }
  return "?";
}

Method ParseMethod(std::string_view text, std::string_view where) {
  for (const Method m :
       {Method::kFeedForward, Method::kVirtualMass, Method::kBas, Method::kFcm, Method::kBasFcm}) {
    if (text == ToString(m)) return m;
  }
  throw std::runtime_error(std::string(where) + ": unknown method '" + std::string(text) +
                           "' (expected ff, vmc, bas, fcm, bas+fcm)");
}

namespace {

void Validate(const ControlLawConfig& config, const YamlReader* file) {
  const Checker c(config.source, file);
  const FeedForwardConfig& ff = config.feedforward;
  c.InRange(ff.inertia_scale, 0.0, kMaxInertiaScale, "feedforward.inertia_scale", "");
  c.InRange(ff.coriolis_scale, 0.0, kMaxScale, "feedforward.coriolis_scale", "");
  c.InRange(ff.gravity_scale, 0.0, kMaxScale, "feedforward.gravity_scale", "");
  c.InRange(ff.friction_scale, 0.0, kMaxScale, "feedforward.friction_scale", "");
  for (std::size_t i = 0; i < kJoints; ++i) {
    const FrictionParameters& p = ff.friction[i];
    const std::string n = "[" + std::to_string(i) + "]";
    c.InRange(p.coulomb, 0.0, kMaxFrictionNm, "friction.coulomb" + n, " N m");
    if (!(p.stiction >= p.coulomb && p.stiction <= kMaxFrictionNm)) {
      c.Fail("friction.stiction" + n, "expected a value in [friction.coulomb" + n + " (" +
                                          FormatNumber(p.coulomb) + " N m), " +
                                          FormatNumber(kMaxFrictionNm) + "] N m, got " +
                                          FormatNumber(p.stiction));
    }
    c.Positive(p.stribeck_velocity, kMaxFrictionVelocity, "friction.stribeck_velocity" + n,
               " rad/s");
    c.Positive(p.smoothing_velocity, kMaxFrictionVelocity, "friction.smoothing_velocity" + n,
               " rad/s");
    c.InRange(p.viscous, 0.0, kMaxViscous, "friction.viscous" + n, " N m s/rad");
    c.InRange(p.breakaway_fraction, 0.0, kMaxBreakawayFraction, "friction.breakaway_fraction" + n,
              "");
    c.Positive(p.breakaway_torque, kMaxFrictionNm, "friction.breakaway_torque" + n, " N m");
  }
  c.InRange(config.classifier.redundant_gain, 0.0, 1.0, "classification.redundant_gain", "");
  c.Joints(config.ff.gain, kMaxFfGain, "ff.gain", " N m per N m", false);
  c.Pairs(config.bas.f_max, kMaxCuffForce, "bas.f_max");
  c.Joints(config.bas.gain, kMaxBasGain, "bas.gain", " N m per N m", false);
  c.Pairs(config.fcm.threshold, kMaxCuffForce, "fcm.threshold");
  c.Pairs(config.fcm.f_mc_c, kMaxCuffForce, "fcm.f_mc_c");
  c.Positive(config.fcm.lambda_elbow, kMaxLambda, "fcm.lambda_elbow", "");
  c.Positive(config.fcm.lambda_wrist, kMaxLambda, "fcm.lambda_wrist", "");
  c.Joints(config.fcm.gain, kMaxFcmGain, "fcm.gain", " N m per N m", false);
  c.Joints(config.bas_fcm.bas_gain, kMaxBasGain, "bas_fcm.bas_gain", " N m per N m", false);
  c.Joints(config.bas_fcm.fcm_gain, kMaxFcmGain, "bas_fcm.fcm_gain", " N m per N m", false);
  c.Joints(config.vmc.inertia_reduction, kMaxInertiaReduction, "vmc.inertia_reduction", "", false);
}

}  // namespace

void ValidateControlLawConfig(const ControlLawConfig& config) { Validate(config, nullptr); }

ControlLawConfig LoadControlLawConfig(const std::filesystem::path& path) {
  const YamlReader yaml = YamlReader::FromFile(path);
  const LawReader r(yaml);
  const YAML::Node& root = yaml.root();
  if (!root.IsMap()) r.Fail(root, "(file)", "expected a mapping");
  yaml.CheckKeys(
      root, "",
      {"classification", "feedforward", "friction", "ff", "bas", "fcm", "bas_fcm", "vmc"});
  const std::string source = path.string();
  ControlLawConfig config;
  config.source = source;

  const YAML::Node cls = r.Map(root, "classification", "classification", {"redundant_gain"});
  config.classifier.redundant_gain =
      r.Number(cls, "redundant_gain", "classification.redundant_gain", "a factor in [0, 1]");

  const YAML::Node ff =
      r.Map(root, "feedforward", "feedforward",
            {"inertia_scale", "coriolis_scale", "gravity_scale", "friction_scale"});
  FeedForwardConfig& f = config.feedforward;
  f.inertia_scale =
      r.Number(ff, "inertia_scale", "feedforward.inertia_scale", "a factor in [0, 0.1]");
  f.coriolis_scale =
      r.Number(ff, "coriolis_scale", "feedforward.coriolis_scale", "a factor in [0, 1]");
  f.gravity_scale =
      r.Number(ff, "gravity_scale", "feedforward.gravity_scale", "a factor in [0, 1]");
  f.friction_scale =
      r.Number(ff, "friction_scale", "feedforward.friction_scale", "a factor in [0, 1]");

  const YAML::Node fr = r.Map(root, "friction", "friction",
                              {"coulomb", "stiction", "stribeck_velocity", "smoothing_velocity",
                               "viscous", "breakaway_fraction", "breakaway_torque"});
  const JointVector fc = r.Joints(fr, "coulomb", "friction.coulomb", "f_c in N m");
  const JointVector fs = r.Joints(fr, "stiction", "friction.stiction", "f_s in N m");
  const JointVector vs =
      r.Joints(fr, "stribeck_velocity", "friction.stribeck_velocity", "v_s in rad/s");
  const JointVector a =
      r.Joints(fr, "smoothing_velocity", "friction.smoothing_velocity", "a in rad/s");
  const JointVector b = r.Joints(fr, "viscous", "friction.viscous", "b in N m s/rad");
  const JointVector beta =
      r.Joints(fr, "breakaway_fraction", "friction.breakaway_fraction", "beta in [0, 1]");
  const JointVector tau_on =
      r.Joints(fr, "breakaway_torque", "friction.breakaway_torque", "tau_on in N m");
  for (int i = 0; i < kJoints; ++i) {
    f.friction[static_cast<std::size_t>(i)] =
        FrictionParameters{fc(i), fs(i), vs(i), a(i), b(i), beta(i), tau_on(i)};
  }

  const YAML::Node dec = r.Map(root, "ff", "ff", {"gain"});
  config.ff.gain = r.Joints(dec, "gain", "ff.gain", "N m per N m");

  const YAML::Node bas = r.Map(root, "bas", "bas", {"f_max", "gain"});
  config.bas.f_max = r.Pairs(bas, "f_max", "bas.f_max");
  config.bas.gain = r.Joints(bas, "gain", "bas.gain", "N m per N m");

  const YAML::Node fcm =
      r.Map(root, "fcm", "fcm", {"threshold", "f_mc_c", "lambda_elbow", "lambda_wrist", "gain"});
  config.fcm.threshold = r.Pairs(fcm, "threshold", "fcm.threshold");
  config.fcm.f_mc_c = r.Pairs(fcm, "f_mc_c", "fcm.f_mc_c");
  config.fcm.lambda_elbow = r.Number(fcm, "lambda_elbow", "fcm.lambda_elbow", "lambda_c^e > 0");
  config.fcm.lambda_wrist = r.Number(fcm, "lambda_wrist", "fcm.lambda_wrist", "lambda_c^w > 0");
  config.fcm.gain = r.Joints(fcm, "gain", "fcm.gain", "N m per N m");

  const YAML::Node both = r.Map(root, "bas_fcm", "bas_fcm", {"bas_gain", "fcm_gain"});
  config.bas_fcm.bas_gain = r.Joints(both, "bas_gain", "bas_fcm.bas_gain", "N m per N m");
  config.bas_fcm.fcm_gain = r.Joints(both, "fcm_gain", "bas_fcm.fcm_gain", "N m per N m");

  const YAML::Node vmc = r.Map(root, "vmc", "vmc", {"inertia_reduction"});
  config.vmc.inertia_reduction =
      r.Joints(vmc, "inertia_reduction", "vmc.inertia_reduction", "rho in [0, 0.9]");

  Validate(config, &yaml);
  return config;
}

}  // namespace exo::controller
