#pragma once
/// @file
/// Discrete filters of the signal chain (docs/safety.md, "Signals"): a second-order Butterworth
/// low-pass designed by the bilinear transform with pre-warping, and a differentiator (backward
/// difference followed by that low-pass). Per channel, fixed size, noexcept, no heap memory.
///
/// Discretisation. The analogue prototype H(s) = wc^2 / (s^2 + sqrt(2) wc s + wc^2) is mapped by
/// s = (2/T) (1 - z^-1) / (1 + z^-1) with the cutoff pre-warped, wc = (2/T) tan(pi fc T), so
/// that the discrete filter's gain at fc is exactly 1/sqrt(2) (-3.01 dB) and its DC gain is 1.
/// With K = tan(pi fc T) and n = 1 / (1 + sqrt(2) K + K^2):
///   b0 = K^2 n, b1 = 2 b0, b2 = b0, a1 = 2 (K^2 - 1) n, a2 = (1 - sqrt(2) K + K^2) n,
///   y[k] = b0 x[k] + b1 x[k-1] + b2 x[k-2] - a1 y[k-1] - a2 y[k-2]
/// (run as direct form II transposed). A cutoff of 0 makes the filter a pass-through.

#include <Eigen/Core>
#include <cmath>

namespace exo::controller {

/// Coefficients of one biquad section (a0 normalised to 1).
struct BiquadCoefficients {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;  ///< numerator
  double a1 = 0.0, a2 = 0.0;            ///< denominator (a0 = 1)
};

/// The bilinear-transform second-order Butterworth low-pass of the file comment.
/// @param cutoff_hz  -3 dB frequency [Hz]; 0 gives the identity (b0 = 1)
/// @param period_s   sample period T [s]
/// Precondition (checked by the configuration validators, not here): period_s > 0 and
/// 0 <= cutoff_hz < 1 / (2 period_s). Outside it the identity is returned.
[[nodiscard]] inline BiquadCoefficients DesignButterworthLowPass(double cutoff_hz,
                                                                 double period_s) noexcept {
  BiquadCoefficients c;
  if (!(period_s > 0.0) || !(cutoff_hz > 0.0) || !(cutoff_hz * period_s < 0.5)) return c;
  constexpr double kPi = 3.14159265358979323846;
  const double k = std::tan(kPi * cutoff_hz * period_s);
  const double k2 = k * k;
  const double n = 1.0 / (1.0 + std::sqrt(2.0) * k + k2);
  c.b0 = k2 * n;
  c.b1 = 2.0 * c.b0;
  c.b2 = c.b0;
  c.a1 = 2.0 * (k2 - 1.0) * n;
  c.a2 = (1.0 - std::sqrt(2.0) * k + k2) * n;
  return c;
}

/// A biquad low-pass on `Channels` independent channels (same coefficients on each).
template <int Channels>
class LowPassFilter {
 public:
  using Vector = Eigen::Matrix<double, Channels, 1>;

  LowPassFilter() = default;
  /// @param cutoff_hz, period_s  as DesignButterworthLowPass()
  LowPassFilter(double cutoff_hz, double period_s) noexcept
      : c_(DesignButterworthLowPass(cutoff_hz, period_s)) {}

  [[nodiscard]] const BiquadCoefficients& coefficients() const noexcept { return c_; }

  /// Sets the state to the steady state of a constant input `x0` (output = x0 from now on).
  void Reset(const Vector& x0) noexcept {
    s2_ = (c_.b2 - c_.a2) * x0;
    s1_ = (c_.b1 - c_.a1) * x0 + s2_;
  }
  /// One sample in, one sample out.
  Vector Step(const Vector& x) noexcept {
    Vector y = c_.b0 * x + s1_;  // not const: returned by move
    s1_ = c_.b1 * x - c_.a1 * y + s2_;
    s2_ = c_.b2 * x - c_.a2 * y;
    return y;
  }

 private:
  BiquadCoefficients c_;
  Vector s1_ = Vector::Zero();
  Vector s2_ = Vector::Zero();
};

/// Derivative estimate: backward difference (x[k] - x[k-1]) / (gap T), then the low-pass.
/// `gap` is the number of periods since the previous sample (1 normally, more after missed
/// samples); with gap 0 (no new sample) the last raw difference is fed again.
template <int Channels>
class Differentiator {
 public:
  using Vector = Eigen::Matrix<double, Channels, 1>;

  Differentiator() = default;
  /// @param cutoff_hz  cutoff of the low-pass after the difference [Hz] (0: none)
  /// @param period_s   sample period T [s], > 0
  Differentiator(double cutoff_hz, double period_s) noexcept
      : filter_(cutoff_hz, period_s), period_s_(period_s) {}

  /// Starts at rest at `x0`: derivative 0.
  void Reset(const Vector& x0) noexcept {
    previous_ = x0;
    raw_ = Vector::Zero();
    filter_.Reset(raw_);
  }
  /// Starts channel `i` again at `x` (no difference to the previous value): raw derivative 0;
  /// the low-pass state is kept.
  void Seed(int i, double x) noexcept {
    previous_(i) = x;
    raw_(i) = 0.0;
  }
  /// Channel-wise: where `fresh(i)` the difference to the last fresh sample over gap(i) periods;
  /// elsewhere the last raw difference is kept. Returns the filtered derivative [unit/s].
  Vector Step(const Vector& x, const Eigen::Matrix<bool, Channels, 1>& fresh,
              const Eigen::Matrix<int, Channels, 1>& gap) noexcept {
    for (int i = 0; i < Channels; ++i) {
      if (fresh(i) && gap(i) > 0) {
        raw_(i) = (x(i) - previous_(i)) / (gap(i) * period_s_);
        previous_(i) = x(i);
      }
    }
    return filter_.Step(raw_);
  }
  /// All channels fresh, gap 1.
  Vector Step(const Vector& x) noexcept {
    raw_ = (x - previous_) / period_s_;
    previous_ = x;
    return filter_.Step(raw_);
  }
  /// The unfiltered difference of the last Step() [unit/s].
  [[nodiscard]] const Vector& raw() const noexcept { return raw_; }

 private:
  LowPassFilter<Channels> filter_;
  double period_s_ = 1.0;
  Vector previous_ = Vector::Zero();
  Vector raw_ = Vector::Zero();
};

}  // namespace exo::controller
