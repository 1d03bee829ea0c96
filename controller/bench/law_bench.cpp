// Cost of one control-law cycle on the 9-joint exoskeleton: Compute() of each method (dynamics
// feed-forward, classification, BAS and FCM Jacobians, ...), inputs cycled through random
// poses and wrenches. Target: bas+fcm under 10 us per cycle, median and 99th
// percentile. Run e.g. `build/controller/bench/exo_law_bench --benchmark_repetitions=20
// --benchmark_report_aggregates_only=true`.
// The BM_Cycle benchmarks time single cycles and report the median and the 99th percentile
// (p99) of those per-cycle times as counters, over 20 000 timed cycles per run.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <string>
#include <vector>

#include "exo/controller/law/law_config.hpp"
#include "exo/controller/law/methods.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/model.hpp"

namespace {

using exo::controller::ControlInput;
using exo::controller::ControlLawConfig;
using exo::controller::ControlTerms;
using exo::controller::Method;
using ExoModel = exo::model::Model<9>;

const ExoModel& Exoskeleton() {
  static const ExoModel model =
      ExoModel::FromUrdf(*exo::model::LoadConfiguredExoskeleton(std::string(EXO_SOURCE_DIR) +
                                                                "/config/exoskeleton.yaml"),
                         "urdf/exoskeleton.urdf");
  return model;
}

const ControlLawConfig& Config() {
  static const ControlLawConfig config = exo::controller::LoadControlLawConfig(
      std::string(EXO_SOURCE_DIR) + "/config/controller_law.yaml");
  return config;
}

/// Random inputs inside the joint limits, with wrenches up to 30 N / 3 N m (both IDM branches
/// and the BAS saturation occur).
std::vector<ControlInput> Inputs(const ExoModel& model) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<ControlInput> inputs(64);
  for (ControlInput& in : inputs) {
    for (int i = 0; i < 9; ++i) {
      in.q(i) =
          model.lower_limit()(i) + unit(rng) * (model.upper_limit()(i) - model.lower_limit()(i));
      in.qd(i) = (2.0 * unit(rng) - 1.0) * 3.0;
      in.qdd(i) = (2.0 * unit(rng) - 1.0) * 20.0;
    }
    for (auto& w : in.wrench) {
      for (int a = 0; a < 6; ++a) w(a) = (2.0 * unit(rng) - 1.0) * (a < 3 ? 30.0 : 3.0);
    }
    in.dt = 0.0125;
  }
  return inputs;
}

void BM_Compute(benchmark::State& state, Method method) {
  const auto law = exo::controller::MakeControlLaw(method, Config(), Exoskeleton());
  const std::vector<ControlInput> inputs = Inputs(Exoskeleton());
  ControlTerms terms;
  std::size_t k = 0;
  for (auto _ : state) {
    law->Compute(inputs[k], terms);
    benchmark::DoNotOptimize(terms.tau_cmd.data());
    benchmark::ClobberMemory();
    k = (k + 1) % inputs.size();
  }
}
BENCHMARK_CAPTURE(BM_Compute, ff, Method::kFeedForward);
BENCHMARK_CAPTURE(BM_Compute, vmc, Method::kVirtualMass);
BENCHMARK_CAPTURE(BM_Compute, bas, Method::kBas);
BENCHMARK_CAPTURE(BM_Compute, fcm, Method::kFcm);
BENCHMARK_CAPTURE(BM_Compute, bas_fcm, Method::kBasFcm);

/// Per-cycle distribution: each Compute() timed on its own (steady_clock, ~20 ns overhead),
/// median and p99 in microseconds as counters.
void BM_CycleDistribution(benchmark::State& state, Method method) {
  const auto law = exo::controller::MakeControlLaw(method, Config(), Exoskeleton());
  const std::vector<ControlInput> inputs = Inputs(Exoskeleton());
  ControlTerms terms;
  constexpr int kCycles = 20000;
  std::vector<double> us(kCycles);
  for (auto _ : state) {
    for (int c = 0; c < kCycles; ++c) {
      const auto t0 = std::chrono::steady_clock::now();
      law->Compute(inputs[static_cast<std::size_t>(c) % inputs.size()], terms);
      benchmark::DoNotOptimize(terms.tau_cmd.data());
      benchmark::ClobberMemory();
      const auto t1 = std::chrono::steady_clock::now();
      us[static_cast<std::size_t>(c)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    }
  }
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[us.size() * 99 / 100];
  state.counters["max_us"] = us.back();
}
BENCHMARK_CAPTURE(BM_CycleDistribution, bas_fcm, Method::kBasFcm)->Iterations(1);
BENCHMARK_CAPTURE(BM_CycleDistribution, vmc, Method::kVirtualMass)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
