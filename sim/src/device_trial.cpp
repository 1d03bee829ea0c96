#include <cmath>
#include <cstdio>
#include <numbers>

#include "exo/sim/devices/trial.hpp"

namespace exo::sim::devices {

double TrialRandom::Uniform() noexcept { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double TrialRandom::TruncatedNormal(double limit) noexcept {
  for (;;) {
    const double u1 = 1.0 - Uniform();  // (0, 1]: the logarithm is finite
    const double u2 = Uniform();
    const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    if (std::abs(z) <= limit) return z;
  }
}

TrialDraw DrawTrial(const TrialConfig& config, std::uint64_t seed) {
  TrialRandom random(seed);
  TrialDraw d;
  d.seed = seed;
  const char* names[3] = {"UA", "FA", "HA"};
  for (std::size_t c = 0; c < 3; ++c) {
    CuffDonning& cuff = d.cuffs[c];
    cuff.name = names[c];
    for (std::size_t a = 0; a < 3; ++a) {
      cuff.offset_mm[a] = config.offset_mm_std[a] * random.TruncatedNormal(kDonningTruncation);
    }
    for (std::size_t a = 0; a < 3; ++a) {
      cuff.offset_deg[a] = config.offset_deg_std[a] * random.TruncatedNormal(kDonningTruncation);
    }
    cuff.tightness = random.Uniform(config.tightness[0], config.tightness[1]);
  }
  human::MotorNoiseParams& n = d.motor_noise;
  n.base_nm = config.noise_base_nm;
  n.signal_fraction = config.noise_signal_fraction;
  n.num_sines = config.noise_sines;
  for (std::size_t j = 0; j < 9; ++j) {
    for (std::size_t k = 0; k < static_cast<std::size_t>(n.num_sines); ++k) {
      const double f_hz = random.Uniform(config.noise_band_hz[0], config.noise_band_hz[1]);
      n.omega[j][k] = 2.0 * std::numbers::pi * f_hz;
      n.phase[j][k] = 2.0 * std::numbers::pi * random.Uniform();
    }
  }
  return d;
}

namespace {

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

}  // namespace

std::string DescribeCuff(const CuffDonning& cuff) {
  std::string s = cuff.name + " offset_mm";
  for (const double v : cuff.offset_mm) s += " " + Num(v);
  s += " offset_deg";
  for (const double v : cuff.offset_deg) s += " " + Num(v);
  return s + " tightness " + Num(cuff.tightness);
}

std::string DescribeMotorNoise(const TrialConfig& c) {
  return "motor_noise base_nm " + Num(c.noise_base_nm) + " signal_fraction " +
         Num(c.noise_signal_fraction) + " band_hz " + Num(c.noise_band_hz[0]) + " " +
         Num(c.noise_band_hz[1]) + " sines " + std::to_string(c.noise_sines);
}

}  // namespace exo::sim::devices
