// Trials (exo-sim --trial-seed, --unstrapped) and the ground truth's hand and activation
// columns: the trial's draw is reproducible and has the configured distributions, it reaches
// the straps, the person's motor noise and the truth's header; unstrapped, the straps carry no
// load while the arm moves; hand_p_* is the hand point (against Bullet's own hand frame and the
// hand task's reference), act_* the flexion torques' share.
#include "exo/sim/devices/trial.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "exo/hil/virtual_bus.hpp"
#include "exo/sim/devices/sim_session.hpp"

namespace exo::sim::devices {
namespace {

using hil::CanFrame;
using ::testing::HasSubstr;

std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("exo_trial_" + std::to_string(::getpid()) + "_" + name);
}

SimConfig DefaultConfig() { return LoadSimConfig(SourcePath("config/sim.yaml")); }

// ---- the draw -------------------------------------------------------------------------------

TEST(TrialTest, RandomMappingIsOursOnTheStandardGenerator) {
  // The C++ standard fixes mt19937_64's sequence: default seed 5489, the 10000th output is
  // 9981545732273789042 ([rand.predef]). Uniform() keeps its top 53 bits.
  TrialRandom r(5489);
  for (int i = 0; i < 9999; ++i) (void)r.Uniform();
  EXPECT_EQ(r.Uniform(), static_cast<double>(9981545732273789042ULL >> 11) * 0x1.0p-53);
  TrialRandom u(1);
  for (int i = 0; i < 1000; ++i) {
    const double x = u.Uniform(0.7, 1.3);
    ASSERT_GE(x, 0.7);
    ASSERT_LE(x, 1.3);
  }
}

TEST(TrialTest, SameSeedGivesTheSameDrawAndAnotherSeedAnother) {
  const TrialConfig c;
  const TrialDraw a = DrawTrial(c, 42);
  const TrialDraw b = DrawTrial(c, 42);
  const TrialDraw other = DrawTrial(c, 43);
  EXPECT_EQ(a.seed, 42U);
  int differ = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a.cuffs[i].name, std::string(i == 0 ? "UA" : i == 1 ? "FA" : "HA"));
    EXPECT_EQ(a.cuffs[i].offset_mm, b.cuffs[i].offset_mm);
    EXPECT_EQ(a.cuffs[i].offset_deg, b.cuffs[i].offset_deg);
    EXPECT_EQ(a.cuffs[i].tightness, b.cuffs[i].tightness);
    for (std::size_t k = 0; k < 3; ++k) {
      differ += a.cuffs[i].offset_mm[k] != other.cuffs[i].offset_mm[k];
      differ += a.cuffs[i].offset_deg[k] != other.cuffs[i].offset_deg[k];
    }
    differ += a.cuffs[i].tightness != other.cuffs[i].tightness;
  }
  EXPECT_EQ(differ, 21);  // every drawn value of the other seed differs
  EXPECT_EQ(a.motor_noise.omega, b.motor_noise.omega);
  EXPECT_EQ(a.motor_noise.phase, b.motor_noise.phase);
  EXPECT_NE(a.motor_noise.omega, other.motor_noise.omega);
  // The SDs scale the same standard draws: the stream does not depend on them.
  TrialConfig twice;
  for (double& s : twice.offset_mm_std) s *= 2.0;
  const TrialDraw scaled = DrawTrial(twice, 42);
  EXPECT_EQ(scaled.cuffs[1].offset_mm[2], 2.0 * a.cuffs[1].offset_mm[2]);
  EXPECT_EQ(scaled.cuffs[1].offset_deg[2], a.cuffs[1].offset_deg[2]);
  EXPECT_EQ(scaled.motor_noise.phase, a.motor_noise.phase);
}

TEST(TrialTest, OffsetsAreTruncatedAtTwoSdAndTightnessIsUniformInItsRange) {
  const TrialConfig c;  // 5 mm, 3 deg, 0.7 .. 1.3
  constexpr int kTrials = 2000;
  double sum = 0.0;
  double sum_sq = 0.0;
  double largest = 0.0;
  double t_min = 10.0;
  double t_max = 0.0;
  double t_sum = 0.0;
  int n = 0;
  for (int seed = 0; seed < kTrials; ++seed) {
    const TrialDraw d = DrawTrial(c, static_cast<std::uint64_t>(seed));
    for (const CuffDonning& cuff : d.cuffs) {
      for (std::size_t a = 0; a < 3; ++a) {
        ASSERT_LE(std::abs(cuff.offset_mm[a]), 2.0 * 5.0) << "seed " << seed;
        ASSERT_LE(std::abs(cuff.offset_deg[a]), 2.0 * 3.0) << "seed " << seed;
        const double z = cuff.offset_mm[a] / 5.0;
        sum += z;
        sum_sq += z * z;
        largest = std::max(largest, std::abs(z));
        ++n;
      }
      ASSERT_GE(cuff.tightness, 0.7);
      ASSERT_LE(cuff.tightness, 1.3);
      t_min = std::min(t_min, cuff.tightness);
      t_max = std::max(t_max, cuff.tightness);
      t_sum += cuff.tightness;
    }
  }
  // The standard normal truncated at +-2 has mean 0 and variance
  // 1 - 2 x 2 phi(2) / (2 Phi(2) - 1) = 1 - 4 x 0.053991 / 0.954500 = 0.77374 (SD 0.87962).
  // n = 18000 values: the mean's standard error is 0.0066, the variance's about 0.0068 (from
  // the truncated normal's fourth moment); 4 standard errors each.
  const double mean = sum / n;
  const double var = sum_sq / n - mean * mean;
  std::printf(
      "[ figures ] %d truncated normal draws: mean %.4f, variance %.4f, largest |z| %.4f; "
      "tightness %.4f .. %.4f, mean %.4f\n",
      n, mean, var, largest, t_min, t_max, t_sum / (3 * kTrials));
  EXPECT_NEAR(mean, 0.0, 0.027);
  EXPECT_NEAR(var, 0.77374, 0.027);
  EXPECT_GT(largest, 1.99);  // truncated at 2, not before
  // Uniform on [0.7, 1.3]: mean 1, 6000 values, standard error 0.6 / sqrt(12 x 6000) = 0.0022.
  EXPECT_NEAR(t_sum / (3 * kTrials), 1.0, 0.009);
  EXPECT_LT(t_min, 0.701);
  EXPECT_GT(t_max, 1.299);
}

TEST(TrialTest, DrawnMotorNoiseHasUnitRmsAndItsFrequenciesInTheBand) {
  const TrialConfig c;  // 8 sines, 0.5 .. 5 Hz
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double mean_square_sum = 0.0;
  int shapes = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const TrialDraw d = DrawTrial(c, seed);
    const human::MotorNoiseParams& n = d.motor_noise;
    ASSERT_EQ(n.num_sines, 8);
    EXPECT_EQ(n.base_nm, 0.05);
    EXPECT_EQ(n.signal_fraction, 0.05);
    for (int j = 0; j < 9; ++j) {
      for (int k = 0; k < 8; ++k) {
        const double f = n.omega[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)] / kTwoPi;
        ASSERT_GE(f, 0.5 - 1e-12);
        ASSERT_LE(f, 5.0 + 1e-12);
        const double phase = n.phase[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)];
        ASSERT_GE(phase, 0.0);
        ASSERT_LT(phase, kTwoPi);
      }
      // Mean square over 200 s sampled at 100 Hz (20 x the band's top).
      double sq = 0.0;
      constexpr int kSamples = 20000;
      for (int i = 0; i < kSamples; ++i) {
        const double v = n.Shape(j, 0.01 * i);
        sq += v * v;
      }
      mean_square_sum += sq / kSamples;
      ++shapes;
    }
  }
  std::printf("[ figures ] mean square of 180 drawn noise shapes over 200 s: %.4f\n",
              mean_square_sum / shapes);
  // Each shape's mean square is 1 + its cross terms, which average out only as slowly as the
  // beat of its closest pair of frequencies (random: some beat for longer than 200 s); over
  // 180 shapes their mean has gone to within about 1 % (measured 1.0015); 3 % bound.
  EXPECT_NEAR(mean_square_sum / shapes, 1.0, 0.03);
}

// ---- configuration --------------------------------------------------------------------------

TEST(SimConfigTest, TrialKeysParseAndBadValuesNameFileLineAndKey) {
  const SimConfig defaults = DefaultConfig();  // config/sim.yaml carries the documented defaults
  EXPECT_EQ(defaults.trial.offset_mm_std, (std::array<double, 3>{5, 5, 5}));
  EXPECT_EQ(defaults.trial.offset_deg_std, (std::array<double, 3>{3, 3, 3}));
  EXPECT_EQ(defaults.trial.tightness, (std::array<double, 2>{0.7, 1.3}));
  EXPECT_EQ(defaults.trial.noise_base_nm, 0.05);
  EXPECT_EQ(defaults.trial.noise_signal_fraction, 0.05);
  EXPECT_EQ(defaults.trial.noise_band_hz, (std::array<double, 2>{0.5, 5.0}));
  EXPECT_EQ(defaults.trial.noise_sines, 8);
  const SimConfig parsed = ParseSimConfig(
      "trial:\n  donning: {offset_mm_std: [1, 2, 3], tightness: [0.9, 0.9]}\n"
      "  motor_noise: {base_nm: 0.1, sines: 3}\n",
      "t.yaml", ".");
  EXPECT_EQ(parsed.trial.offset_mm_std, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(parsed.trial.offset_deg_std, (std::array<double, 3>{3, 3, 3}));
  EXPECT_EQ(parsed.trial.tightness, (std::array<double, 2>{0.9, 0.9}));
  EXPECT_EQ(parsed.trial.noise_base_nm, 0.1);
  EXPECT_EQ(parsed.trial.noise_sines, 3);
  const auto error = [](const std::string& text) {
    try {
      ParseSimConfig(text, "test.yaml", ".");
    } catch (const SimConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("trial:\n  donning:\n    offset_mm_std: [5, 5]\n"),
              HasSubstr("test.yaml:3: trial.donning.offset_mm_std: expected a list of 3 numbers"));
  EXPECT_THAT(error("trial:\n  donning:\n    offset_deg_std: [3, 3, 30]\n"),
              HasSubstr("test.yaml:3: trial.donning.offset_deg_std[2]: expected a number in"));
  EXPECT_THAT(error("trial:\n  donning:\n    tightness: [1.3, 0.7]\n"),
              HasSubstr("test.yaml:3: trial.donning.tightness: expected lo <= hi, got [1.3, 0.7]"));
  EXPECT_THAT(error("trial:\n  donning:\n    tightness: [0, 1]\n"),
              HasSubstr("test.yaml:3: trial.donning.tightness[0]: expected a number in"));
  EXPECT_THAT(error("trial:\n  motor_noise:\n    band_hz: [0.5, 500]\n"),
              HasSubstr("test.yaml:3: trial.motor_noise.band_hz[1]: expected a number in"));
  EXPECT_THAT(error("trial:\n  motor_noise:\n    sines: 40\n"),
              HasSubstr("test.yaml:3: trial.motor_noise.sines: expected an integer in [1, 16]"));
  EXPECT_THAT(error("trial:\n  motor_noise:\n    signal_fraction: -1\n"),
              HasSubstr("test.yaml:3: trial.motor_noise.signal_fraction: expected a number in"));
  EXPECT_THAT(error("trial:\n  donning:\n    offset: [1, 2, 3]\n"),
              HasSubstr("test.yaml:3: trial.donning.offset: unknown key (expected one of:"));
  EXPECT_THAT(error("trial:\n  seed: 3\n"),
              HasSubstr("test.yaml:2: trial.seed: unknown key (expected one of: donning"));
}

// ---- the session ----------------------------------------------------------------------------

/// One session on its own VirtualBus, clocked by bare SYNCs every 12.5 ms (drives not started:
/// the exoskeleton is unpowered).
class Bench {
 public:
  explicit Bench(const SessionOptions& options, const SimConfig& config = DefaultConfig())
      : vbus_("vcan0"), master_(vbus_.Open()) {
    session_ = std::make_unique<SimSession>(config, options,
                                            [&](const hil::BusEntry&) { return vbus_.Open(); });
    session_->bus().Start(now_);
  }
  void Cycle() {
    now_ += 12'500'000;
    master_->Send(CanFrame::Classic(0x80, {}));
    session_->bus().Service(now_);
    hil::ReceivedFrame rf;
    while (master_->Receive(rf)) ++frames_;
  }
  SimSession& session() { return *session_; }
  [[nodiscard]] std::uint64_t frames() const { return frames_; }

 private:
  hil::VirtualBus vbus_;
  std::unique_ptr<hil::CanChannel> master_;
  std::unique_ptr<SimSession> session_;
  std::int64_t now_ = 0;
  std::uint64_t frames_ = 0;
};

/// The ground truth: the '#' lines, the column names and the rows ("nan" read as NaN).
struct Truth {
  std::vector<std::string> comments;
  std::map<std::string, std::size_t> column;
  std::vector<std::vector<double>> rows;
  [[nodiscard]] double At(std::size_t row, const std::string& name) const {
    return rows.at(row).at(column.at(name));
  }
};

Truth ReadTruth(const std::filesystem::path& path) {
  Truth t;
  std::ifstream in(path);
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.rfind("# ", 0) == 0) {
      t.comments.push_back(line.substr(2));
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
    if (!header) {
      for (std::size_t i = 0; i < fields.size(); ++i) t.column[fields[i]] = i;
      header = true;
      continue;
    }
    std::vector<double> row;
    for (const std::string& f : fields) row.push_back(std::strtod(f.c_str(), nullptr));
    t.rows.push_back(row);
  }
  return t;
}

TEST(SimSessionTest, TrialSeedDonsTheStrapsDrawsTheNoiseAndWritesTheHeader) {
  const std::filesystem::path truth = TempPath("trial_truth.csv");
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  so.trial_seed = 42;
  so.truth_path = truth;
  Bench bench(so);
  SimSession& s = bench.session();
  ASSERT_TRUE(s.trial().has_value());
  const TrialDraw expected = DrawTrial(s.config().trial, 42);
  const SimWorld& w = s.world();
  ASSERT_EQ(w.num_straps(), 3);
  for (int i = 0; i < 3; ++i) {
    const StrapParams& p = w.strap(i).params();
    const StrapParams nominal = DefaultStrapParams(p.name);  // the scenario has no straps
    const CuffDonning& d = expected.cuffs[static_cast<std::size_t>(i)];
    ASSERT_EQ(d.name, p.name);
    for (int a = 0; a < 3; ++a) {
      const auto k = static_cast<std::size_t>(a);
      // The same operations as SceneFor on the same numbers: exact.
      EXPECT_EQ(p.offset_position[a], nominal.offset_position[a] + d.offset_mm[k] * 1e-3);
      EXPECT_EQ(p.offset_rotation[a],
                nominal.offset_rotation[a] + d.offset_deg[k] * (std::numbers::pi / 180.0));
      EXPECT_EQ(p.stiffness_linear[a], nominal.stiffness_linear[a] * d.tightness);
      EXPECT_EQ(p.stiffness_angular[a], nominal.stiffness_angular[a] * d.tightness);
      EXPECT_EQ(p.damping_linear[a], nominal.damping_linear[a] * d.tightness);
      EXPECT_EQ(p.damping_angular[a], nominal.damping_angular[a] * d.tightness);
    }
    EXPECT_GT(p.offset_position.length(), 0.0);
  }
  const human::MotorNoiseParams& noise = s.human()->motor().parameters().noise;
  EXPECT_TRUE(noise.enabled());
  EXPECT_EQ(noise.omega, expected.motor_noise.omega);
  for (int k = 0; k < 40; ++k) bench.Cycle();
  EXPECT_GT(s.human()->motor().noise().cwiseAbs().maxCoeff(), 0.0);
  s.Flush();
  const Truth t = ReadTruth(truth);
  EXPECT_THAT(t.comments, ::testing::Contains("trial_seed 42"));
  EXPECT_THAT(t.comments, ::testing::Contains("trial " + DescribeCuff(expected.cuffs[0])));
  EXPECT_THAT(t.comments, ::testing::Contains("trial " + DescribeCuff(expected.cuffs[2])));
  EXPECT_THAT(t.comments, ::testing::Contains(
                              "trial motor_noise base_nm 0.05 signal_fraction 0.05 band_hz 0.5 5 "
                              "sines 8"));
  EXPECT_THAT(DescribeCuff(expected.cuffs[1]),
              ::testing::MatchesRegex("FA offset_mm [-0-9.e]+ [-0-9.e]+ [-0-9.e]+ offset_deg "
                                      "[-0-9.e]+ [-0-9.e]+ [-0-9.e]+ tightness [0-9.]+"));
  EXPECT_EQ(t.rows.size(), 40U);
  std::filesystem::remove(truth);
}

TEST(SimSessionTest, WithoutATrialSeedTheDonningIsNominalAndThereIsNoNoise) {
  const std::filesystem::path truth = TempPath("nominal_truth.csv");
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  so.truth_path = truth;
  Bench bench(so);
  SimSession& s = bench.session();
  EXPECT_FALSE(s.trial().has_value());
  for (int i = 0; i < 3; ++i) {
    const StrapParams& p = s.world().strap(i).params();
    const StrapParams nominal = DefaultStrapParams(p.name);
    EXPECT_EQ(p.offset_position, nominal.offset_position);
    EXPECT_EQ(p.stiffness_linear, nominal.stiffness_linear);
    EXPECT_EQ(p.damping_angular, nominal.damping_angular);
  }
  EXPECT_FALSE(s.human()->motor().parameters().noise.enabled());
  for (int k = 0; k < 120; ++k) {  // into the lead-in: the person moves
    bench.Cycle();
    ASSERT_TRUE(s.human()->motor().noise().isZero()) << "cycle " << k;
  }
  s.Flush();
  const Truth t = ReadTruth(truth);
  for (const std::string& c : t.comments) {
    EXPECT_EQ(c.find("trial"), std::string::npos) << c;
    EXPECT_NE(c, "unstrapped");
  }
  std::filesystem::remove(truth);
}

TEST(SimSessionTest, UnstrappedTheStrapsCarryNoLoadWhileTheArmMoves) {
  const std::filesystem::path truth = TempPath("unstrapped_truth.csv");
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  so.unstrapped = true;
  so.trial_seed = 7;  // offsets and tightness drawn too: zero gains still carry nothing
  so.truth_path = truth;
  Bench bench(so);
  SimSession& s = bench.session();
  const SimWorld& w = s.world();
  const int elbow = s.human()->model().JointIndex("elbow_flexion");
  human::Vector9 q;
  human::Vector9 qd;
  double elbow_min = 10.0;
  double elbow_max = -10.0;
  double worst_exo_el2 = 0.0;
  double largest_displacement = 0.0;
  // Hold, lead-in and the first 1.5 s of the task (3 s).
  for (int k = 0; k < 240; ++k) {
    bench.Cycle();
    for (int i = 0; i < w.num_straps(); ++i) {
      const StrapState& st = w.strap(i).state();
      for (int a = 0; a < 3; ++a) {
        ASSERT_EQ(st.force[a], 0.0) << "strap " << i << " cycle " << k;
        ASSERT_EQ(st.torque[a], 0.0) << "strap " << i << " cycle " << k;
      }
      largest_displacement = std::max(largest_displacement, st.displacement.length());
    }
    for (std::size_t i = 0; i < s.bus().num_sensors(); ++i) {
      for (const double v : s.bus().sensor(i).true_wrench()) ASSERT_EQ(v, 0.0);
    }
    s.human()->ReadArm(w, q, qd);
    elbow_min = std::min(elbow_min, q(elbow));
    elbow_max = std::max(elbow_max, q(elbow));
    worst_exo_el2 = std::max(worst_exo_el2, std::abs(w.drive(5).position_rad()));
  }
  std::printf(
      "[ figures ] unstrapped: elbow %.3f .. %.3f rad, exoskeleton EL2 within %.4f rad, "
      "largest strap displacement %.3f m\n",
      elbow_min, elbow_max, worst_exo_el2, largest_displacement);
  // The arm does the task (measured: the elbow 0 -> 2.05 rad, the lead-in and the first
  // flexion) while the unloaded exoskeleton does not follow it: its elbow only sags under its
  // own weight and friction (measured 0.12 rad; strapped, the person drags it along:
  // PersonDragsTheUnpoweredExoskeletonThroughTheTask). The
  // cuffs and the segments part (measured 0.69 m at the hand).
  EXPECT_GT(elbow_max - elbow_min, 1.5);
  EXPECT_LT(worst_exo_el2, 0.25);
  EXPECT_GT(largest_displacement, 0.1);
  // The devices are on the bus as always: the nine drives' boot-ups came.
  EXPECT_GE(bench.frames(), 9U);
  s.Flush();
  const Truth t = ReadTruth(truth);
  EXPECT_THAT(t.comments, ::testing::Contains("unstrapped"));
  EXPECT_THAT(t.comments, ::testing::Contains("trial_seed 7"));
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    ASSERT_EQ(t.At(r, "strap_UA_fx"), 0.0);
    ASSERT_EQ(t.At(r, "ft_HA_tz"), 0.0);
  }
  std::filesystem::remove(truth);
}

// The configuration's donning extremes (offset SDs 25 mm and 15 deg, so up to 50 mm and 30 deg
// per axis; tightness 0.1 and 3) with the default motor noise through a whole fast task with
// the unpowered exoskeleton: the explicit strap springs stay stable (at 3 x the default
// stiffness, 36 N m/rad on the exoskeleton's lightest links, about 3e-4 kg m^2, the period is
// still about 19 sub-steps) and the scene finite.
// Measured (seed 3): largest strap force 43 N at tightness 0.1, 342 N at 3 (the offsets preload
// the straps); fastest arm joint 5.3 rad/s, and 16.5 rad/s at 3: the preloaded hand strap
// snaps the wrist in the first cycle.
TEST(TrialTest, ExtremeDonningsKeepTheSceneFinite) {
  for (const double tightness : {0.1, 3.0}) {
    SimConfig config = DefaultConfig();
    config.trial.offset_mm_std = {25, 25, 25};
    config.trial.offset_deg_std = {15, 15, 15};
    config.trial.tightness = {tightness, tightness};
    // Strapped in from t = 0, the preload of the extreme donning from the first cycle (with the
    // donning phase and no drive holding the exoskeleton, tightness 3 diverged: docs/simulator.md
    // "Donning", an open point).
    config.strap_engagement = StrapEngagement{};
    SessionOptions so;
    so.scenario = "shoulder_abduction@3.5";
    so.trial_seed = 3;
    Bench bench(so, config);
    SimSession& s = bench.session();
    const double end_s = 1.5 + s.human()->task().duration();
    double worst = 0.0;
    double fastest = 0.0;
    human::Vector9 q;
    human::Vector9 qd;
    while (s.world().time_s() < end_s) {
      bench.Cycle();
      for (int i = 0; i < 3; ++i) {
        const double f = s.world().strap(i).state().force.length();
        ASSERT_TRUE(std::isfinite(f))
            << "tightness " << tightness << " at " << s.world().time_s() << " s";
        worst = std::max(worst, f);
      }
      s.human()->ReadArm(s.world(), q, qd);
      ASSERT_TRUE(q.allFinite() && qd.allFinite());
      fastest = std::max(fastest, qd.cwiseAbs().maxCoeff());
    }
    std::printf(
        "[ figures ] extreme donning, tightness %.1f: largest strap force %.0f N, "
        "fastest arm joint %.1f rad/s\n",
        tightness, worst, fastest);
    EXPECT_LT(worst, 1000.0);
    EXPECT_LT(fastest, 35.0);
  }
}

// ---- ground-truth columns -------------------------------------------------------------------

TEST(GroundTruthTest, HandPointIsBulletsHandFrameAndTracksTheHandReference) {
  const std::filesystem::path truth = TempPath("hand_truth.csv");
  SessionOptions so;
  so.scenario = "trace_circle";
  so.unstrapped = true;  // the person alone: tracking as in HumanTrackingTest
  so.truth_path = truth;
  Bench bench(so);
  SimSession& s = bench.session();
  const SimWorld& w = s.world();
  const int hand_link = w.arm().LinkIndex("hand_end");
  // Bullet's hand frame after each cycle = the state the next row records.
  std::vector<btVector3> bullet_hand;
  for (int k = 0; k < 400; ++k) {  // hold, lead-in and 3.5 s of the trace
    bench.Cycle();
    bullet_hand.push_back(w.arm_kinematics().UrdfFrame(hand_link).getOrigin());
  }
  s.Flush();
  const Truth t = ReadTruth(truth);
  ASSERT_EQ(t.rows.size(), 400U);
  double worst_bullet = 0.0;
  double worst_ref = 0.0;
  int compared_ref = 0;
  for (std::size_t r = 1; r < t.rows.size(); ++r) {
    for (int a = 0; a < 3; ++a) {
      const std::string axis(1, static_cast<char>('x' + a));
      const double p = t.At(r, "hand_p_" + axis);
      worst_bullet = std::max(worst_bullet, std::abs(p - bullet_hand[r - 1][a]));
      const double ref = t.At(r, "ref_p_" + axis);
      if (!std::isnan(ref)) worst_ref = std::max(worst_ref, std::abs(p - ref));
    }
    if (!std::isnan(t.At(r, "ref_p_x"))) ++compared_ref;
  }
  std::printf(
      "[ figures ] hand_p against Bullet's hand frame %.2e m, against ref_p %.3f mm "
      "(%d rows in the task)\n",
      worst_bullet, worst_ref * 1e3, compared_ref);
  // Two forward kinematics of the same arm (exo::model's from the URDF, Bullet's of the
  // merged rigid bodies), equal to round-off; what remains is the file's 9 significant digits
  // (positions below 1 m: at most 5e-10 m, measured 5.0e-10). Any frame or joint error would be
  // millimetres.
  EXPECT_LT(worst_bullet, 1e-9);
  // The person tracks the hand path to 0.11 mm unloaded (docs/scenarios.md); HumanTrackingTest's
  // 1.2 mm bound.
  EXPECT_GT(compared_ref, 200);
  EXPECT_LT(worst_ref, 1.2e-3);
  std::filesystem::remove(truth);
}

TEST(GroundTruthTest, ActivationColumnsAreTheFlexionTorquesShareOfTheSubjectsStrength) {
  const std::filesystem::path truth = TempPath("act_truth.csv");
  SessionOptions so;
  so.scenario = "arm_lift@1.5";  // shoulder and elbow flexion together
  so.truth_path = truth;
  Bench bench(so);
  for (int k = 0; k < 400; ++k) bench.Cycle();
  bench.session().Flush();
  const Truth t = ReadTruth(truth);
  // The new columns come last, after effort_sq.
  const std::size_t effort = t.column.at("effort_sq");
  EXPECT_EQ(t.column.at("hand_p_x"), effort + 1);
  EXPECT_EQ(t.column.at("act_ad"), effort + 5);
  EXPECT_EQ(t.column.size(), effort + 6);
  double bb_max = 0.0;
  double ad_max = 0.0;
  int extension_rows = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    // Subject 1: 70 N m maximum flexion torque at both joints (config/subjects.yaml).
    const double elbow = t.At(r, "arm_tau_elbow_flexion");
    const double shoulder = t.At(r, "arm_tau_shoulder_flexion");
    const double bb = std::clamp(std::max(0.0, elbow) / 70.0, 0.0, 1.0) * 100.0;
    const double ad = std::clamp(std::max(0.0, shoulder) / 70.0, 0.0, 1.0) * 100.0;
    // The file's 9 significant digits: 1e-7 relative, 1e-6 % absolute.
    ASSERT_NEAR(t.At(r, "act_bb"), bb, 1e-6) << "row " << r;
    ASSERT_NEAR(t.At(r, "act_ad"), ad, 1e-6) << "row " << r;
    bb_max = std::max(bb_max, bb);
    ad_max = std::max(ad_max, ad);
    extension_rows += elbow < 0.0 || shoulder < 0.0;
  }
  std::printf(
      "[ figures ] arm_lift@1.5: act_bb up to %.1f %%, act_ad up to %.1f %% MVC; %d rows "
      "with an extension torque (0 %% there)\n",
      bb_max, ad_max, extension_rows);
  // Lifting the arm against gravity: a few to some tens of % MVC.
  EXPECT_GT(ad_max, 5.0);
  EXPECT_GT(bb_max, 1.0);
  EXPECT_LT(ad_max, 60.0);
  EXPECT_GT(extension_rows, 0);  // the extension branch (0 %) was met too
  std::filesystem::remove(truth);
}

}  // namespace
}  // namespace exo::sim::devices
