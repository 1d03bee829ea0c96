#include "exo/controller/runtime/controller_runtime.hpp"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>

#include "exo/controller/law/law_config.hpp"
#include "exo/controller/law/methods.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "exo/model/dynamics.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/support/input_files.hpp"

namespace exo::controller {

namespace {

/// The wire's bus state as the supervisor's condition (the same four states).
BusCondition ToBusCondition(hil::BusState s) noexcept {
  switch (s) {
    case hil::BusState::kErrorActive: return BusCondition::kErrorActive;
    case hil::BusState::kErrorWarning: return BusCondition::kErrorWarning;
    case hil::BusState::kErrorPassive: return BusCondition::kErrorPassive;
    case hil::BusState::kBusOff: return BusCondition::kBusOff;
  }
  return BusCondition::kBusOff;  // not reached: an unknown state is judged the worst
}

std::int64_t SteadyNs() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::uint8_t SignalStatusNumber(SignalStatus s) noexcept {
  switch (s) {
    case SignalStatus::kTaring: return 0;
    case SignalStatus::kReady: return 1;
    case SignalStatus::kTareFailed: return 2;
  }
  return 3;
}

}  // namespace

double CuffFigures::ForceRms() const noexcept {
  return samples == 0 ? 0.0 : std::sqrt(force_sq_sum / static_cast<double>(samples));
}
double CuffFigures::TorqueRms() const noexcept {
  return samples == 0 ? 0.0 : std::sqrt(torque_sq_sum / static_cast<double>(samples));
}

ControllerRuntime::ControllerRuntime(const ControllerConfig& config, RuntimeOptions options,
                                     ChannelFactory factory)
    : config_(config),
      options_(std::move(options)),
      period_s_(static_cast<double>(config.period_us) * 1e-6) {
  // The law's side: model, parameters, method.
  const auto urdf = model::LoadConfiguredExoskeleton(config_.exoskeleton.string());
  model_ = std::make_unique<model::Model<kJoints>>(
      model::Model<kJoints>::FromUrdf(*urdf, config_.exoskeleton.string()));
  data_ = std::make_unique<model::Data<kJoints>>();
  const ControlLawConfig law_config = LoadControlLawConfig(config_.law_config);
  law_ = MakeControlLaw(config_.method, law_config, *model_);
  ComputeDynamics(*model_, *data_, JointVector::Zero(), JointVector::Zero());
  // The smallest inertia a joint shows (the others free): 1 / (M^-1)_jj, below M_jj.
  const JointVector effective_inertia = data_->mass_matrix.inverse().diagonal().cwiseInverse();
  hold_damping_ = kHoldDampingRatio / period_s_ * effective_inertia;

  // Signals and safety from their sections of the same file.
  // Checked against the period while the file's lines are at hand.
  const SignalConfig signal_config = LoadSignalConfig(config_.source, "signals", period_s_);
  signals_ = std::make_unique<SignalChain>(signal_config, period_s_);
  const SafetyConfig safety_config = LoadSafetyConfig(config_.source, "safety");

  // The hardware (bus map, EDS, channels, masters, bring-ups).
  HardwareOptions ho;
  ho.bus_map = config_.bus_map;
  ho.interfaces = options_.interfaces;
  ho.bringup.reset_communication = config_.reset_communication;
  ho.bringup.boot_timeout_ns = std::int64_t{config_.boot_timeout_ms} * 1'000'000;
  ho.bringup.configure_timeout_ns = std::int64_t{config_.configure_timeout_ms} * 1'000'000;
  ho.bringup.start_timeout_ns = std::int64_t{config_.start_timeout_ms} * 1'000'000;
  ho.bringup.enable_timeout_ns = std::int64_t{config_.enable_timeout_ms} * 1'000'000;
  ho.bringup.cycle_period_us = config_.period_us;
  ho.bringup.drive_heartbeat_ms = config_.drive_heartbeat_ms;
  ho.bringup.heartbeat_timeout_ms = config_.heartbeat_timeout_ms;
  // -1: the bus map's (real-time) or ExoskeletonHardware's lock-step rule.
  if (config_.rpdo_timeout_ms >= 0) {
    ho.bringup.rpdo_timeout_ms = static_cast<std::uint16_t>(config_.rpdo_timeout_ms);
  }
  if (config_.sync_timeout_ms >= 0) {
    ho.bringup.sync_timeout_ms = static_cast<std::uint16_t>(config_.sync_timeout_ms);
  }
  ho.bringup.quick_stop_option = static_cast<std::int16_t>(config_.quick_stop_option);
  ho.bringup.master_node_id = config_.master_node_id;
  ho.bringup.master_heartbeat_ms = config_.master_heartbeat_ms;
  ho.bringup.allow_fault_reset = config_.allow_fault_reset;
  ho.sdo_timeout_ns = std::int64_t{config_.sdo_timeout_ms} * 1'000'000;
  ho.sensor_start_cycles = config_.sensor_start_cycles;
  ho.quick_stop_cycles = config_.quick_stop_cycles;
  ho.disable_cycles = config_.disable_cycles;
  ho.lock_step = config_.pacing == Pacing::kLockStep;
  ho.frame_timeout_ns = std::int64_t{config_.frame_timeout_ms} * 1'000'000;
  ho.bus_log = options_.bus_log;
  hardware_ = std::make_unique<ExoskeletonHardware>(ho, std::move(factory));
  hardware_->Configure();

  // The supervisor's torque limit: the smaller of the URDF effort and the drive's peak torque
  // (0x6072 per mille of the rated torque 0x6076, times the gear ratio).
  SafetyLimits limits = LimitsFromModel(*model_);
  for (int j = 0; j < kJoints; ++j) {
    const hil::DriveEntry& d = hardware_->DriveOf(j);
    const double drive_max = static_cast<double>(d.rated_torque_mnm) * 1e-3 *
                             static_cast<double>(hardware_->MaxPerMille(j)) * 1e-3 * d.gear_ratio;
    limits.torque(j) = std::min(limits.torque(j), drive_max);
  }
  supervisor_ = std::make_unique<SafetySupervisor>(safety_config, limits, period_s_);
  safety_in_.supervise_drive_velocity = signal_config.velocity_source == VelocitySource::kDrive;

  if (!config_.log_path.empty()) {
    log_ = std::make_unique<SignalLog>(config_.log_path,
                                       static_cast<std::size_t>(config_.log_capacity));
  }
}

ControllerRuntime::~ControllerRuntime() = default;

SetupCheck CheckControllerSetup(const ControllerConfig& config, const RuntimeOptions& options) {
  if (!config.log_path.empty()) support::CheckOutputFile(config.log_path, "log.path / --log");
  if (!options.bus_log.empty()) support::CheckOutputFile(options.bus_log, "--log-bus");
  ControllerConfig dry = config;
  dry.log_path.clear();  // nothing is written
  RuntimeOptions dry_options = options;
  dry_options.bus_log.clear();
  SetupCheck out;
  std::vector<std::unique_ptr<hil::VirtualBus>> buses;  // outlive the runtime's channels
  const ChannelFactory offline = [&](const hil::BusEntry& bus, const std::string& iface) {
    out.interfaces.push_back(iface);
    buses.push_back(std::make_unique<hil::VirtualBus>(bus.name));
    return std::unique_ptr<hil::CanChannel>(buses.back()->Open());
  };
  ControllerRuntime runtime(dry, dry_options, offline);
  out.buses = static_cast<std::size_t>(runtime.hardware().NumBuses());
  out.drives = runtime.hardware().Map().drives.size();
  out.sensors = runtime.hardware().Map().sensors.size();
  return out;
}

bool ControllerRuntime::Activate(RuntimeClock& clock,
                                 const std::function<void(std::string_view)>& progress) {
  // During the CiA 402 walk the drives get gravity compensation g(q) (zero when passive): the
  // arm is held from the cycle each drive is enabled, not left to fall until the run starts.
  const ExoskeletonHardware::HoldTorque hold = [this](const JointVector& q, JointVector& tau) {
    tau = options_.passive ? JointVector::Zero() : JointVector(Gravity(*model_, *data_, q));
  };
  if (!hardware_->Activate(clock, progress, hold)) return false;
  signals_->Reset();
  // The rate limit starts from what the drives apply now.
  supervisor_->Reset(hardware_->LastTorque());
  // What the drives apply from the first cycle's SYNC on: the hold torque of the activation.
  input_.tau_applied = options_.passive ? JointVector::Zero() : hardware_->LastTorque();
  summary_ = RunSummary{};
  return true;
}

void ControllerRuntime::DrainFaults() noexcept {
  FaultRecord rec;
  while (supervisor_->log().Pop(rec)) {
    if (SafeState(rec.kind) == SupervisorState::kRunning) {
      ++summary_.warnings_total;  // bus error-passive, a frame missed but within the tolerance
    } else {
      ++summary_.faults_total;
    }
    ++summary_.faults[static_cast<std::size_t>(rec.kind)];
    const std::string_view kind = ToString(rec.kind);
    const std::string_view source = ToString(rec.source);
    const std::string_view to = ToString(SafeState(rec.kind));
    // stderr is unbuffered: no allocation. Faults are rare events, not per-cycle output.
    std::fprintf(stderr,
                 "exo-controller: [cycle %" PRIu64
                 "] supervisor: %.*s (%.*s %u, axis %u, value "
                 "%.6g) -> %.*s\n",
                 rec.cycle, static_cast<int>(kind.size()), kind.data(),
                 static_cast<int>(source.size()), source.data(), unsigned{rec.index},
                 unsigned{rec.axis}, rec.value, static_cast<int>(to.size()), to.data());
  }
}

void ControllerRuntime::Cycle() noexcept {
  // Timed cycles: every one in real time; in lock-step one in kLockStepTimingStride, since under
  // User-Mode Linux each clock read is a system call (docs/simulator.md).
  const bool timed =
      config_.pacing != Pacing::kLockStep || summary_.cycles % kLockStepTimingStride == 0;
  const std::int64_t t0 = timed ? SteadyNs() : 0;
  hardware_->Read(state_);
  ++summary_.cycles;
  if (!state_.complete) ++summary_.incomplete_cycles;

  // Signals.
  for (std::size_t j = 0; j < static_cast<std::size_t>(kJoints); ++j) {
    const DriveState& d = state_.drives[j];
    JointSample& s = sample_.joints[j];
    s.position_rad = d.position_rad;
    s.velocity_rad_s = d.velocity_rad_s;
    s.position_fresh = d.tpdo1_fresh;
    s.velocity_fresh = d.tpdo2_fresh;
    summary_.tpdo1_missed[j] = d.tpdo1_missed;
    summary_.tpdo2_missed[j] = d.tpdo2_missed;
  }
  for (std::size_t c = 0; c < static_cast<std::size_t>(kCuffs); ++c) {
    const SensorState& s = state_.sensors[c];
    sample_.sensors[c].wrench = s.wrench;
    sample_.sensors[c].overload_mask = s.overload_mask;
    sample_.sensors[c].fresh = s.fresh;
    summary_.sensor_missed[c] = s.missed;
  }
  SignalStatus status = signals_->Update(sample_, input_);
  if (status == SignalStatus::kTareFailed && state_.cycle <= kTareRetryCycles) {
    // A refused tare (the arm still settling into the gravity compensation, someone moving, a
    // reading saturated) starts again, for the first kTareRetryCycles cycles; the law runs on
    // zero wrenches (feed-forward only) meanwhile. After that the refusal stands.
    ++tare_restarts_;
    if (tare_restarts_ == 1 || state_.cycle == kTareRetryCycles) {
      const std::string_view why = ToString(signals_->tare_status());
      std::fprintf(stderr, "exo-controller: [cycle %" PRIu64 "] tare refused (%.*s), %s\n",
                   state_.cycle, static_cast<int>(why.size()), why.data(),
                   state_.cycle == kTareRetryCycles ? "giving up: no force feedback this run"
                                                    : "restarting it until it holds still");
    }
    signals_->RestartTare();
  }
  if (status == SignalStatus::kReady && summary_.tare != TareStatus::kDone) {
    summary_.tare = TareStatus::kDone;
    summary_.tare_cycle = state_.cycle;
  } else if (status == SignalStatus::kTareFailed) {
    summary_.tare = signals_->tare_status();
  }

  // The law; while the tare is being taken (the straps unloaded, the person not yet strapped
  // in) the drives hold the exoskeleton still instead: gravity and a joint damping. The law's
  // friction compensation would let the unstrapped exoskeleton coast on the momentum of its
  // fall during the CiA 402 walk (measured: SC1 at 1 rad/s, reversing at its wall, the tare
  // restarted for 0.8 s). After a tare given up (kTareRetryCycles) the law runs as before.
  law_->Compute(input_, terms_);
  const bool taring = status == SignalStatus::kTaring ||
                      (status == SignalStatus::kTareFailed && state_.cycle <= kTareRetryCycles);
  if (taring) {
    terms_.tau_ft.setZero();
    terms_.tau_cmd = terms_.tau_gravity - hold_damping_.cwiseProduct(input_.qd);
  }

  // The supervisor.
  safety_in_.q = input_.q;
  safety_in_.qd = input_.qd;
  safety_in_.tau_cmd = options_.passive ? JointVector::Zero() : terms_.tau_cmd;
  safety_in_.tau_gravity = options_.passive ? JointVector::Zero() : terms_.tau_gravity;
  std::size_t n_emcy = 0;
  for (std::size_t j = 0; j < static_cast<std::size_t>(kJoints); ++j) {
    const DriveState& d = state_.drives[j];
    DriveFeedback& f = safety_in_.drives[j];
    f.tpdo1_fresh = d.tpdo1_fresh;
    f.tpdo2_fresh = d.tpdo2_fresh;
    f.statusword = d.statusword;
    // A boot-up mid-run is a drive that reset: its configuration (CST, 0x6007, heartbeat, PDO
    // deadline) is gone and it is pre-operational; as good as lost (issue 13, SR-5: quick stop
    // at once, not N+1 cycles later through the missing TPDOs).
    f.heartbeat_lost = d.heartbeat_lost || d.new_boots > 0;
    // The master keeps the newest eight EMCYs per node; more in one cycle are counted only.
    const std::size_t fresh = std::min<std::size_t>(d.new_emcy, d.emcy.size());
    for (std::size_t k = 0; k < fresh && n_emcy < emcy_.size(); ++k) {
      emcy_[n_emcy++] = EmcyEvent{d.node, d.emcy[k].code, d.emcy[k].error_register};
    }
  }
  safety_in_.sensors = sample_.sensors;
  safety_in_.emcy = std::span<const EmcyEvent>(emcy_.data(), n_emcy);
  for (int b = 0; b < state_.num_buses; ++b) {
    bus_states_[static_cast<std::size_t>(b)] =
        ToBusCondition(state_.buses[static_cast<std::size_t>(b)].state);
  }
  safety_in_.buses =
      std::span<const BusCondition>(bus_states_.data(), static_cast<std::size_t>(state_.num_buses));
  const SupervisorState st = supervisor_->Step(safety_in_, safety_out_);
  if (st != SupervisorState::kRunning && summary_.first_trip_cycle == 0) {
    summary_.first_trip_cycle = state_.cycle;
  }
  summary_.final_state = st;
  summary_.final_cause = safety_out_.cause;

  // To the drives.
  for (std::size_t j = 0; j < static_cast<std::size_t>(kJoints); ++j) {
    command_.controlword[j] = Controlword(safety_out_.drive_command[j]);
    // A quick stop that has finished (Quick stop active with statusword bit 10: the bring-up's
    // 0x605A = 6 brakes and then holds) is followed by disable voltage: the joint is released
    // at standstill, as 0x605A = 2 would, instead of held against a person who goes on moving
    // (released later, such a joint snaps towards where the person pushes: 8.4 rad/s seen on
    // EL2 after a 1 s hold). The hold after the stop is for stops the master cannot follow up
    // (its death: docs/safety.md "Master failure on the bench").
    const std::uint16_t sw = state_.drives[j].statusword;
    if (command_.controlword[j] == 0x0002 && (sw & 0x6F) == 0x07 && (sw & (1U << 10)) != 0) {
      command_.controlword[j] = 0x0000;
    }
  }
  // Passive: the unpowered baseline sends zero torque whatever the supervisor's state (walls and
  // hold damping included); the supervisor still detects and logs.
  command_.torque_nm = options_.passive ? JointVector::Zero() : safety_out_.tau;
  const std::int64_t t1 = timed ? SteadyNs() : 0;
  hardware_->Write(command_);
  // Latched by the drives at the next SYNC: the torque over the next cycle (law input).
  input_.tau_applied = command_.torque_nm;
  if (timed) {
    const double us = static_cast<double>(t1 - t0) * 1e-3;
    summary_.compute_max_us = std::max(summary_.compute_max_us, us);
    summary_.compute_sum_us += us;
    summary_.write_sum_us += static_cast<double>(SteadyNs() - t1) * 1e-3;
    ++summary_.timed_cycles;
  }

  // Interaction figures, once the wrenches are tared.
  if (status == SignalStatus::kReady) {
    for (std::size_t c = 0; c < static_cast<std::size_t>(kCuffs); ++c) {
      const double f = input_.wrench[c].head<3>().norm();
      const double t = input_.wrench[c].tail<3>().norm();
      CuffFigures& fig = summary_.cuffs[c];
      ++fig.samples;
      fig.force_sq_sum += f * f;
      fig.torque_sq_sum += t * t;
      fig.force_max = std::max(fig.force_max, f);
      fig.torque_max = std::max(fig.torque_max, t);
    }
  }
  DrainFaults();

  if (log_) {
    record_.cycle = state_.cycle;
    record_.t_s = static_cast<double>(state_.cycle) * period_s_;
    record_.input = input_;
    record_.terms = terms_;
    record_.tau_out = command_.torque_nm;
    record_.state = st;
    record_.cause = safety_out_.cause;
    record_.signal_status = SignalStatusNumber(status);
    record_.drives_fresh = 0;
    record_.sensors_fresh = 0;
    for (int j = 0; j < kJoints; ++j) {
      if (state_.drives[static_cast<std::size_t>(j)].tpdo1_fresh) {
        record_.drives_fresh = static_cast<std::uint16_t>(record_.drives_fresh | (1U << j));
      }
    }
    for (int c = 0; c < kCuffs; ++c) {
      if (state_.sensors[static_cast<std::size_t>(c)].fresh) {
        record_.sensors_fresh = static_cast<std::uint8_t>(record_.sensors_fresh | (1U << c));
      }
    }
    (void)log_->Push(record_);
  }
}

void ControllerRuntime::Run(RuntimeClock& clock) noexcept {
  const std::int64_t period = std::int64_t{config_.period_us} * 1000;
  const std::int64_t frame_timeout = std::int64_t{config_.frame_timeout_ms} * 1'000'000;
  const bool lock_step = config_.pacing == Pacing::kLockStep;
  const std::int64_t wall0 = clock.Now();
  std::int64_t next_sync = wall0;
  while (!clock.StopRequested()) {
    if (options_.max_cycles != 0 && summary_.cycles >= options_.max_cycles) break;
    // Nothing more to do once the supervisor disabled every drive (the passive baseline runs its
    // cycles to the end: its torque is zero in every state).
    if (!options_.passive && summary_.final_state == SupervisorState::kDisabled &&
        summary_.cycles > 0) {
      break;
    }
    if (!lock_step) {
      // Until the tick: keep the bus serviced (heartbeats in, the master's heartbeat out).
      for (std::int64_t now = clock.Now(); now < next_sync; now = clock.Now()) {
        clock.Wait(*hardware_, std::min<std::int64_t>(next_sync - now, 1'000'000));
        hardware_->Spin(clock.Now());
      }
    }
    const std::int64_t sync_at = clock.Now();
    hardware_->StartCycle(sync_at);
    const std::int64_t deadline = lock_step ? sync_at + frame_timeout : next_sync + period;
    // Until the cycle's frames are in: wait, take what came, again. One clock read per cycle
    // on the steady path (docs/simulator.md "Closed-loop throughput": under User-Mode Linux a
    // clock read is a system call): the first wake-up uses the SYNC's time, which is at most
    // one wait old (the frames' receive times are then early, never late, so a heartbeat
    // timeout can only come sooner); every later wake-up reads the clock, so the deadline
    // holds however the frames trickle in.
    std::int64_t now = sync_at;
    for (int wakes = 0; !hardware_->CycleComplete() && now < deadline;) {
      clock.Wait(*hardware_, std::min<std::int64_t>(deadline - now, 1'000'000));
      if (wakes++ > 0 || !lock_step) now = clock.Now();
      hardware_->Spin(now);
    }
    Cycle();
    next_sync += period;
    if (!lock_step) {
      now = clock.Now();
      if (next_sync <= now) {
        // Late (not scheduled in time): skip the missed ticks instead of bursting SYNCs.
        summary_.realtime_overruns += static_cast<std::uint64_t>((now - next_sync) / period) + 1;
        next_sync = now + period;
      }
    }
  }
  summary_.wall_s = static_cast<double>(clock.Now() - wall0) * 1e-9;
}

DeactivateResult ControllerRuntime::Shutdown(RuntimeClock& clock) noexcept {
  DeactivateResult r = hardware_->Deactivate(clock);
  if (log_) {
    log_->Close();
    summary_.log_written = log_->written();
    summary_.log_dropped = log_->dropped();
  }
  return r;
}

void ControllerRuntime::PrintSummary(std::FILE* out) const {
  const RunSummary& s = summary_;
  std::uint64_t t1 = 0, t2 = 0, sm = 0;
  for (const auto v : s.tpdo1_missed) t1 += v;
  for (const auto v : s.tpdo2_missed) t2 += v;
  for (const auto v : s.sensor_missed) sm += v;
  const std::string_view method = ToString(config_.method);
  std::fprintf(out,
               "exo-controller: summary: method %.*s%s, %" PRIu64
               " cycles (%.3f s at %.1f Hz, "
               "%s), run time %.2f s\n",
               static_cast<int>(method.size()), method.data(), options_.passive ? " (passive)" : "",
               s.cycles, static_cast<double>(s.cycles) * period_s_, 1.0 / period_s_,
               ToString(config_.pacing).data(), s.wall_s);
  std::fprintf(out,
               "exo-controller: summary: missed frames: TPDO1 %" PRIu64 ", TPDO2 %" PRIu64
               ", sensor readings %" PRIu64 "; incomplete cycles %" PRIu64
               "; real-time overruns %" PRIu64 "\n",
               t1, t2, sm, s.incomplete_cycles, s.realtime_overruns);
  const std::string_view tare = ToString(s.tare);
  std::fprintf(out, "exo-controller: summary: tare %.*s at cycle %" PRIu64 " (%d restart(s))\n",
               static_cast<int>(tare.size()), tare.data(), s.tare_cycle, tare_restarts_);
  for (int c = 0; c < kCuffs; ++c) {
    const CuffFigures& f = s.cuffs[static_cast<std::size_t>(c)];
    std::fprintf(out,
                 "exo-controller: summary: interaction %s: force RMS %.2f N, max %.2f N; torque "
                 "RMS %.3f N m, max %.3f N m (%" PRIu64 " cycles after the tare)\n",
                 kCuffNames[static_cast<std::size_t>(c)].data(), f.ForceRms(), f.force_max,
                 f.TorqueRms(), f.torque_max, f.samples);
  }
  const std::string_view state = ToString(s.final_state);
  const std::string_view cause = ToString(s.final_cause);
  std::fprintf(out,
               "exo-controller: summary: supervisor faults %" PRIu64 ", warnings %" PRIu64
               ", final state %.*s (cause %.*s), first trip at cycle %" PRIu64 "\n",
               s.faults_total, s.warnings_total, static_cast<int>(state.size()), state.data(),
               static_cast<int>(cause.size()), cause.data(), s.first_trip_cycle);
  for (int k = 1; k < kFaultKinds; ++k) {
    if (s.faults[static_cast<std::size_t>(k)] == 0) continue;
    const std::string_view name = ToString(static_cast<FaultKind>(k));
    std::fprintf(out, "exo-controller: summary:   %.*s: %" PRIu64 "\n",
                 static_cast<int>(name.size()), name.data(), s.faults[static_cast<std::size_t>(k)]);
  }
  std::uint64_t clamped = 0;
  for (const auto v : hardware_->Stats().clamped) clamped += v;
  std::fprintf(out,
               "exo-controller: summary: compute per cycle (read, signals, law, supervisor) mean "
               "%.1f us, max %.1f us; write (RPDOs, %s) mean %.1f us (%" PRIu64
               " cycles timed); torque commands clamped to 0x6072 %" PRIu64 "; log rows %" PRIu64
               " (dropped %" PRIu64 ")\n",
               s.timed_cycles ? s.compute_sum_us / static_cast<double>(s.timed_cycles) : 0.0,
               s.compute_max_us,
               config_.pacing == Pacing::kLockStep ? "queued for the next SYNC" : "to the kernel",
               s.timed_cycles ? s.write_sum_us / static_cast<double>(s.timed_cycles) : 0.0,
               s.timed_cycles, clamped, s.log_written, s.log_dropped);
}

}  // namespace exo::controller
