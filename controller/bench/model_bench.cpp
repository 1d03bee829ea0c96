// Cost of the controller's per-cycle model evaluation on the 9-joint exoskeleton: M(q), h(q, v),
// g(q) (ComputeDynamics) plus the six frame Jacobians the control law uses (the paper's BAS
// Jacobians J_SC2^UA, J_EL1^FA, J_WR1^HA and the FCM Jacobians from the base to UA, FA, HA).
// Target: median under 5 us on the project machine.

#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "exo/model/dynamics.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/model/model.hpp"

namespace {

using exo::model::Data;
using exo::model::Model;
using exo::model::ReferenceFrame;
using ExoModel = Model<9>;

const ExoModel& Exoskeleton() {
  static const ExoModel model =
      ExoModel::FromUrdf(*exo::model::LoadConfiguredExoskeleton(std::string(EXO_SOURCE_DIR) +
                                                                "/config/exoskeleton.yaml"),
                         "urdf/exoskeleton.urdf");
  return model;
}

/// A fixed set of random states, cycled through so the branch predictor sees varied input.
struct States {
  static constexpr int kCount = 64;
  ExoModel::JointVector q[kCount];
  ExoModel::JointVector v[kCount];
  explicit States(const ExoModel& model) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int k = 0; k < kCount; ++k) {
      for (int i = 0; i < 9; ++i) {
        q[k](i) =
            model.lower_limit()(i) + unit(rng) * (model.upper_limit()(i) - model.lower_limit()(i));
        v[k](i) = (2.0 * unit(rng) - 1.0) * 9.3;
      }
    }
  }
};

void BM_DynamicsAndJacobians(benchmark::State& state) {
  const ExoModel& model = Exoskeleton();
  Data<9> data;
  const States states(model);
  const int ua = model.FrameIndex("ft_ua");
  const int fa = model.FrameIndex("ft_fa");
  const int ha = model.FrameIndex("ft_ha");
  const auto bas_ua = model.Range("SC2", "SH2");
  const auto bas_fa = model.Range("EL1", "EL2");
  const auto bas_ha = model.Range("WR1", "WR3");
  const auto base_ua = model.Range("SC1", "SH2");
  const auto base_fa = model.Range("SC1", "EL2");
  const auto base_ha = model.Range("SC1", "WR3");
  Eigen::Matrix<double, 6, 3> j_bas_ua, j_bas_ha;
  Eigen::Matrix<double, 6, 2> j_bas_fa;
  Eigen::Matrix<double, 6, 4> j_base_ua;
  Eigen::Matrix<double, 6, 6> j_base_fa;
  Eigen::Matrix<double, 6, 9> j_base_ha;
  int k = 0;
  while (state.KeepRunning()) {
    exo::model::ComputeDynamics(model, data, states.q[k], states.v[k]);
    auto s1 = FrameJacobian(model, data, ua, bas_ua, ReferenceFrame::kLocal, j_bas_ua);
    auto s2 = FrameJacobian(model, data, fa, bas_fa, ReferenceFrame::kLocal, j_bas_fa);
    auto s3 = FrameJacobian(model, data, ha, bas_ha, ReferenceFrame::kLocal, j_bas_ha);
    auto s4 = FrameJacobian(model, data, ua, base_ua, ReferenceFrame::kLocal, j_base_ua);
    auto s5 = FrameJacobian(model, data, fa, base_fa, ReferenceFrame::kLocal, j_base_fa);
    auto s6 = FrameJacobian(model, data, ha, base_ha, ReferenceFrame::kLocal, j_base_ha);
    benchmark::DoNotOptimize(s1);
    benchmark::DoNotOptimize(s2);
    benchmark::DoNotOptimize(s3);
    benchmark::DoNotOptimize(s4);
    benchmark::DoNotOptimize(s5);
    benchmark::DoNotOptimize(s6);
    benchmark::DoNotOptimize(data.mass_matrix.data());
    benchmark::DoNotOptimize(data.coriolis.data());
    benchmark::DoNotOptimize(data.gravity.data());
    benchmark::DoNotOptimize(j_bas_ua.data());
    benchmark::DoNotOptimize(j_bas_fa.data());
    benchmark::DoNotOptimize(j_bas_ha.data());
    benchmark::DoNotOptimize(j_base_ua.data());
    benchmark::DoNotOptimize(j_base_fa.data());
    benchmark::DoNotOptimize(j_base_ha.data());
    benchmark::ClobberMemory();
    k = (k + 1) % States::kCount;
  }
}
BENCHMARK(BM_DynamicsAndJacobians);

void BM_ComputeDynamics(benchmark::State& state) {
  const ExoModel& model = Exoskeleton();
  Data<9> data;
  const States states(model);
  int k = 0;
  while (state.KeepRunning()) {
    exo::model::ComputeDynamics(model, data, states.q[k], states.v[k]);
    benchmark::DoNotOptimize(data.mass_matrix.data());
    benchmark::ClobberMemory();
    k = (k + 1) % States::kCount;
  }
}
BENCHMARK(BM_ComputeDynamics);

void BM_Rnea(benchmark::State& state) {
  const ExoModel& model = Exoskeleton();
  Data<9> data;
  const States states(model);
  int k = 0;
  while (state.KeepRunning()) {
    const auto& tau =
        exo::model::Rnea(model, data, states.q[k], states.v[k], states.v[(k + 1) % States::kCount]);
    benchmark::DoNotOptimize(tau.data());
    benchmark::ClobberMemory();
    k = (k + 1) % States::kCount;
  }
}
BENCHMARK(BM_Rnea);

}  // namespace

BENCHMARK_MAIN();
