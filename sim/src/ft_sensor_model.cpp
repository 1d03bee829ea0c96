#include "exo/sim/ft_sensor_model.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace exo::sim {

Wrench WrenchInSensorFrame(const btTransform& sensor, const btVector3& point,
                           const btVector3& force, const btVector3& torque) noexcept {
  const btMatrix3x3 rt = sensor.getBasis().transpose();
  const btVector3 f = rt * force;
  const btVector3 t = rt * (torque + (point - sensor.getOrigin()).cross(force));
  return {f.x(), f.y(), f.z(), t.x(), t.y(), t.z()};
}

FtSensorModel::FtSensorModel(const FtSensorParams& params)
    : params_(params), period_s_(0.0), rng_(params.seed) {
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error("F/T sensor '" + params_.name + "': " + what);
  };
  for (std::size_t i = 0; i < 6; ++i) {
    if (!(params_.noise_std[i] >= 0.0) || !std::isfinite(params_.noise_std[i])) {
      fail("noise_std[" + std::to_string(i) + "] must be finite and >= 0");
    }
    if (!std::isfinite(params_.bias[i])) fail("bias[" + std::to_string(i) + "] must be finite");
  }
  const auto positive = [&](double v, const char* key) {
    if (!(v > 0.0) || !std::isfinite(v)) fail(std::string(key) + " must be finite and > 0");
  };
  positive(params_.force_range_n, "force_range_n");
  positive(params_.torque_range_nm, "torque_range_nm");
  positive(params_.force_resolution_n, "force_resolution_n");
  positive(params_.torque_resolution_nm, "torque_resolution_nm");
  positive(params_.rate_hz, "rate_hz");
  period_s_ = 1.0 / params_.rate_hz;
}

bool FtSensorModel::Update(double time_s, const Wrench& true_wrench) noexcept {
  // Half a nanosecond of slack: SYNC instants k * period computed in floating point must count
  // as "at" the sampling instant.
  if (time_s + 5e-10 < next_sample_s_) return false;
  std::uint8_t mask = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    const bool force = i < 3;
    const double range = force ? params_.force_range_n : params_.torque_range_nm;
    const double quantum = force ? params_.force_resolution_n : params_.torque_resolution_nm;
    double x = true_wrench[i] + params_.bias[i];
    if (params_.noise_std[i] > 0.0) x += params_.noise_std[i] * normal_(rng_);
    if (!(std::abs(x) <= range)) {  // also NaN
      x = std::isnan(x) ? 0.0 : std::copysign(range, x);
      mask = static_cast<std::uint8_t>(mask | (1U << i));
    }
    output_.wrench[i] = std::round(x / quantum) * quantum;
  }
  output_.overload_mask = mask;
  output_.time_s = time_s;
  ++output_.count;
  // Next instant after time_s on the k / rate grid (a late Update() skips missed instants).
  next_sample_s_ = (std::floor((time_s + 5e-10) / period_s_) + 1.0) * period_s_;
  return true;
}

FtSensorState FtSensorModel::State() const {
  FtSensorState s;
  std::ostringstream rng;
  rng << rng_ << ' ' << normal_;
  s.rng = rng.str();
  s.next_sample_s = next_sample_s_;
  s.output = output_;
  return s;
}

void FtSensorModel::SetState(const FtSensorState& state) {
  std::istringstream rng(state.rng);
  std::mt19937_64 engine;
  std::normal_distribution<double> normal;
  rng >> engine >> normal;
  if (rng.fail()) {
    throw std::runtime_error("sensor " + params_.name +
                             ": rng: expected the text of a mt19937_64 engine and a normal "
                             "distribution");
  }
  rng_ = engine;
  normal_ = normal;
  next_sample_s_ = state.next_sample_s;
  output_ = state.output;
}

}  // namespace exo::sim
