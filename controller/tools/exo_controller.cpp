// exo-controller: the exoskeleton controller. The same binary runs against exo-sim on vcan and
// against the real exoskeleton on can0: CANopen master bring-up of the drives, the F/T sensors
// started, then every cycle signals -> control law -> safety supervisor -> drives, until a
// signal or the end of --duration; then every drive to a safe state. See --help and
// docs/controller.md.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "exo/cli/tool_options.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/controller/runtime/controller_config.hpp"
#include "exo/controller/runtime/controller_runtime.hpp"
#include "exo/hil/tool_support.hpp"

namespace {

namespace ctl = exo::controller;
namespace tool = exo::hil::tool;
namespace cli = exo::cli;

constexpr cli::ToolText kText{
    .name = "exo-controller",
    .synopsis = R"(exo-controller [--config FILE] [--can IFACE[,IFACE...]] [--method M]
                      [--law FILE] [--duration S | --cycles N] [--log FILE] [--log-bus FILE]
                      [--lock-step | --real-time]
                      [--heartbeat-timeout-ms N] [--rpdo-timeout-ms N] [--frame-timeout-ms N]
                      [--sdo-timeout-ms N] [--allow-fault-reset] [--passive] [--check])",
    .description =
        R"(The exoskeleton controller. As a CANopen master it brings up every drive of the bus map (boot-up,
identity and device type, rated torque, SDO configuration with the cycle period 0x60C2, PDO
mapping, NMT start, CiA 402 walk to Operation enabled) and starts every F/T sensor; if any check
fails on any device no drive is enabled and the node and the reason are printed. Then, every
cycle (SYNC): drive and sensor frames in, signals (tare at start-up, low-pass, qd/qdd), the
control law (method ff, vmc, bas, fcm or bas+fcm), the safety supervisor, torques out.
On SIGINT/SIGTERM or at the end of --duration every drive is brought to a safe state (torque 0,
quick stop, then disable voltage) on the bus, and a summary is printed: cycles, missed frames,
interaction forces per cuff, supervisor faults.
Before any interface is opened, everything the run reads is loaded and checked (configuration,
law, model, bus map, EDS, output paths); --check does only that and exits.)",
    .footer =
        R"(exit status: 0 the run ended by signal or duration with no supervisor trip and every drive
confirmed disabled (--check: everything checked); 1 bring-up refused (reason on stderr); 2 bad usage or configuration (the
message names the file and key); 3 the supervisor tripped (faults on stderr, drives disabled);
4 the drives could not be confirmed disabled at exit.)",
    .column = 20,
};

struct Options {
  std::filesystem::path config;
  std::vector<std::string> ifaces;
  std::string method;
  double duration_s = -1.0;
  std::uint64_t cycles = 0;
  std::filesystem::path log;
  std::filesystem::path bus_log;
  std::filesystem::path law;
  int pacing = -1;  // -1 config, 0 lock-step, 1 real-time
  int heartbeat_timeout_ms = -1;
  int rpdo_timeout_ms = -1;
  int frame_timeout_ms = -1;
  int sdo_timeout_ms = -1;
  bool allow_fault_reset = false;
  bool passive = false;
  bool check = false;
};

/// The options of `o` on `app`; o's members hold the defaults.
void AddOptions(CLI::App& app, Options& o) {
  app.add_option("--config", o.config, "controller configuration; default: config/controller.yaml")
      ->type_name("FILE");
  cli::AddInterfaceList(app, "--can", o.ifaces,
                        "interfaces of the bus map's buses in the map's order, comma separated;\n"
                        "default: the bus names of the bus map the configuration names");
  app.add_option("--method", o.method,
                 "ff | vmc | bas | fcm | bas+fcm; default: the configuration's method")
      ->type_name("M");
  app.add_option("--law", o.law,
                 "the control law's gains (docs/control-law.md); default: the configuration's\n"
                 "law_config (scripts/tune-gains runs the law with its trial gains this way)")
      ->type_name("FILE");
  CLI::Option* duration =
      app.add_option("--duration", o.duration_s,
                     "stop after S seconds of cycles (cycles x period); default: until a signal")
          ->type_name("S")
          ->transform(cli::NumberIn(1e-6, 1e9));
  CLI::Option* cycles = app.add_option("--cycles", o.cycles, "stop after N cycles")
                            ->type_name("N")
                            ->transform(cli::IntegerIn(1, 1'000'000'000'000));
  duration->excludes(cycles);
  app.add_option("--log", o.log,
                 "per-cycle signal log (CSV, docs/controller.md); default: the config's log.path")
      ->type_name("FILE");
  app.add_option("--log-bus", o.bus_log,
                 "candump -l log of every frame on the buses, the controller's own included,\n"
                 "with the kernel's timestamps (for runs on hardware: no candump process)")
      ->type_name("FILE");
  CLI::Option* lock_step = app.add_flag_callback(
      "--lock-step", [&o] { o.pacing = 0; },
      "next SYNC as soon as the cycle's frames are in (default of the config);\n"
      "the process then runs under SCHED_BATCH (one wake-up per cycle)");
  CLI::Option* real_time = app.add_flag_callback(
      "--real-time", [&o] { o.pacing = 1; }, "SYNC every period from the monotonic clock");
  lock_step->excludes(real_time);
  app.add_option("--heartbeat-timeout-ms", o.heartbeat_timeout_ms,
                 "heartbeat loss time, both ways [ms] (config bringup.heartbeat_timeout_ms)")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, 10'000));
  app.add_option("--rpdo-timeout-ms", o.rpdo_timeout_ms,
                 "the drives' RPDO deadline 0x1400:5 [ms], 0 = off (config\n"
                 "bringup.rpdo_timeout_ms; default: the bus map's event_timer_ms,\n"
                 "in lock-step the heartbeat timeout)")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, 10'000));
  app.add_option("--frame-timeout-ms", o.frame_timeout_ms,
                 "lock-step: longest wait for a cycle's frames [ms] (config\n"
                 "cycle.frame_timeout_ms)")
      ->type_name("N")
      ->transform(cli::IntegerIn(1, 10'000));
  app.add_option("--sdo-timeout-ms", o.sdo_timeout_ms,
                 "SDO response timeout of the bring-up [ms] (config bringup.sdo_timeout_ms)")
      ->type_name("N")
      ->transform(cli::IntegerIn(1, 60'000));
  app.add_flag("--allow-fault-reset", o.allow_fault_reset,
               "reset drives found in Fault during the bring-up");
  app.add_flag("--passive", o.passive,
               "send zero torque whatever the law computes (the unpowered baseline)");
  app.add_flag("--check", o.check,
               "load and check everything the run would use (configuration, law, model,\n"
               "bus map, EDS, output paths), open nothing, exit (no CAN needed)");
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  std::unique_ptr<ctl::ControllerRuntime> runtime;
  ctl::ControllerConfig config;
  try {
    opt.config = tool::ConfigDir() / "controller.yaml";
    const std::unique_ptr<CLI::App> app = cli::MakeApp(kText);
    AddOptions(*app, opt);
    if (const std::optional<int> status = cli::Parse(*app, argc, argv)) return *status;
    config = ctl::LoadControllerConfig(opt.config);
    if (!opt.law.empty()) config.law_config = opt.law;
    if (!opt.method.empty()) config.method = ctl::ParseMethod(opt.method, "--method");
    if (opt.pacing == 0) config.pacing = ctl::Pacing::kLockStep;
    if (opt.pacing == 1) config.pacing = ctl::Pacing::kRealTime;
    if (opt.heartbeat_timeout_ms >= 0) {
      config.heartbeat_timeout_ms = static_cast<std::uint16_t>(opt.heartbeat_timeout_ms);
    }
    if (opt.rpdo_timeout_ms >= 0) config.rpdo_timeout_ms = opt.rpdo_timeout_ms;
    if (opt.frame_timeout_ms > 0) {
      config.frame_timeout_ms = static_cast<std::uint32_t>(opt.frame_timeout_ms);
    }
    if (opt.sdo_timeout_ms > 0)
      config.sdo_timeout_ms = static_cast<std::uint32_t>(opt.sdo_timeout_ms);
    if (opt.allow_fault_reset) config.allow_fault_reset = true;
    if (!opt.log.empty()) config.log_path = opt.log;
    ctl::RuntimeOptions ro;
    ro.interfaces = opt.ifaces;
    ro.passive = opt.passive;
    ro.bus_log = opt.bus_log;
    ro.max_cycles = opt.cycles;
    if (opt.duration_s > 0) {
      ro.max_cycles = static_cast<std::uint64_t>(
          std::llround(opt.duration_s * 1e6 / static_cast<double>(config.period_us)));
      if (ro.max_cycles == 0) ro.max_cycles = 1;
    }
    // Everything checked before any interface is opened (docs/architecture.md "Bad input").
    const ctl::SetupCheck check = ctl::CheckControllerSetup(config, ro);
    if (opt.check) {
      std::string ifaces;
      for (const std::string& i : check.interfaces) ifaces += (ifaces.empty() ? "" : ",") + i;
      std::printf(
          "exo-controller: check passed: %s, method %s, cycle %u us, %zu bus(es) (%s), %zu "
          "drive(s), %zu sensor(s); nothing was opened\n",
          config.source.string().c_str(), std::string(ctl::ToString(config.method)).c_str(),
          config.period_us, check.buses, ifaces.c_str(), check.drives, check.sensors);
      return 0;
    }
    runtime = std::make_unique<ctl::ControllerRuntime>(config, ro);
  } catch (const std::exception& e) {
    std::cerr << "exo-controller: " << e.what() << '\n';
    return 2;
  }
  tool::InstallStopHandlers();
  // Lock-step: SCHED_BATCH, so that exo-sim's answers to a SYNC are taken in one wake-up
  // (docs/simulator.md "Closed-loop throughput"). Real time keeps the policy it was started
  // with (chrt -f for a real-time priority on hardware).
  if (config.pacing == ctl::Pacing::kLockStep) {
    const std::string why = tool::UseBatchScheduling();
    if (!why.empty())
      std::fprintf(stderr, "exo-controller: note: SCHED_BATCH refused (%s)\n", why.c_str());
  }

  const ctl::ExoskeletonHardware& hw = runtime->hardware();
  std::printf(
      "exo-controller: method %s, cycle %u us (%.1f Hz, %s), %d bus(es), %zu drive(s), "
      "%zu sensor(s); bus map %s\n",
      std::string(ctl::ToString(config.method)).c_str(), config.period_us,
      1e6 / static_cast<double>(config.period_us),
      std::string(ctl::ToString(config.pacing)).c_str(), hw.NumBuses(), hw.Map().drives.size(),
      hw.Map().sensors.size(), config.bus_map.string().c_str());
  std::fflush(stdout);

  ctl::MonotonicClock clock;
  const std::int64_t t0 = clock.Now();
  const auto progress = [&](std::string_view what) {
    std::printf("  [%6lld ms] %.*s\n", static_cast<long long>((clock.Now() - t0) / 1'000'000),
                static_cast<int>(what.size()), what.data());
    std::fflush(stdout);
  };
  if (!runtime->Activate(clock, progress)) {
    if (tool::StopRequested()) {
      std::fprintf(stderr, "exo-controller: interrupted by signal %d during the bring-up: %s\n",
                   tool::StopSignal(), runtime->FailureReason().c_str());
    } else {
      std::fprintf(stderr, "exo-controller: REFUSED, no drive enabled: %s\n",
                   runtime->FailureReason().c_str());
    }
    std::fprintf(stderr,
                 "exo-controller: every drive was sent disable voltage (controlword 0x0000) "
                 "with target torque 0\n");
    return 1;
  }
  std::printf(
      "exo-controller: all %zu drives in Operation enabled, %zu sensors streaming; "
      "running %s\n",
      hw.Map().drives.size(), hw.Map().sensors.size(),
      std::string(ctl::ToString(config.method)).c_str());
  std::fflush(stdout);

  runtime->Run(clock);

  if (tool::StopRequested()) {
    std::printf(
        "exo-controller: signal %d: bringing every drive to a safe state (target torque "
        "0, quick stop 0x0002, then disable voltage 0x0000)\n",
        tool::StopSignal());
  } else {
    std::printf(
        "exo-controller: run over (%s): bringing every drive to a safe state (target "
        "torque 0, quick stop 0x0002, then disable voltage 0x0000)\n",
        runtime->Summary().final_state == ctl::SupervisorState::kDisabled
            ? "the supervisor disabled the drives"
            : "duration reached");
  }
  std::fflush(stdout);
  const ctl::DeactivateResult off = runtime->Shutdown(clock);
  if (off.confirmed) {
    std::printf(
        "exo-controller: every drive disabled (statusword confirmed, %d shutdown "
        "cycles), sensors stopped (0x0C), nodes pre-operational\n",
        off.cycles);
  } else {
    std::fprintf(stderr, "exo-controller: DRIVES NOT CONFIRMED DISABLED after %d cycles: %s\n",
                 off.cycles, off.detail.c_str());
  }
  runtime->PrintSummary(stdout);
  std::fflush(stdout);
  if (!off.confirmed) return 4;
  if (runtime->Summary().first_trip_cycle != 0) return 3;
  return 0;
}
