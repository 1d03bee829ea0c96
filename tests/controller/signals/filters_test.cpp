// The signal chain's filters against analytic responses computed here independently of
// filters.hpp: the analogue Butterworth prototype evaluated through the bilinear map, the
// continuous step response, the ramp lag of a second-order low-pass, and exact derivatives.
#include "exo/controller/signals/filters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

namespace exo::controller {
namespace {

constexpr double kPi = 3.14159265358979323846;
using Complex = std::complex<double>;
using Vec1 = Eigen::Matrix<double, 1, 1>;

/// The analogue prototype wc^2 / (s^2 + sqrt(2) wc s + wc^2) at the bilinear image of
/// z = exp(j w T), with wc pre-warped as (2/T) tan(pi fc T). Independent of the coefficients.
Complex BilinearButterworth(double f_hz, double fc_hz, double period_s) {
  const double wc = 2.0 / period_s * std::tan(kPi * fc_hz * period_s);
  const Complex z = std::polar(1.0, 2.0 * kPi * f_hz * period_s);
  const Complex s = 2.0 / period_s * (1.0 - 1.0 / z) / (1.0 + 1.0 / z);
  return wc * wc / (s * s + std::sqrt(2.0) * wc * s + wc * wc);
}

/// Backward difference (1 - z^-1) / T at z = exp(j w T).
Complex BackwardDifference(double f_hz, double period_s) {
  const Complex z = std::polar(1.0, 2.0 * kPi * f_hz * period_s);
  return (1.0 - 1.0 / z) / period_s;
}

/// Runs `filter` on sin(2 pi f t) for `settle` periods, then returns the complex amplitude
/// (least-squares projection over `periods` whole periods of `samples_per_period` samples).
template <typename StepFn>
Complex MeasureSine(StepFn step, double f_hz, double period_s, int samples_per_period, int settle,
                    int periods) {
  int k = 0;
  for (; k < settle * samples_per_period; ++k) step(std::sin(2.0 * kPi * f_hz * k * period_s));
  double re = 0.0, im = 0.0;
  const int n = periods * samples_per_period;
  for (int i = 0; i < n; ++i, ++k) {
    const double phase = 2.0 * kPi * f_hz * k * period_s;
    const double y = step(std::sin(phase));
    re += y * std::sin(phase);  // in-phase with the input
    im += y * std::cos(phase);  // quadrature
  }
  return Complex(2.0 * re / n, 2.0 * im / n);
}

TEST(LowPassFilterTest, GainAtCutoffIsMinus3dB) {
  // 1 kHz with fc = 10 Hz, and the paper's 80 Hz with fc = 10 Hz (close to Nyquist: only the
  // pre-warping keeps the gain at fc exact). |H(fc)| = 1/sqrt(2) by the Butterworth definition.
  // Tolerance 1e-9: whole periods of exactly sampled sines make the projection exact; what is
  // left is rounding and the transient, decayed by exp(-zeta wc t) < 1e-20 after 50 periods.
  struct Case {
    double fs, fc;
    int samples_per_period;
  };
  for (const Case c : {Case{1000.0, 10.0, 100}, Case{80.0, 10.0, 8}}) {
    LowPassFilter<1> f(c.fc, 1.0 / c.fs);
    auto step = [&](double x) { return f.Step(Vec1(x))(0); };
    const Complex h = MeasureSine(step, c.fc, 1.0 / c.fs, c.samples_per_period, 50, 20);
    EXPECT_NEAR(std::abs(h), 1.0 / std::sqrt(2.0), 1e-9) << "fs " << c.fs;
    EXPECT_NEAR(20.0 * std::log10(std::abs(h)), -3.0103, 1e-4) << "fs " << c.fs;
    // Phase of a 2nd-order Butterworth at its cutoff: -90 degrees (the bilinear map keeps it).
    EXPECT_NEAR(std::arg(h), -kPi / 2.0, 1e-9) << "fs " << c.fs;
  }
}

TEST(LowPassFilterTest, FrequencyResponseMatchesBilinearPrototype) {
  // Several frequencies at 80 Hz, fc = 10 Hz; 80 samples per period of a 1 Hz grid.
  const double period = 1.0 / 80.0;
  for (double f_hz : {1.0, 5.0, 20.0, 30.0}) {
    LowPassFilter<1> f(10.0, period);
    auto step = [&](double x) { return f.Step(Vec1(x))(0); };
    const Complex h = MeasureSine(step, f_hz, period, 80, 20, 10);
    const Complex want = BilinearButterworth(f_hz, 10.0, period);
    // Same tolerance argument as above.
    EXPECT_NEAR(h.real(), want.real(), 1e-9) << f_hz << " Hz";
    EXPECT_NEAR(h.imag(), want.imag(), 1e-9) << f_hz << " Hz";
  }
}

TEST(LowPassFilterTest, StepResponseFollowsContinuousButterworth) {
  // fc = 1 Hz at 10 kHz: the bilinear filter approximates the continuous one closely. The
  // continuous unit-step response of wc^2/(s^2 + 2 zeta wc s + wc^2), zeta = 1/sqrt(2), is
  // 1 - exp(-zeta wc t) (cos(wd t) + zeta/sqrt(1-zeta^2) sin(wd t)), wd = wc sqrt(1 - zeta^2).
  // The trapezoidal (bilinear) discretisation of a step differs from it by about half a sample
  // in time, so the tolerance is T/2 times the largest slope (0.46 wc for this filter) plus
  // margin: 0.5e-4 s x 0.46 x 6.28 /s = 1.5e-4 -> 3e-4.
  const double period = 1e-4, fc = 1.0;
  const double wc = 2.0 * kPi * fc, zeta = 1.0 / std::sqrt(2.0);
  const double wd = wc * std::sqrt(1.0 - zeta * zeta);
  LowPassFilter<1> f(fc, period);
  f.Reset(Vec1(0.0));
  double peak = 0.0, max_error = 0.0;
  for (int k = 0; k < 30000; ++k) {
    const double y = f.Step(Vec1(1.0))(0);
    const double t = k * period;
    const double want =
        1.0 - std::exp(-zeta * wc * t) *
                  (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t));
    max_error = std::max(max_error, std::abs(y - want));
    peak = std::max(peak, y);
  }
  EXPECT_LT(max_error, 3e-4);
  // Overshoot of the continuous filter: exp(-pi zeta / sqrt(1 - zeta^2)) = exp(-pi) = 4.32 %.
  // The half-sample shift moves the peak in time, not its height; the warping at fc/fs = 1e-4
  // is (pi 1e-4)^2 / 3 = 3e-9 relative, and sampling the flat peak errs by y'' T^2 / 8 < 1e-8:
  // 1e-6.
  EXPECT_NEAR(peak - 1.0, std::exp(-kPi), 1e-6);
  // DC gain 1: after 10 s more (57 time constants 1/(zeta wc)), the final value. At
  // fc/fs = 1e-4 the denominator sum 1 + a1 + a2 = 4 K^2 n ~ 4e-7 is formed from terms of
  // order 1, so the DC gain carries a rounding error of about eps / (4 K^2) = 5.6e-10: 2e-9.
  double y = 0.0;
  for (int k = 0; k < 100000; ++k) y = f.Step(Vec1(1.0))(0);
  EXPECT_NEAR(y, 1.0, 2e-9);
}

TEST(LowPassFilterTest, ResetGivesSteadyStateAndZeroCutoffPassesThrough) {
  LowPassFilter<2> f(10.0, 1.0 / 80.0);
  f.Reset(Eigen::Vector2d(3.0, -2.0));
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector2d y = f.Step(Eigen::Vector2d(3.0, -2.0));
    EXPECT_NEAR(y(0), 3.0, 1e-12);
    EXPECT_NEAR(y(1), -2.0, 1e-12);
  }
  LowPassFilter<1> off(0.0, 1.0 / 80.0);
  EXPECT_EQ(off.Step(Vec1(7.5))(0), 7.5);
  EXPECT_EQ(off.Step(Vec1(-1.25))(0), -1.25);
}

TEST(DifferentiatorTest, QuadraticGivesExactAccelerationAndLaggedVelocity) {
  // q = c t^2. The backward difference gives 2 c t - c T exactly. A discrete low-pass with DC
  // gain 1 turns a ramp into the same ramp delayed by its DC group delay, which for the
  // bilinear filter equals the prototype's, sqrt(2)/wc with the pre-warped wc (d(w_a)/dw = 1
  // at w = 0). So qd -> 2 c (t - T/2 - sqrt(2)/wc) and the second difference -> 2 c exactly.
  // Tolerance: rounding only after the transient (exp(-zeta wc t) < 1e-30 after 4 s), on
  // values of order 100: 1e-8.
  const double period = 1e-3, c = 1.5;
  const double fv = 20.0, fa = 10.0;
  Differentiator<1> velocity(fv, period);
  Differentiator<1> acceleration(fa, period);
  velocity.Reset(Vec1(0.0));
  acceleration.Reset(Vec1(0.0));
  const double wc = 2.0 / period * std::tan(kPi * fv * period);
  double qd = 0.0, qdd = 0.0, t = 0.0;
  for (int k = 0; k <= 8000; ++k) {
    t = k * period;
    qd = velocity.Step(Vec1(c * t * t))(0);
    qdd = acceleration.Step(Vec1(qd))(0);
  }
  EXPECT_NEAR(qd, 2.0 * c * (t - period / 2.0 - std::sqrt(2.0) / wc), 1e-8);
  EXPECT_NEAR(qdd, 2.0 * c, 1e-8);
}

TEST(DifferentiatorTest, SineMatchesAnalyticChainAndTrueDerivative) {
  // q = sin(2 pi f t) at 80 Hz (the paper's rate), f = 1 Hz. Expected qd amplitude:
  // D(z) Hv(z), qdd: D(z)^2 Hv(z) Ha(z), evaluated at z = exp(j w T) from the formulas above.
  const double period = 1.0 / 80.0, f_hz = 1.0;
  Differentiator<1> velocity(20.0, period);
  Differentiator<1> acceleration(10.0, period);
  velocity.Reset(Vec1(0.0));
  acceleration.Reset(Vec1(0.0));
  double last_qd = 0.0;
  auto qd_step = [&](double q) {
    last_qd = velocity.Step(Vec1(q))(0);
    return last_qd;
  };
  const Complex hv = MeasureSine(qd_step, f_hz, period, 80, 20, 10);
  const Complex d = BackwardDifference(f_hz, period);
  const Complex want_v = d * BilinearButterworth(f_hz, 20.0, period);
  // Tolerance 1e-9 relative to amplitude 2 pi: exact projection, as in LowPassFilterTest.
  EXPECT_NEAR(hv.real(), want_v.real(), 1e-8);
  EXPECT_NEAR(hv.imag(), want_v.imag(), 1e-8);
  // Against the true derivative w cos(w t): the backward difference has gain sin(wT/2)/(wT/2)
  // = 1 - 2.6e-4 at 1 Hz and 80 Hz, the 20 Hz Butterworth 1 - (f/fc)^4/2 = 1 - 3e-6, so the
  // amplitude is within 1e-3 of w; the lag is half a sample (T/2 = 6.25 ms) plus the filter's
  // low-frequency group delay sqrt(2)/wc with the pre-warped wc = (2/T) tan(pi fc T) = 160 /s
  // (8.84 ms). Higher-order phase terms are of relative size (w/wc)^2 = 1.5e-3: 0.1 ms.
  const double w = 2.0 * kPi * f_hz;
  EXPECT_NEAR(std::abs(hv) / w, 1.0, 1e-3);
  const double lag_s = -(std::arg(hv) - kPi / 2.0) / w;
  const double wc_v = 2.0 / period * std::tan(kPi * 20.0 * period);
  EXPECT_NEAR(lag_s, period / 2.0 + std::sqrt(2.0) / wc_v, 1e-4);

  Differentiator<1> v2(20.0, period);
  Differentiator<1> a2(10.0, period);
  v2.Reset(Vec1(0.0));
  a2.Reset(Vec1(0.0));
  auto qdd_step = [&](double q) { return a2.Step(v2.Step(Vec1(q)))(0); };
  const Complex ha = MeasureSine(qdd_step, f_hz, period, 80, 20, 10);
  const Complex want_a =
      d * d * BilinearButterworth(f_hz, 20.0, period) * BilinearButterworth(f_hz, 10.0, period);
  EXPECT_NEAR(ha.real(), want_a.real(), 1e-7);  // amplitude (2 pi)^2 ~ 39: 1e-9 relative
  EXPECT_NEAR(ha.imag(), want_a.imag(), 1e-7);
}

TEST(DifferentiatorTest, GapSpansMissedSamples) {
  // q = 2 t sampled at T; one sample missing: the next difference spans 2 T and is still 2.
  const double period = 0.01;
  Differentiator<1> d(0.0, period);  // no filter: the raw difference is the output
  d.Reset(Vec1(0.0));
  Eigen::Matrix<bool, 1, 1> fresh;
  Eigen::Matrix<int, 1, 1> gap;
  fresh(0) = true;
  gap(0) = 1;
  EXPECT_NEAR(d.Step(Vec1(0.02), fresh, gap)(0), 2.0, 1e-12);
  fresh(0) = false;
  EXPECT_NEAR(d.Step(Vec1(123.0), fresh, gap)(0), 2.0, 1e-12);  // held, the value ignored
  fresh(0) = true;
  gap(0) = 2;
  EXPECT_NEAR(d.Step(Vec1(0.06), fresh, gap)(0), 2.0, 1e-12);
}

}  // namespace
}  // namespace exo::controller
