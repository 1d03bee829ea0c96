#include "exo/controller/signals/signal_chain.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::controller {
namespace {

using support::FormatNumber;

// The physical ranges of the keys (docs/safety.md 2.5, column "range"), and why. The cutoffs are
// also below the Nyquist frequency of the cycle (checked against the period).
constexpr double kMaxCutoffHz = 500.0;         // Nyquist of the fastest cycle, 1 kHz
constexpr int kMaxTareSamples = 10'000;        // 125 s at 80 Hz: the person waits still for it
constexpr double kMaxTareForceSpread = 100.0;  // N: more is a push, not a still cuff
constexpr double kMaxTareTorqueSpread = 10.0;  // N m
constexpr double kMaxTareMotion = 1.0;         // rad: more is a motion, not a still arm
constexpr double kMaxForceRange = 2000.0;      // N: the largest six-axis cuff sensors
constexpr double kMaxTorqueRange = 200.0;      // N m

/// The checks, with the file's reader for the line (null: a configuration built in code).
class SignalChecker {
 public:
  explicit SignalChecker(const support::YamlReader* file) : file_(file) {}

  [[noreturn]] void Fail(std::string_view key, const std::string& value,
                         std::string_view what) const {
    const std::string full = "signals." + std::string(key);
    const std::string text = value + ": expected " + std::string(what);
    if (file_ != nullptr) file_->Fail(file_->Find(full), full, text);
    throw SignalConfigError(full + ": " + text);
  }
  void Positive(std::string_view key, double v, double hi, std::string_view unit) const {
    if (!std::isfinite(v) || !(v > 0.0) || v > hi) {
      Fail(key, FormatNumber(v), "a value in (0, " + FormatNumber(hi) + "] " + std::string(unit));
    }
  }
  void Cutoff(std::string_view key, double hz, double period_s) const {
    const double nyquist = std::min(0.5 / period_s, kMaxCutoffHz);
    if (!std::isfinite(hz) || hz < 0.0 || !(hz < nyquist)) {
      Fail(key, FormatNumber(hz),
           "a cutoff in [0, " + FormatNumber(nyquist) +
               ") Hz (0 = off; below the Nyquist frequency of the " +
               FormatNumber(std::round(period_s * 1e7) * 1e-4) + " ms cycle)");
    }
  }

 private:
  const support::YamlReader* file_;
};

void Validate(const SignalConfig& c, double period_s, const support::YamlReader* file) {
  if (!std::isfinite(period_s) || !(period_s > 0.0)) {
    throw SignalConfigError("cycle period: " + FormatNumber(period_s) +
                            ": expected a period > 0 s");
  }
  const SignalChecker k(file);
  k.Cutoff("ft_cutoff_hz", c.ft_cutoff_hz, period_s);
  if (c.velocity_source != VelocitySource::kDifferentiated &&
      c.velocity_source != VelocitySource::kDrive) {
    k.Fail("velocity_source", std::to_string(static_cast<int>(c.velocity_source)),
           "differentiated or drive");
  }
  k.Cutoff("velocity_cutoff_hz", c.velocity_cutoff_hz, period_s);
  k.Cutoff("acceleration_cutoff_hz", c.acceleration_cutoff_hz, period_s);
  if (c.tare_samples < 1 || c.tare_samples > kMaxTareSamples) {
    k.Fail("tare_samples", std::to_string(c.tare_samples),
           "a number of readings in [1, " + std::to_string(kMaxTareSamples) + "]");
  }
  k.Positive("tare_max_force_spread_n", c.tare_max_force_spread_n, kMaxTareForceSpread, "N");
  k.Positive("tare_max_torque_spread_nm", c.tare_max_torque_spread_nm, kMaxTareTorqueSpread, "N m");
  k.Positive("tare_max_joint_motion_rad", c.tare_max_joint_motion_rad, kMaxTareMotion, "rad");
  k.Positive("force_range_n", c.force_range_n, kMaxForceRange, "N");
  k.Positive("torque_range_nm", c.torque_range_nm, kMaxTorqueRange, "N m");
}

bool IsFinite(const Wrench& w) noexcept { return w.allFinite(); }

bool AtRange(const Wrench& w, double force_range, double torque_range) noexcept {
  for (int a = 0; a < 3; ++a) {
    if (std::abs(w(a)) >= force_range || std::abs(w(a + 3)) >= torque_range) return true;
  }
  return false;
}

}  // namespace

std::string_view ToString(VelocitySource s) noexcept {
  switch (s) {
    case VelocitySource::kDifferentiated: return "differentiated";
    case VelocitySource::kDrive: return "drive";
  }
  return "?";
}

std::string_view ToString(TareStatus s) noexcept {
  switch (s) {
    case TareStatus::kCollecting: return "collecting";
    case TareStatus::kDone: return "done";
    case TareStatus::kMoved: return "moved";
    case TareStatus::kSaturated: return "saturated";
    case TareStatus::kNonFinite: return "non-finite";
  }
  return "?";
}

std::string_view ToString(SignalStatus s) noexcept {
  switch (s) {
    case SignalStatus::kTaring: return "taring";
    case SignalStatus::kReady: return "ready";
    case SignalStatus::kTareFailed: return "tare failed";
  }
  return "?";
}

void ValidateSignalConfig(const SignalConfig& c, double period_s) {
  Validate(c, period_s, nullptr);
}

SignalConfig LoadSignalConfig(const std::filesystem::path& file, std::string_view section,
                              double period_s) {
  const support::YamlReader r = support::YamlReader::FromFile(file);
  SignalConfig c;
  const std::string sec(section);
  const YAML::Node node = r.TopLevel(sec);
  if (node.IsNull()) return c;
  using Node = const YAML::Node&;
  using Key = const std::string&;
  const auto number = [&](double& out) { return r.NumberInto(out); };
  const auto integer = [&](int& out) { return r.IntegerInto(out, 1, 1'000'000); };
  r.Section(node, sec,
            {{"ft_cutoff_hz", number(c.ft_cutoff_hz)},
             {"velocity_cutoff_hz", number(c.velocity_cutoff_hz)},
             {"acceleration_cutoff_hz", number(c.acceleration_cutoff_hz)},
             {"tare_samples", integer(c.tare_samples)},
             {"tare_max_force_spread_n", number(c.tare_max_force_spread_n)},
             {"tare_max_torque_spread_nm", number(c.tare_max_torque_spread_nm)},
             {"tare_max_joint_motion_rad", number(c.tare_max_joint_motion_rad)},
             {"force_range_n", number(c.force_range_n)},
             {"torque_range_nm", number(c.torque_range_nm)},
             {"velocity_source", [&](Node n, Key k) {
                const std::string t = r.String(n, k);
                if (t == "differentiated") {
                  c.velocity_source = VelocitySource::kDifferentiated;
                } else if (t == "drive") {
                  c.velocity_source = VelocitySource::kDrive;
                } else {
                  r.Fail(n, k, "expected differentiated or drive, got '" + t + "'");
                }
              }}});
  if (period_s > 0.0) Validate(c, period_s, &r);
  return c;
}

// ---------------------------------------------------------------------------------------------
// SensorTare

SensorTare::SensorTare(const SignalConfig& config) noexcept
    : needed_(config.tare_samples),
      max_force_spread_(config.tare_max_force_spread_n),
      max_torque_spread_(config.tare_max_torque_spread_nm),
      force_range_(config.force_range_n),
      torque_range_(config.torque_range_nm) {}

void SensorTare::Restart() noexcept {
  status_ = TareStatus::kCollecting;
  count_ = 0;
  sum_.setZero();
  min_.setZero();
  max_.setZero();
  bias_.setZero();
}

TareStatus SensorTare::Add(const Wrench& raw, std::uint8_t overload_mask) noexcept {
  if (status_ != TareStatus::kCollecting) return status_;
  if (!IsFinite(raw)) return status_ = TareStatus::kNonFinite;
  if (overload_mask != 0 || AtRange(raw, force_range_, torque_range_)) {
    return status_ = TareStatus::kSaturated;
  }
  if (count_ == 0) {
    min_ = raw;
    max_ = raw;
  } else {
    min_ = min_.cwiseMin(raw);
    max_ = max_.cwiseMax(raw);
  }
  sum_ += raw;
  ++count_;
  const Wrench spread = max_ - min_;
  for (int a = 0; a < 3; ++a) {
    if (spread(a) > max_force_spread_ || spread(a + 3) > max_torque_spread_) {
      return status_ = TareStatus::kMoved;
    }
  }
  if (count_ >= needed_) {
    bias_ = sum_ / static_cast<double>(count_);
    status_ = TareStatus::kDone;
  }
  return status_;
}

// ---------------------------------------------------------------------------------------------
// SignalChain

SignalChain::SignalChain(const SignalConfig& config, double period_s)
    : config_(config), period_s_(period_s) {
  ValidateSignalConfig(config, period_s);
  for (int s = 0; s < kCuffs; ++s) {
    tare_[s] = SensorTare(config);
    ft_filter_[s] = LowPassFilter<6>(config.ft_cutoff_hz, period_s);
  }
  velocity_from_position_ = Differentiator<kJoints>(config.velocity_cutoff_hz, period_s);
  velocity_filter_ = LowPassFilter<kJoints>(config.velocity_cutoff_hz, period_s);
  acceleration_ = Differentiator<kJoints>(config.acceleration_cutoff_hz, period_s);
}

void SignalChain::Reset() noexcept {
  started_ = false;
  seen_.fill(false);
  stats_ = SignalStats{};
  RestartTare();
}

void SignalChain::RestartTare() noexcept {
  for (auto& t : tare_) t.Restart();
  joints_moved_ = false;
  q_start_ = q_;
}

TareStatus SignalChain::tare_status() const noexcept {
  if (joints_moved_) return TareStatus::kMoved;
  bool collecting = false;
  for (const auto& t : tare_) {
    if (t.status() == TareStatus::kCollecting) {
      collecting = true;
    } else if (t.status() != TareStatus::kDone) {
      return t.status();
    }
  }
  return collecting ? TareStatus::kCollecting : TareStatus::kDone;
}

SignalStatus SignalChain::Update(const SignalSample& sample, ControlInput& out) noexcept {
  ++stats_.cycles;
  // Joints: take each fresh, finite sample; hold the last good one otherwise.
  Eigen::Matrix<bool, kJoints, 1> fresh;
  for (int j = 0; j < kJoints; ++j) {
    const JointSample& js = sample.joints[j];
    fresh(j) = js.position_fresh && std::isfinite(js.position_rad);
    if (fresh(j)) {
      q_(j) = js.position_rad;
    } else {
      ++stats_.position_held[j];
    }
    if (js.velocity_fresh && std::isfinite(js.velocity_rad_s)) {
      qd_drive_(j) = js.velocity_rad_s;
    } else if (config_.velocity_source == VelocitySource::kDrive) {
      ++stats_.velocity_held[j];
    }
  }
  // Sensors: the same policy on the raw reading.
  for (int s = 0; s < kCuffs; ++s) {
    const SensorSample& ss = sample.sensors[s];
    if (ss.fresh && IsFinite(ss.wrench)) {
      last_wrench_[s] = ss.wrench;
      if (ss.overload_mask != 0 ||
          AtRange(ss.wrench, config_.force_range_n, config_.torque_range_nm)) {
        ++stats_.sensor_saturated[s];
      }
    } else {
      ++stats_.sensor_held[s];
    }
  }

  if (!started_) {
    // Filters at rest at the first sample.
    started_ = true;
    velocity_from_position_.Reset(q_);
    velocity_filter_.Reset(qd_drive_);
    acceleration_.Reset(JointVector::Zero());
    for (int s = 0; s < kCuffs; ++s) ft_filter_[s].Reset(Wrench::Zero());
    q_start_ = q_;
    gap_.setOnes();
  }

  // A joint's first position is no difference: it seeds the differentiator (and the tare's
  // start position), so that a drive whose first frame comes late gives no velocity spike.
  Eigen::Matrix<bool, kJoints, 1> differentiate = fresh;
  for (int j = 0; j < kJoints; ++j) {
    if (fresh(j) && !seen_[j]) {
      seen_[j] = true;
      differentiate(j) = false;
      velocity_from_position_.Seed(j, q_(j));
      q_start_(j) = q_(j);
    }
  }

  // Velocity.
  JointVector qd;
  if (config_.velocity_source == VelocitySource::kDifferentiated) {
    qd = velocity_from_position_.Step(q_, differentiate, gap_);
  } else {
    qd = velocity_filter_.Step(qd_drive_);
  }
  for (int j = 0; j < kJoints; ++j) gap_(j) = fresh(j) ? 1 : gap_(j) + 1;
  const JointVector qdd = acceleration_.Step(qd);

  // Tare, then the F/T filters on the tared readings.
  for (int s = 0; s < kCuffs; ++s) {
    const SensorSample& ss = sample.sensors[s];
    if (tare_[s].status() == TareStatus::kCollecting && ss.fresh) {
      tare_[s].Add(ss.wrench, ss.overload_mask);
    }
  }
  if (tare_status() == TareStatus::kCollecting &&
      ((q_ - q_start_).cwiseAbs().maxCoeff() > config_.tare_max_joint_motion_rad)) {
    joints_moved_ = true;
  }
  const TareStatus tare = tare_status();
  for (int s = 0; s < kCuffs; ++s) {
    if (tare == TareStatus::kDone) {
      out.wrench[s] = ft_filter_[s].Step(tare_[s].Apply(last_wrench_[s]));
    } else {
      // Keep the filter at rest at zero until the bias exists: no step when taring ends.
      ft_filter_[s].Reset(Wrench::Zero());
      out.wrench[s].setZero();
    }
  }

  out.q = q_;
  out.qd = qd;
  out.qdd = qdd;
  out.dt = period_s_;
  if (tare == TareStatus::kDone) return SignalStatus::kReady;
  if (tare == TareStatus::kCollecting) return SignalStatus::kTaring;
  return SignalStatus::kTareFailed;
}

}  // namespace exo::controller
