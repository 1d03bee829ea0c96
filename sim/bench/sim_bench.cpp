// exo_sim_bench: cost of one 1 ms physics step of the full scene against a bare Bullet step of
// the same two bodies, measured in the same run. Prints the medians (wall clock and CPU time),
// their ratio and the real-time factor of the full scene at 1 kHz physics.
//
//   exo_sim_bench --benchmark_repetitions=15 --benchmark_report_aggregates_only=true
//
// What each benchmark contains:
// - BM_FullSceneStep: SimWorld::Step(1) of the full scene (the exoskeleton and subject 1's arm
//   as SimWorld builds them, fixed links merged; three straps; nine drives with friction;
//   hard stops on all 18 joints, solved with the friction by the bodies' JointConstraintSolvers;
//   a PD human torque source tracking a moving target) plus the three F/T sensor models
//   sampling their strap wrench: everything exo-sim does per sub-step. Counters (averages per
//   step over 2000 further, untimed steps): drives whose dry friction is a constraint (near
//   rest), joints of the exoskeleton and of the arm at a hard stop, solver rows and sweeps.
// - BM_BareBulletStep: the reference. The same two bodies (UrdfMultiBody with the same
//   options, so the same links, masses and inertias) in Bullet's stock btMultiBodyDynamicsWorld
//   with its default solver settings, stepSimulation(1 ms, 0, 1 ms), gravity only: no straps,
//   drives, limits, sensors, human torques or kinematics refresh. The bodies swing freely and
//   are put back at their start pose every 500 steps (BareSwing).
// - BM_LeanBareStep: the same two bodies in exo::sim::CollisionFreeMultiBodyWorld (the world
//   SimWorld uses), gravity only, plus the forward-kinematics refresh SimWorld does after each
//   step: what the full scene costs without its models, so full / lean is the models' own
//   overhead.
// - BM_BulletArticulatedBodyPass: Bullet's articulated-body pass (gravity, accelerations,
//   velocity update) of the same two bodies alone: the floor under any step of them in Bullet.
// - BM_HostClock: the host's effective clock, a chain of kHostClockAdds dependent integer adds
//   (one per cycle on any superscalar core: each needs the previous one's result). A shared
//   host's speed changes by several times between hours; dividing a step's time by this
//   chain's, measured in the same interleaved run, gives the step in cycles, a figure that can
//   be compared between runs and hosts (with the callgrind instruction counts of
//   scripts/bench-sim-step --instructions, the instructions per cycle).

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/human_arm.hpp"
#include "exo/model/urdf_loader.hpp"
#include "exo/sim/ft_sensor_model.hpp"
#include "exo/sim/sim_world.hpp"

namespace {

using exo::sim::SimWorld;

std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

std::shared_ptr<urdf::ModelInterface> Exo() {
  return exo::model::LoadConfiguredExoskeleton(SourcePath("config/exoskeleton.yaml"));
}

std::shared_ptr<urdf::ModelInterface> Arm() {
  const auto file = exo::model::LoadSubjects(SourcePath("config/subjects.yaml"));
  return exo::model::LoadUrdfString(
      exo::model::GenerateArmUrdf(exo::model::FindSubject(file, 1), file.settings), "arm 1");
}

/// PD on every arm joint towards a slow elbow and shoulder flexion swing (a stand-in for the
/// human motor model, about its cost: a few multiply-adds per joint).
class PdArm : public exo::sim::ArmTorqueSource {
 public:
  void ComputeArmTorques(const SimWorld& world, double time_s, double /*dt_s*/,
                         std::span<double> tau_nm) noexcept override {
    const exo::sim::UrdfMultiBody& arm = world.arm();
    const btMultiBody& mb = arm.multibody();
    const double s = std::sin(2.0 * time_s);
    for (int j = 0; j < arm.num_joints(); ++j) {
      double target = 0.0;
      if (j == 2) target = 0.4 + 0.3 * s;  // shoulder flexion
      if (j == 5) target = 0.8 + 0.5 * s;  // elbow flexion
      const int link = arm.joint_link(j);
      tau_nm[static_cast<std::size_t>(j)] =
          60.0 * (target - mb.getJointPos(link)) - 2.0 * mb.getJointVel(link);
    }
  }
};

/// The bodies as SimWorld builds them.
exo::sim::MultiBodyOptions SimOptions() {
  exo::sim::MultiBodyOptions options;
  options.merge_fixed_links = true;
  return options;
}

/// Joints of `body` at or past a URDF limit.
int JointsAtStop(const exo::sim::UrdfMultiBody& body, const urdf::ModelInterface& urdf) {
  int n = 0;
  for (int j = 0; j < body.num_joints(); ++j) {
    const auto& limits = urdf.getJoint(body.joint_name(j))->limits;
    const double q = body.multibody().getJointPos(body.joint_link(j));
    if (limits && (q <= limits->lower || q >= limits->upper)) ++n;
  }
  return n;
}

struct FullScene {
  FullScene() : exo_urdf(Exo()), arm_urdf(Arm()), world(*exo_urdf, arm_urdf.get()) {
    world.SetArmTorqueSource(&pd);
    for (const char* name : {"ft_ua", "ft_fa", "ft_ha"}) {
      sensor_links.push_back(world.exo().LinkIndex(name));
      exo::sim::FtSensorParams p;
      p.name = name;
      p.noise_std = {0.05, 0.05, 0.05, 0.002, 0.002, 0.002};
      sensors.emplace_back(p);
    }
    for (int j = 0; j < 9; ++j) world.drive(j).SetTorqueCommand(0.0);
    Settle();
  }
  /// Settles into the swing (a function of its own, so that a profile separates it from the
  /// timed steps).
  [[gnu::noinline]] void Settle() { world.Step(500); }
  /// The timed step (a function of its own, so that `valgrind --tool=callgrind
  /// --toggle-collect='*TimedStep*'` counts exactly the timed steps' instructions).
  [[gnu::noinline]] void TimedStep() { Step(); }
  void Step() {
    world.Step(1);
    for (int i = 0; i < 3; ++i) {
      const exo::sim::StrapState& s = world.strap(i).state();
      sensors[static_cast<std::size_t>(i)].Update(
          world.time_s(),
          exo::sim::WrenchInSensorFrame(
              world.exo_kinematics().UrdfFrame(sensor_links[static_cast<std::size_t>(i)]), s.point,
              s.force, s.torque));
    }
  }
  std::shared_ptr<urdf::ModelInterface> exo_urdf, arm_urdf;
  SimWorld world;
  PdArm pd;
  std::vector<int> sensor_links;
  std::vector<exo::sim::FtSensorModel> sensors;
};

void BM_FullSceneStep(benchmark::State& state) {
  FullScene scene;
  for (auto _ : state) {
    scene.TimedStep();
    benchmark::DoNotOptimize(scene.sensors[0].output());
  }
  // Counters from 2000 further steps of the same scene, outside the timed loop (pausing the
  // clock every step would cost more than some of what is measured): averages per step of the
  // drives whose dry friction is a constraint (near rest), the joints of either body at a stop,
  // the joint solver's rows and sweeps.
  constexpr int kCounted = 2000;
  double motors = 0.0, exo_stops = 0.0, arm_stops = 0.0, rows = 0.0, sweeps = 0.0;
  for (int k = 0; k < kCounted; ++k) {
    scene.Step();
    for (int j = 0; j < 9; ++j) motors += scene.world.drive(j).motor_active() ? 1.0 : 0.0;
    exo_stops += JointsAtStop(scene.world.exo(), *scene.exo_urdf);
    arm_stops += JointsAtStop(scene.world.arm(), *scene.arm_urdf);
    rows += scene.world.exo_solver().last_rows() + scene.world.arm_solver().last_rows();
    sweeps +=
        std::max(scene.world.exo_solver().last_sweeps(), scene.world.arm_solver().last_sweeps());
  }
  state.counters["motors"] = motors / kCounted;
  state.counters["exo_at_stop"] = exo_stops / kCounted;
  state.counters["arm_at_stop"] = arm_stops / kCounted;
  state.counters["rows"] = rows / kCounted;
  state.counters["sweeps"] = sweeps / kCounted;
}
BENCHMARK(BM_FullSceneStep)->Unit(benchmark::kMicrosecond);

/// The bare bodies' motion: released from a raised pose and, every 500 steps (0.5 s), put back
/// there at rest. Without limits the free chains would otherwise wind up within seconds (tens of
/// thousands of radians, then 1e8 and beyond), where sin and cos leave the joint range the scene
/// lives in and glibc's slow argument reduction (__branred) alone took about 8 % of the bare
/// step. The reset writes 36 numbers once per 500 steps: nothing measurable.
/// One timed step of a bare world (noinline for callgrind, as FullScene::TimedStep()).
[[gnu::noinline]] void TimedBareStep(btMultiBodyDynamicsWorld& world) {
  world.stepSimulation(1e-3, 0, 1e-3);
}

class BareSwing {
 public:
  BareSwing(exo::sim::UrdfMultiBody& exo, exo::sim::UrdfMultiBody& arm) : exo_(exo), arm_(arm) {
    Reset();
  }
  void Next() {
    if (++steps_ % 500 == 0) Reset();
  }
  [[nodiscard]] double max_abs_q() const {
    double m = 0.0;
    for (const exo::sim::UrdfMultiBody* b : {&exo_, &arm_}) {
      for (int j = 0; j < b->num_joints(); ++j) {
        m = std::max(m, std::abs(b->multibody().getJointPos(b->joint_link(j))));
      }
    }
    return m;
  }

 private:
  void Reset() {
    exo_.SetJointPositions(std::array<double, 9>{0.3, 0.1, 0.6, 0.4, -0.3, 0.8, 0.2, 0.2, 0.1});
    arm_.SetJointPositions(std::array<double, 9>{0.1, 0.0, 0.4, 0.2, 0.0, 0.8, 0.0, 0.0, 0.0});
    exo_.SetJointVelocities(std::array<double, 9>{});
    arm_.SetJointVelocities(std::array<double, 9>{});
  }
  exo::sim::UrdfMultiBody& exo_;
  exo::sim::UrdfMultiBody& arm_;
  long steps_ = 0;
};

void BM_BareBulletStep(benchmark::State& state) {
  const auto exo_urdf = Exo();
  const auto arm_urdf = Arm();
  exo::sim::UrdfMultiBody exo(*exo_urdf, "exoskeleton", SimOptions());
  exo::sim::UrdfMultiBody arm(*arm_urdf, "arm", SimOptions());
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher(&configuration);
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &solver, &configuration);
  world.setGravity(btVector3(0, 0, -9.81));
  world.addMultiBody(&exo.multibody());
  world.addMultiBody(&arm.multibody());
  BareSwing swing(exo, arm);
  for (auto _ : state) {
    swing.Next();
    TimedBareStep(world);
    benchmark::DoNotOptimize(exo.multibody().getJointPos(0));
  }
  state.counters["max_abs_q"] = swing.max_abs_q();
  world.removeMultiBody(&arm.multibody());
  world.removeMultiBody(&exo.multibody());
}
BENCHMARK(BM_BareBulletStep)->Unit(benchmark::kMicrosecond);

void BM_LeanBareStep(benchmark::State& state) {
  const auto exo_urdf = Exo();
  const auto arm_urdf = Arm();
  exo::sim::UrdfMultiBody exo(*exo_urdf, "exoskeleton", SimOptions());
  exo::sim::UrdfMultiBody arm(*arm_urdf, "arm", SimOptions());
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher(&configuration);
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  exo::sim::CollisionFreeMultiBodyWorld world(&dispatcher, &broadphase, &solver, &configuration);
  world.setGravity(btVector3(0, 0, -9.81));
  world.addMultiBody(&exo.multibody());
  world.addMultiBody(&arm.multibody());
  BareSwing swing(exo, arm);
  for (auto _ : state) {
    swing.Next();
    TimedBareStep(world);
    exo.UpdateKinematics();
    arm.UpdateKinematics();
    benchmark::DoNotOptimize(exo.multibody().getJointPos(0));
  }
  world.removeMultiBody(&arm.multibody());
  world.removeMultiBody(&exo.multibody());
}
BENCHMARK(BM_LeanBareStep)->Unit(benchmark::kMicrosecond);

/// Bullet's articulated-body pass of both bodies with gravity, the part of Bullet's step that
/// any simulation of these btMultiBody bodies runs every sub-step: gravity as link forces (what
/// applyGravity adds), computeAccelerationsArticulatedBodyAlgorithmMultiDof (accelerations and
/// the velocity update), the forces cleared. No position update: the bodies stay at BareSwing's
/// pose while their velocities grow for 0.5 s, then are put back. noinline for callgrind.
[[gnu::noinline]] void TimedArticulatedBodyPass(btMultiBody* const (&bodies)[2],
                                                btAlignedObjectArray<btScalar>& scratch_r,
                                                btAlignedObjectArray<btVector3>& scratch_v,
                                                btAlignedObjectArray<btMatrix3x3>& scratch_m) {
  const btVector3 g(0, 0, -9.81);
  for (btMultiBody* body : bodies) {
    body->addBaseForce(body->getBaseMass() * g);
    for (int i = 0; i < body->getNumLinks(); ++i) body->addLinkForce(i, body->getLinkMass(i) * g);
    body->computeAccelerationsArticulatedBodyAlgorithmMultiDof(1e-3, scratch_r, scratch_v,
                                                               scratch_m, false, false, false);
    body->clearForcesAndTorques();
  }
}

void BM_BulletArticulatedBodyPass(benchmark::State& state) {
  const auto exo_urdf = Exo();
  const auto arm_urdf = Arm();
  exo::sim::UrdfMultiBody exo(*exo_urdf, "exoskeleton", SimOptions());
  exo::sim::UrdfMultiBody arm(*arm_urdf, "arm", SimOptions());
  btMultiBody* const bodies[2] = {&exo.multibody(), &arm.multibody()};
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  BareSwing swing(exo, arm);
  for (auto _ : state) {
    swing.Next();
    TimedArticulatedBodyPass(bodies, scratch_r, scratch_v, scratch_m);
    benchmark::DoNotOptimize(exo.multibody().getJointVel(0));
  }
}
BENCHMARK(BM_BulletArticulatedBodyPass)->Unit(benchmark::kMicrosecond);

/// Length of BM_HostClock's chain: 1e6 adds, about 0.5 ms at 2 GHz, so that one iteration is
/// long against the timer and short against the host's changes of speed.
constexpr long kHostClockAdds = 1'000'000;

void BM_HostClock(benchmark::State& state) {
  for (auto _ : state) {
    unsigned long x = 0;
    for (long i = 0; i < kHostClockAdds; i += 8) {
      // Eight dependent adds per pass, so the loop's own counter and branch (independent of x,
      // executed alongside) do not set the pace. The empty asm makes each add an instruction of
      // its own that the compiler can neither fold nor vectorise; the pragma unrolls the eight.
#pragma GCC unroll 8
      for (int k = 0; k < 8; ++k) {
        x += 1;
        __asm__ volatile("" : "+r"(x));
      }
    }
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_HostClock)->Unit(benchmark::kMicrosecond);

/// Console output plus a copy of every median (or, without repetitions, of every run), wall
/// clock and CPU time.
class MedianReporter : public benchmark::ConsoleReporter {
 public:
  struct Figures {
    double wall_us = 0.0;
    double cpu_us = 0.0;
    bool median = false;
  };
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      Figures& f = figures_[r.run_name.function_name];
      if (median || (r.run_type == Run::RT_Iteration && !f.median)) {
        f.wall_us = r.GetAdjustedRealTime();  // in the run's unit (us)
        f.cpu_us = r.GetAdjustedCPUTime();
        f.median = median;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  [[nodiscard]] const Figures* Find(const std::string& name) const {
    const auto it = figures_.find(name);
    return it == figures_.end() ? nullptr : &it->second;
  }

 private:
  std::map<std::string, Figures> figures_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  const MedianReporter::Figures* full = reporter.Find("BM_FullSceneStep");
  const MedianReporter::Figures* bare = reporter.Find("BM_BareBulletStep");
  const MedianReporter::Figures* lean = reporter.Find("BM_LeanBareStep");
  if (full == nullptr || bare == nullptr) return 0;
  const char* kind = full->median ? "medians" : "single runs";
  std::printf("\n%s, measured in this run:\n", kind);
  const auto line = [&](const char* what, double f, double b, const double* l) {
    std::printf(
        "  %s: full scene step %.2f us, bare Bullet step %.2f us: ratio %.2f (target <= 1.5), "
        "real-time factor %.0fx at 1 kHz physics (target >= 80x)",
        what, f, b, f / b, 1000.0 / f);
    if (l != nullptr) std::printf("; models over the lean world step %.2f us: %.2f", *l, f / *l);
    std::printf("\n");
  };
  line("wall clock", full->wall_us, bare->wall_us, lean ? &lean->wall_us : nullptr);
  line("CPU time  ", full->cpu_us, bare->cpu_us, lean ? &lean->cpu_us : nullptr);
  const MedianReporter::Figures* clock = reporter.Find("BM_HostClock");
  if (clock != nullptr && clock->wall_us > 0.0 && clock->cpu_us > 0.0) {
    // kHostClockAdds cycles took wall_us (cpu_us): the effective clock [GHz] = cycles per ns.
    // A step's time times the clock of the same time base is the step in cycles: other jobs
    // on the host stretch both alike, so the two bases should agree.
    const double wall_ghz = static_cast<double>(kHostClockAdds) / (clock->wall_us * 1e3);
    const double cpu_ghz = static_cast<double>(kHostClockAdds) / (clock->cpu_us * 1e3);
    const MedianReporter::Figures* aba = reporter.Find("BM_BulletArticulatedBodyPass");
    std::printf(
        "  host: effective clock %.2f GHz by wall clock, %.2f GHz by CPU time (a dependent add "
        "chain)\n  in cycles (wall clock | CPU time): full scene step %.1f k | %.1f k, bare "
        "Bullet step %.1f k | %.1f k; 80x at 1 kHz physics (12.5 us a step) allows %.1f k | "
        "%.1f k cycles at these clocks\n",
        wall_ghz, cpu_ghz, full->wall_us * wall_ghz, full->cpu_us * cpu_ghz,
        bare->wall_us * wall_ghz, bare->cpu_us * cpu_ghz, 12.5 * wall_ghz, 12.5 * cpu_ghz);
    if (aba != nullptr) {
      std::printf(
          "  Bullet's articulated-body pass of the two bodies alone: %.2f us wall clock, %.2f us "
          "CPU time, %.1f k | %.1f k cycles\n",
          aba->wall_us, aba->cpu_us, aba->wall_us * wall_ghz, aba->cpu_us * cpu_ghz);
    }
  }
  return 0;
}
