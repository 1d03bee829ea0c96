// exo-validate: runs a controller (any command, or an external master already on the bus)
// through a matrix of faults against exo-sim and judges each requirement from the bus log
// alone. See --help and docs/safety.md "Pre-donning validation (exo-validate)".
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "exo/cli/tool_options.hpp"
#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/sdo.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exo/support/config_error.hpp"
#include "exo/support/input_files.hpp"
#include "exo/validate/judge.hpp"
#include "exo/validate/report.hpp"
#include "exo/validate/requirements.hpp"

namespace {

namespace fs = std::filesystem;
namespace val = exo::validate;
namespace hil = exo::hil;
namespace tool = exo::hil::tool;

constexpr exo::cli::ToolText kText{
    .name = "exo-validate",
    .synopsis = R"(exo-validate (--controller 'CMD' | --external) [--requirements FILE]
                    [--out DIR] [--report FILE] [--junit FILE] [--only IDS] [--can IFACE]
                    [--sim FILE] [--sim-config FILE] [--bus-map FILE] [--duration S]
                    [--quiet S] [--case-timeout S] [--no-plot])",
    .description =
        R"(Pre-donning validation. For every requirement of the requirement file (an id tracing to
docs/safety.md, a fault or master event, a scenario and the required reaction) starts exo-sim
on IFACE with the fault (--fault) and its own bus log (--log-bus), then the controller command
(through /bin/sh; it must use IFACE and pace the bus itself, e.g. exo-controller --lock-step),
sends the master event (SIGINT or SIGKILL to the command at simulated time T, counted in SYNCs
on the bus), waits until the command exits, stops exo-sim and judges the requirement from the
bus log only. For a requirement the drives must meet on their own (a master death, or a fault
with `by: drives`) it reads every drive's statusword 0x6041, position 0x6064 and velocity
0x606C by SDO from the onset until the reaction and the standstill are due, then ends the
command. With --external no command is run:
a master already on the bus (a real board, which must bring the drives up again when they boot)
paces exo-sim for --duration simulated seconds per case or until it sends no SYNC for --quiet
wall seconds, and master events are skipped.

Prints a pass/fail table (id, title, verdict, measured, bound, reason); writes the Markdown
report with one plot per case (commanded torques and joint speeds around the fault, the deadline
marked; scripts/plot_validation.py, python3-matplotlib) and, with --junit, a JUnit XML file.
Each case's files (bus.log, series.csv, plot.png, sim.err, controller.out/.err) are in
DIR/ID/.)",
    .footer =
        "exit status: 0 every requirement passed (pending ones may fail: XFAIL); 1 some failed; "
        "2 bad usage, requirement file, bus map or CAN interface.",
    .column = 22,
};

struct Options {
  std::string controller;
  bool external = false;
  fs::path requirements;
  fs::path out = "out/validate";
  fs::path report;
  fs::path junit;
  std::vector<std::string> only;
  std::string iface = "vcan0";
  fs::path sim;
  fs::path sim_config;
  fs::path bus_map;
  double duration_s = 5.0;
  double case_timeout_s = 180.0;
  double quiet_s = 3.0;
  bool plot = true;
};

std::int64_t WallUs() { return tool::WallNs() / 1000; }

/// fork + exec with stdout/stderr to files; the child gets its own process group.
pid_t Spawn(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) {
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o >= 0) dup2(o, 1);
    if (e >= 0) dup2(e, 2);
    execvp(args[0], args.data());
    std::perror(args[0]);
    _exit(127);
  }
  if (pid < 0) throw std::runtime_error("fork: cannot start " + argv[0]);
  return pid;
}

/// Waits for `pid` up to `timeout_s`; SIGKILL after that. @returns the exit status text.
std::string Reap(pid_t pid, double timeout_s) {
  int status = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0) return "?";
    if (std::chrono::steady_clock::now() > until) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return "killed after " + std::to_string(static_cast<int>(timeout_s)) + " s";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "?";
}

/// The program `command` starts ("exec CMD" through /bin/sh): its first word, looked up in PATH
/// when it has no slash. Empty when it cannot be found or run.
fs::path ProgramOf(const std::string& command) {
  std::istringstream words(command);
  std::string first;
  words >> first;
  if (first.empty()) return {};
  if (first.find('/') != std::string::npos) {
    return ::access(first.c_str(), X_OK) == 0 ? fs::path(first) : fs::path();
  }
  const char* path = std::getenv("PATH");  // NOLINT(concurrency-mt-unsafe): one thread here
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    fs::path candidate = fs::path(dir.empty() ? "." : dir) / first;
    if (::access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate)) return candidate;
  }
  return {};
}

/// Runs a --check command to its end (a dry run: it opens nothing). @returns "" when it exited
/// 0, else its standard error's last line (or how it ended).
std::string RunCheck(const std::vector<std::string>& argv) {
  const fs::path err =
      fs::temp_directory_path() / ("exo-validate-check-" + std::to_string(::getpid()) + ".err");
  const pid_t pid = Spawn(argv, "/dev/null", err);
  const std::string status = Reap(pid, 120.0);
  std::ifstream in(err);
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  std::error_code ignored;
  fs::remove(err, ignored);
  if (status == "exit 0") return {};
  return last.empty() ? status : last;
}

/// A folder that can be made (or is there) and written: the nearest existing one on the way up
/// is a folder this process may write to. @throws support::ConfigError naming `option`
void CheckOutputFolder(const fs::path& dir, std::string_view option) {
  fs::path p = fs::absolute(dir);
  while (!fs::exists(p) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  if (!fs::is_directory(p) || ::access(p.c_str(), W_OK | X_OK) != 0) {
    throw exo::support::ConfigError(std::string(option) + ": " + dir.string() + ": " + p.string() +
                                    " is not a folder that can be written");
  }
}

/// One run of exo-sim (+ the controller) shared by the requirements with the same scenario,
/// seed and fault.
struct Run {
  fs::path dir;
  hil::CandumpLog log;
  val::RunFacts facts;
  std::string problem;  ///< why the run did not happen as planned (a failure of its cases)
  double wall_s = 0;
  std::string controller_status;
};

class Runner {
 public:
  Runner(const Options& o, const hil::BusMap& map, std::int64_t period_us)
      : o_(o), map_(map), period_us_(period_us) {}

  /// `watch_ms`: for a requirement judged `by: drives`, how long to read the drives by SDO
  /// after the onset (the kill, or the fault's SYNC k0) [ms]; 0 = not such a run.
  /// `end_sync`: a fault judged on the master's commands ends once the log holds this many
  /// SYNCs (SIGINT to the command: its own shutdown follows); 0 = when the command exits.
  Run Execute(const val::Requirement& req, const fs::path& dir, double watch_ms,
              std::int64_t end_sync_case) {
    Run run;
    run.dir = dir;
    fs::create_directories(dir);
    const auto t0 = std::chrono::steady_clock::now();
    // Only what the runner needs (SYNC to count, boot-ups, SDO answers), in a large buffer: a
    // lock-step loop outruns a reader that also takes every PDO.
    hil::SocketCanOptions copt;
    copt.rcvbuf = std::size_t{4} << 20;
    hil::SocketCanChannel ch(o_.iface, copt);
    constexpr std::uint32_t kFlags = hil::CanFilter::kFilterEff | hil::CanFilter::kFilterRtr;
    const std::vector<hil::CanFilter> filters{hil::CanFilter::Exact(0x080),
                                              {0x700, 0x780 | kFlags, false},
                                              {0x580, 0x780 | kFlags, false}};
    ch.SetFilters(filters);
    std::vector<std::string> sim_args{o_.sim.string(),
                                      "--config",
                                      o_.sim_config.string(),
                                      "--scenario",
                                      req.scenario,
                                      "--can",
                                      o_.iface,
                                      "--seed",
                                      std::to_string(req.seed),
                                      "--log-bus",
                                      (dir / "bus.log").string()};
    if (req.fault) {
      sim_args.emplace_back("--fault");
      sim_args.push_back(req.fault->spec);
    }
    const pid_t sim = Spawn(sim_args, dir / "sim.out", dir / "sim.err");
    // exo-sim builds its scene first (seconds under User-Mode Linux): wait for every drive's
    // boot-up frame.
    std::set<std::uint32_t> booted;
    const auto boot_until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    hil::ReceivedFrame rx;
    while (booted.size() < map_.drives.size() && std::chrono::steady_clock::now() < boot_until) {
      if (waitpid(sim, nullptr, WNOHANG) == sim) break;
      ch.Wait(std::chrono::milliseconds(50));
      while (ch.Receive(rx)) {
        if (rx.frame.id >= 0x701 && rx.frame.id <= 0x77F && rx.frame.len == 1 &&
            rx.frame.data[0] == 0) {
          booted.insert(rx.frame.id);
        }
      }
    }
    if (booted.size() < map_.drives.size()) {
      run.problem = "exo-sim did not boot its drives (" + std::to_string(booted.size()) + "/" +
                    std::to_string(map_.drives.size()) + "; see " + (dir / "sim.err").string() +
                    ")";
      kill(sim, SIGINT);
      Reap(sim, 20);
      return run;
    }
    pid_t ctl = -1;
    if (!o_.external) {
      ctl = Spawn({"/bin/sh", "-c", "exec " + o_.controller}, dir / "controller.out",
                  dir / "controller.err");
    }
    const std::int64_t event_sync =
        req.master ? std::llround(req.master_at_s * 1e6 / static_cast<double>(period_us_)) + 1 : -1;
    // A fault the drives must react to on their own: read them from SYNC k0 on, then end the
    // master (what it does afterwards is not judged; a master waiting for frames that never
    // come would otherwise run for minutes).
    const std::int64_t watch_sync =
        req.fault && watch_ms > 0
            ? std::llround(req.fault->start_s * 1e6 / static_cast<double>(period_us_)) + 1
            : -1;
    const std::int64_t end_sync =
        std::llround(o_.duration_s * 1e6 / static_cast<double>(period_us_)) + 1;
    std::int64_t syncs = 0;
    bool controller_done = false;
    bool ended = false;  // SIGINT sent at end_sync_case
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o_.case_timeout_s);
    auto last_sync = std::chrono::steady_clock::now();
    while (true) {
      ch.Wait(std::chrono::milliseconds(20));
      while (ch.Receive(rx)) {
        if (!rx.frame.error && rx.frame.id == 0x080) {
          ++syncs;
          last_sync = std::chrono::steady_clock::now();
        }
      }
      if (ctl > 0) {
        int status = 0;
        if (waitpid(ctl, &status, WNOHANG) == ctl) {
          controller_done = true;
          run.controller_status = WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                                    : "signal " + std::to_string(WTERMSIG(status));
          break;
        }
      }
      if (req.master && !run.facts.master_event_stamp_us && syncs >= event_sync && ctl > 0) {
        if (*req.master == val::MasterEvent::kSigint) {
          run.facts.master_event_stamp_us = WallUs();
          kill(ctl, SIGINT);
        } else {
          // The death is when the process is gone, not when the signal was sent: a cycle it
          // was in the middle of may still put its RPDOs on the bus in between (the judge saw
          // those as RPDOs "after the master died", now and then under User-Mode Linux).
          kill(ctl, SIGKILL);
          int status = 0;
          waitpid(ctl, &status, 0);  // SIGKILL cannot be caught: returns as it is gone
          run.facts.master_event_stamp_us = WallUs();
          controller_done = true;
          run.controller_status = "killed (SIGKILL) at SYNC " + std::to_string(syncs);
          WatchDrives(ch, watch_ms);
          break;
        }
      }
      if (end_sync_case > 0 && syncs >= end_sync_case && ctl > 0 && !ended) {
        // Everything judged is in the log: the command's own shutdown ends the case.
        kill(ctl, SIGINT);
        ended = true;
      }
      if (watch_sync > 0 && syncs >= watch_sync) {
        WatchDrives(ch, watch_ms);
        if (ctl > 0) {
          kill(ctl, SIGKILL);
          Reap(ctl, 10);
          controller_done = true;
          run.controller_status = "ended by exo-validate (SIGKILL) after reading the drives for " +
                                  std::to_string(static_cast<int>(watch_ms)) + " ms";
        }
        break;
      }
      // An external master ends the case after --duration, or when it stops sending SYNC (a
      // trip that ends its run): what it sent until then is judged.
      if (o_.external &&
          (syncs >= end_sync || (syncs > 0 && std::chrono::steady_clock::now() - last_sync >
                                                  std::chrono::duration<double>(o_.quiet_s)))) {
        break;
      }
      if (std::chrono::steady_clock::now() > until) {
        run.problem = "the run did not end within " +
                      std::to_string(static_cast<int>(o_.case_timeout_s)) + " s (--case-timeout)";
        break;
      }
    }
    if (req.master && !run.facts.master_event_stamp_us && run.problem.empty()) {
      run.problem = "the controller ended at SYNC " + std::to_string(syncs) +
                    " before the master event (SYNC " + std::to_string(event_sync) + ")";
    }
    if (ctl > 0 && !controller_done) {
      kill(ctl, SIGKILL);
      run.controller_status = Reap(ctl, 10);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    kill(sim, SIGINT);
    const std::string sim_status = Reap(sim, 30);
    run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    try {
      run.log = hil::ReadCandumpLog(dir / "bus.log", hil::CorruptLine::kSkip);
    } catch (const std::exception& e) {
      run.problem = e.what();
    }
    std::ofstream(dir / "run.txt")
        << "controller: " << run.controller_status << "\nexo-sim: " << sim_status
        << "\nSYNCs seen: " << syncs << "\n";
    return run;
  }

 private:
  /// From now for `watch_ms`: reads every drive's statusword 0x6041, position actual 0x6064
  /// and velocity actual 0x606C by SDO, all drives at once, one sweep every kSweep (the answers
  /// land in exo-sim's bus log: the judge's time to standstill and excursion).
  void WatchDrives(hil::SocketCanChannel& ch, double watch_ms) {
    constexpr auto kSweep = std::chrono::milliseconds(50);
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double, std::milli>(watch_ms);
    hil::canopen::ChannelSink sink(ch);
    std::vector<std::unique_ptr<hil::canopen::SdoClient>> clients;
    for (const hil::DriveEntry& d : map_.drives) {
      clients.push_back(std::make_unique<hil::canopen::SdoClient>(d.node, sink, 8, 1'000'000'000));
    }
    hil::ReceivedFrame rx;
    bool last = false;
    while (!last) {
      const auto sweep = std::chrono::steady_clock::now();
      last = sweep >= until;  // one sweep at (or after) the end
      for (const std::uint16_t index :
           {std::uint16_t{0x6041}, std::uint16_t{0x6064}, std::uint16_t{0x606C}}) {
        for (auto& c : clients) {
          c->Reset();
          c->StartUpload(index, 0, tool::MonotonicNs());
        }
        while (
            std::any_of(clients.begin(), clients.end(), [](const auto& c) { return c->Busy(); })) {
          ch.Wait(std::chrono::milliseconds(5));
          const std::int64_t now = tool::MonotonicNs();
          while (ch.Receive(rx)) {
            for (auto& c : clients) c->HandleFrame(rx.frame, now);
          }
          for (auto& c : clients) c->Poll(now);
        }
      }
      while (!last && std::chrono::steady_clock::now() < sweep + kSweep) {
        ch.Wait(std::chrono::milliseconds(10));
        while (ch.Receive(rx)) {
        }
      }
    }
  }

  const Options& o_;
  const hil::BusMap& map_;
  std::int64_t period_us_;
};

fs::path PlotScript() {
  // config/ and scripts/ are siblings both in the source tree and installed
  // (PREFIX/share/exohil/{config,scripts}).
  return tool::ConfigDir().parent_path() / "scripts" / "plot_validation.py";
}

}  // namespace

namespace {

int Main(int argc, char** argv) {
  Options o;
  const fs::path cfg = tool::ConfigDir();
  o.requirements = cfg / "validation" / "default.yaml";
  o.sim_config = cfg / "sim.yaml";
  o.bus_map = cfg / "can" / "bus_map.yaml";
  {
    const fs::path self = fs::path(argv[0]).parent_path();
    o.sim = fs::exists(self / "exo-sim") ? self / "exo-sim" : fs::path(EXO_VALIDATE_DEFAULT_SIM);
  }
  std::string only;
  val::RequirementSet set;
  hil::BusMap map;
  try {
    const std::unique_ptr<CLI::App> app = exo::cli::MakeApp(kText);
    auto* ctl = app->add_option("--controller", o.controller,
                                "the controller command (run by /bin/sh), e.g.\n"
                                "'exo-controller --can vcan0 --lock-step --cycles 100000'")
                    ->type_name("'CMD'");
    auto* ext = app->add_flag("--external", o.external,
                              "no command: a master already on the bus paces exo-sim");
    ctl->excludes(ext);
    app->add_option("--requirements", o.requirements,
                    "the requirement file; default: config/validation/default.yaml")
        ->type_name("FILE");
    app->add_option("--out", o.out, "folder of the cases' files; default: out/validate")
        ->type_name("DIR");
    app->add_option("--report", o.report, "the Markdown report; default: DIR/report.md")
        ->type_name("FILE");
    app->add_option("--junit", o.junit, "a JUnit XML file for CI")->type_name("FILE");
    app->add_option("--only", only, "only these requirement ids (comma-separated)")
        ->type_name("IDS");
    app->add_option("--can", o.iface, "the bus interface; default: vcan0")->type_name("IFACE");
    app->add_option("--sim", o.sim, "the exo-sim binary; default: the one built or installed")
        ->type_name("FILE");
    app->add_option("--sim-config", o.sim_config,
                    "exo-sim's configuration; default: config/sim.yaml")
        ->type_name("FILE");
    app->add_option("--bus-map", o.bus_map, "the bus map; default: config/can/bus_map.yaml")
        ->type_name("FILE");
    app->add_option("--duration", o.duration_s, "--external: simulated seconds per case; default 5")
        ->type_name("S")
        ->transform(exo::cli::NumberIn(0.1, 3600));
    app->add_option("--case-timeout", o.case_timeout_s, "wall seconds a case may take; default 180")
        ->type_name("S")
        ->transform(exo::cli::NumberIn(1, 36000));
    app->add_option("--quiet", o.quiet_s,
                    "--external: a case ends when no SYNC came for S wall seconds; default 3")
        ->type_name("S")
        ->transform(exo::cli::NumberIn(0.1, 3600));
    bool no_plot = false;
    app->add_flag("--no-plot", no_plot, "no plots (no python3-matplotlib)");
    if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
    o.plot = !no_plot;
    if (o.controller.empty() && !o.external) {
      std::cerr << "exo-validate: expected --controller 'CMD' or --external (--help)\n";
      return 2;
    }
    set = val::LoadRequirements(o.requirements);
    map = hil::LoadBusMap(o.bus_map);
  } catch (const std::exception& e) {
    std::cerr << "exo-validate: " << e.what() << '\n';
    return 2;
  }
  if (o.report.empty()) o.report = o.out / "report.md";
  std::set<std::string> wanted;
  {
    std::stringstream ss(only);
    std::string id;
    while (std::getline(ss, id, ',')) {
      if (!id.empty()) wanted.insert(id);
    }
  }
  for (const std::string& id : wanted) {
    bool found = false;
    for (const val::Requirement& r : set.requirements) found = found || r.id == id;
    if (!found) {
      std::cerr << "exo-validate: --only: '" << id << "' is not a requirement of "
                << o.requirements.string() << '\n';
      return 2;
    }
  }
  // Everything checked before exo-sim or the controller starts (docs/architecture.md "Bad
  // input"): the output paths, both programs, every selected case through `exo-sim --check`
  // (scenario, fault and its target, configuration), and an exo-controller command through its
  // own --check.
  std::signal(SIGPIPE, SIG_IGN);
  try {
    CheckOutputFolder(o.out, "--out");
    if (fs::exists(o.report.parent_path())) exo::support::CheckOutputFile(o.report, "--report");
    if (!o.junit.empty()) exo::support::CheckOutputFile(o.junit, "--junit");
    if (::access(o.sim.c_str(), X_OK) != 0 || fs::is_directory(o.sim)) {
      throw std::runtime_error("--sim: " + o.sim.string() + ": not an executable program");
    }
    if (!o.external) {
      const fs::path program = ProgramOf(o.controller);
      if (program.empty()) {
        throw std::runtime_error("--controller: '" + o.controller +
                                 "': its program cannot be found or run");
      }
      if (program.filename() == "exo-controller") {
        const std::string why = RunCheck({"/bin/sh", "-c", "exec " + o.controller + " --check"});
        if (!why.empty()) throw std::runtime_error("--controller: '" + o.controller + "': " + why);
      }
    }
    std::set<std::vector<std::string>> checked;
    for (const val::Requirement& req : set.requirements) {
      if (!wanted.empty() && !wanted.contains(req.id)) continue;
      std::vector<std::string> args{o.sim.string(), "--check",
                                    "--config",     o.sim_config.string(),
                                    "--scenario",   req.scenario,
                                    "--can",        o.iface,
                                    "--seed",       std::to_string(req.seed)};
      if (req.fault) {
        args.emplace_back("--fault");
        args.push_back(req.fault->spec);
      }
      if (!checked.insert(args).second) continue;
      const std::string why = RunCheck(args);
      if (!why.empty()) throw std::runtime_error(req.id + ": exo-sim refuses the case: " + why);
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-validate: " << e.what() << '\n';
    return 2;
  }
  fs::create_directories(o.out);
  Runner runner(o, map, set.cycle_period_us);
  std::map<std::string, Run> runs;  // by scenario, seed and fault: shared runs
  std::vector<val::CaseResult> results;
  const double period_s = static_cast<double>(set.cycle_period_us) * 1e-6;
  const fs::path script = PlotScript();
  for (const val::Requirement& req : set.requirements) {
    if (!wanted.empty() && !wanted.contains(req.id)) continue;
    val::CaseResult c;
    c.requirement = req;
    c.run_dir = req.id;
    if (req.master && o.external) {
      c.verdict.outcome = val::Outcome::kSkipped;
      c.verdict.reason = "a master event needs --controller (the external master is not ours)";
      results.push_back(c);
      continue;
    }
    const std::string key = req.scenario + "|" + std::to_string(req.seed) + "|" +
                            (req.fault ? req.fault->spec
                                       : std::string(val::ToString(*req.master)) + "@" +
                                             std::to_string(req.master_at_s));
    if (!runs.contains(key)) {
      // The requirements sharing this run that the drives must meet: read them that long.
      double watch_ms = 0;
      std::int64_t end_sync_case = 0;
      for (const val::Requirement& r : set.requirements) {
        const bool same = r.scenario == req.scenario && r.seed == req.seed &&
                          (r.fault ? req.fault && r.fault->spec == req.fault->spec
                                   : r.master == req.master && r.master_at_s == req.master_at_s);
        if (same && r.reaction.by == val::ReactionBy::kDrives) {
          watch_ms = std::max(watch_ms, val::DriveWatchMs(r.reaction) + 500);
        }
        if (same && r.fault && r.reaction.by == val::ReactionBy::kMaster) {
          end_sync_case = std::max(end_sync_case, val::CaseEndSync(r, set.cycle_period_us));
        }
      }
      std::cerr << "exo-validate: " << req.id << ": running " << req.scenario << " with "
                << (req.fault ? req.fault->spec : key.substr(key.rfind('|') + 1)) << '\n';
      try {
        runs.emplace(key, runner.Execute(req, o.out / req.id, watch_ms, end_sync_case));
      } catch (const std::exception& e) {
        std::cerr << "exo-validate: " << e.what() << '\n';
        return 2;
      }
    } else {
      c.run_dir = runs.at(key).dir.filename().string();
    }
    const Run& run = runs.at(key);
    c.wall_s = run.wall_s;
    try {
      c.verdict = val::Judge(req, run.log.records, run.facts, map, set.cycle_period_us);
    } catch (const std::exception& e) {
      std::cerr << "exo-validate: " << e.what() << '\n';
      return 2;
    }
    if (!run.problem.empty()) {
      c.verdict.failures.insert(c.verdict.failures.begin(), run.problem);
      c.verdict.reason = run.problem;
      c.verdict.outcome = req.pending.empty() ? val::Outcome::kFail : val::Outcome::kExpectedFail;
    }
    const fs::path dir = o.out / c.run_dir;
    const std::int64_t from = std::max<std::int64_t>(1, c.verdict.onset_sync - 40);
    const std::int64_t to = std::max(c.verdict.deadline_sync, c.verdict.reaction_sync) + 80;
    const std::string csv_name = c.run_dir == req.id ? "series.csv" : req.id + "-series.csv";
    {
      std::ofstream csv(dir / csv_name);
      if (c.verdict.drives.empty()) {
        val::WriteSeriesCsv(csv, val::ExtractSeries(run.log.records, map, from, to), period_s,
                            c.verdict, req);
      } else {  // the drives on their own: what they did after the onset, by the clock
        val::WriteDrivesCsv(csv, c.verdict, req);
      }
    }
    if (o.plot && c.verdict.onset_sync > 0) {
      const std::string png = c.run_dir == req.id ? "plot.png" : req.id + "-plot.png";
      const pid_t p = Spawn({"/usr/bin/python3", script.string(), (dir / csv_name).string(),
                             (dir / png).string(), req.id + ": " + req.title},
                            dir / "plot.out", dir / "plot.err");
      if (Reap(p, 120) == "exit 0") c.plot = png;
    }
    std::cerr << "exo-validate: " << req.id << ": " << val::ToString(c.verdict.outcome)
              << (c.verdict.reason.empty() ? "" : ": " + c.verdict.reason) << '\n';
    results.push_back(c);
  }
  std::string command = o.external ? "--external" : "--controller '" + o.controller + "'";
  val::WriteTable(std::cout, results);
  {
    std::ofstream md(o.report);
    // Paths in the report are relative to its folder; the cases are in --out.
    std::vector<val::CaseResult> rel = results;
    const fs::path base = fs::absolute(o.report).parent_path();
    for (val::CaseResult& c : rel) {
      c.run_dir = fs::relative(fs::absolute(o.out / c.run_dir), base).string();
    }
    val::WriteMarkdown(md, rel, o.requirements.string(), "exo-validate " + command);
    if (!md) {
      std::cerr << "exo-validate: " << o.report.string() << ": cannot write the report\n";
      return 2;
    }
  }
  if (!o.junit.empty()) {
    std::ofstream x(o.junit);
    val::WriteJUnit(x, results, "exo-validate " + o.requirements.filename().string());
    if (!x) {
      std::cerr << "exo-validate: " << o.junit.string() << ": cannot write the JUnit file\n";
      return 2;
    }
  }
  std::cout << "exo-validate: report " << o.report.string()
            << (o.junit.empty() ? "" : ", JUnit " + o.junit.string()) << '\n';
  return val::ExitStatus(results);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {
    // A file that cannot be written, a process that cannot be started: not a verdict.
    std::cerr << "exo-validate: " << e.what() << '\n';
    return 2;
  } catch (...) {
    std::cerr << "exo-validate: unknown error\n";
    return 2;
  }
}
