// exo-sim: the Bullet physics server that is the hardware on the bus. The exoskeleton, one
// subject's arm inside it and the three straps, and every drive and sensor of the bus map on
// SocketCAN, driven by the master's SYNC. See --help and docs/simulator.md.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "exo/cli/tool_options.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "exo/sim/devices/sim_session.hpp"
#include "exo/sim/devices/sim_state.hpp"
#include "exo/support/input_files.hpp"

namespace {

using exo::hil::tool::MonotonicNs;
namespace dev = exo::sim::devices;

constexpr exo::cli::ToolText kText{
    .name = "exo-sim",
    .synopsis = R"(exo-sim --scenario NAME [--config FILE] [--subject N] [--can IFACE[,IFACE...]]
               [--log-truth FILE] [--log-bus FILE] [--seed N] [--trial-seed N]
               [--unstrapped] [--duration S] [--fault SPEC]...
               [--scheduling batch|normal] [--master-loss-periods N]
               [--hardware JOINT]...
               [--load-state FILE] [--save-state FILE [--save-state-at S]] [--check])",
    .description =
        R"(Simulates the exoskeleton, subject N's arm inside it and the three straps (Bullet, double
precision), and emulates every device of the bus map on SocketCAN: the CiA 402 drives (object
dictionaries from their EDS, heartbeats, EMCY, the CiA 402 state machine, 0x6007 reactions) and
the Robotous RFT force/torque sensors. The simulated person performs the scenario's task.

Time is the master's SYNC: on SYNC k every drive latches its RPDO and sends its TPDOs, the
sensors send their readings, then the physics advances one cycle period (config
cycle_period_us). With several buses the physics steps when SYNC k has arrived on every bus.
Lock-step or real-time pacing is the master's choice; exo-sim follows either. When no SYNC
comes for master_loss_periods cycle periods (the master died or hangs), the physics goes on in
real time on exo-sim's own clock, so the drives' own reactions act on a moving arm; no TPDO is
sent without SYNC (docs/simulator.md "Master loss").

Every second (report.period_s) stderr shows each bus's load against its bitrate (worst-case
bit stuffing), the cycles and the real-time factor.

Before any interface is opened, everything the run reads is loaded and checked (configuration,
bus map, EDS, URDF, subject, scenario, faults and their targets, a saved state, the interfaces'
count, output paths); --check does only that and exits.)",
    .footer =
        R"(exit status: 0 stopped by signal or --duration (every log flushed; --check: all checked); 2 bad usage, configuration
or scenario (the message names the file and key); 1 runtime error.)",
    .column = 22,
};

/// A raw CAN socket that only sends error frames (CAN_ERR_FLAG): a SocketCanChannel refuses
/// them, and the kernel passes them to every other socket on the interface whose error mask
/// has the class, as it would a controller's report (vcan included).
class ErrorFrameSocket {
 public:
  explicit ErrorFrameSocket(const std::string& iface) {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd_ < 0)
      throw std::runtime_error("error-frame socket: " + std::generic_category().message(errno));
    ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0);  // receive nothing
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(::if_nametoindex(iface.c_str()));
    if (addr.can_ifindex == 0 ||
        ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {  // NOLINT
      const std::string why = std::generic_category().message(errno);
      ::close(fd_);
      throw std::runtime_error("error-frame socket on " + iface + ": " + why);
    }
  }
  ~ErrorFrameSocket() { ::close(fd_); }
  ErrorFrameSocket(const ErrorFrameSocket&) = delete;
  ErrorFrameSocket& operator=(const ErrorFrameSocket&) = delete;
  bool Send(const exo::hil::CanFrame& f) const noexcept {
    can_frame cf{};
    cf.can_id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
    cf.len = CAN_ERR_DLC;
    std::memcpy(cf.data, f.data.data(), CAN_ERR_DLC);
    return ::write(fd_, &cf, sizeof cf) == static_cast<ssize_t>(sizeof cf);
  }

 private:
  int fd_ = -1;
};

struct Options {
  std::filesystem::path config;
  std::filesystem::path bus_log;
  dev::SessionOptions session;
  std::vector<std::string> ifaces;
  double duration_s = -1.0;
  bool batch_scheduling = true;
  std::filesystem::path load_state;   ///< start from this saved state (empty: power-on)
  std::filesystem::path save_state;   ///< write the state here (empty: none)
  double save_state_at_s = -1.0;      ///< at this simulated time [s]; < 0: at the end of the run
  int master_loss_periods = -1;       ///< overrides the configuration's when >= 0
  std::vector<std::string> hardware;  ///< drives played by hardware, added to the configuration's
  bool check = false;                 ///< check everything, open nothing, exit
};

/// The options of `o` on `app`; o's members hold the defaults.
void AddOptions(CLI::App& app, Options& o, std::vector<std::string>& faults) {
  namespace cli = exo::cli;
  app.add_option("--scenario", o.session.scenario,
                 "scenario, e.g. elbow_flexion@1.5 (docs/scenarios.md); required")
      ->type_name("NAME")
      ->required();
  app.add_option("--config", o.config, "simulator configuration; default: config/sim.yaml")
      ->type_name("FILE");
  app.add_option("--subject", o.session.subject,
                 "subject id of config/subjects.yaml; default: the scenario's")
      ->type_name("N")
      ->transform(cli::IntegerIn(1, INT_MAX));
  cli::AddInterfaceList(app, "--can", o.ifaces,
                        "interfaces of the bus map's buses, in the map's order, comma separated;\n"
                        "default: the buses' names (vcan0, ...)");
  app.add_option("--log-truth", o.session.truth_path,
                 "write the ground truth, one row per SYNC (docs/simulator.md)")
      ->type_name("FILE");
  app.add_option("--log-bus", o.bus_log,
                 "write the candump -l log of every frame on the buses, the simulator's own\n"
                 "included, with the kernel's timestamps: the lines candump would write\n"
                 "(no candump process needed)")
      ->type_name("FILE");
  app.add_option_function<std::uint64_t>(
         "--seed", [&o](std::uint64_t seed) { o.session.seed = seed; },
         "sensor noise seed; default: the configuration's sensors.seed")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, INT64_MAX));
  app.add_option_function<std::uint64_t>(
         "--trial-seed", [&o](std::uint64_t seed) { o.session.trial_seed = seed; },
         "this trial's own variation, drawn reproducibly from N (config trial:): per\n"
         "cuff (UA, FA, HA) a donning offset (normal per axis, truncated at 2 SD;\n"
         "default SD 5 mm, 3 deg) added to the strap's offset and a strap tightness\n"
         "(uniform, default 0.7..1.3) times its stiffness and damping; and the\n"
         "person's signal-dependent motor noise, RMS (0.05 N m + 0.05 |tau|) per joint\n"
         "(band 0.5..5 Hz). In the truth's header; default: nominal donning, no noise")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, INT64_MAX));
  app.add_flag("--unstrapped", o.session.unstrapped,
               "the person without the exoskeleton: the straps carry no load (zero stiffness\n"
               "and damping); the drives and sensors still answer on the bus");
  app.add_option("--duration", o.duration_s,
                 "exit after S seconds; default: run until SIGINT / SIGTERM")
      ->type_name("S")
      ->transform(cli::NumberIn(1e-6, 1e9));
  app.add_option("--load-state", o.load_state,
                 "start the physics, the person and the sensor noise from a state saved by\n"
                 "--save-state (same configuration, scenario, subject, seed, --trial-seed and\n"
                 "--unstrapped); the devices start at power-on and the master brings them\n"
                 "up again (docs/simulator.md \"Saved states\")")
      ->type_name("FILE");
  auto* save = app.add_option("--save-state", o.save_state,
                              "write the simulator's state (exact; --load-state reads it) at the\n"
                              "end of the run, or at --save-state-at")
                   ->type_name("FILE");
  app.add_option("--save-state-at", o.save_state_at_s,
                 "write --save-state at the first cycle whose simulated time is >= S seconds")
      ->type_name("S")
      ->transform(cli::NumberIn(0.0, 1e9))
      ->needs(save);
  cli::Repeatable(app.add_option("--hardware", o.hardware,
                                 "a drive of the bus map that a real drive on the bus plays\n"
                                 "(joint name or node id; repeatable; added to the\n"
                                 "configuration's hardware_drives): not emulated, its joint\n"
                                 "follows that drive's TPDOs (docs/simulator.md \"Mixed HIL\")"))
      ->type_name("JOINT");
  app.add_flag("--check", o.check,
               "load and check everything the run would use (configuration, bus map, EDS,\n"
               "URDF, scenario, faults, saved state, output paths), open nothing, exit\n"
               "(no CAN needed)");
  app.add_option("--master-loss-periods", o.master_loss_periods,
                 "cycle periods without SYNC after which the physics runs on its own clock\n"
                 "(real time; config master_loss_periods, default 16); 0 = always wait for SYNC")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, 100000));
  app.add_option_function<std::string>(
         "--scheduling", [&o](const std::string& p) { o.batch_scheduling = p == "batch"; },
         "batch (default): SCHED_BATCH, so the master's frames of a cycle are taken\n"
         "in one wake-up instead of preempting it after the first (lock-step speed);\n"
         "normal: the default policy (real-time pacing on a loaded machine)")
      ->type_name("P")
      ->check(cli::OneOf({"batch", "normal"}));
  cli::Repeatable(
      app.add_option("--fault", faults,
                     "inject a fault (repeatable; added to the configuration's `faults`):\n"
                     "KIND[=CODE]:TARGET@START[+DURATION], START and DURATION in simulated\n"
                     "seconds (SYNC count x cycle period; no DURATION: to the end). KIND:\n"
                     "  emcy[=CODE]   drive fault: EMCY CODE (default 0x1000) + Fault; fault\n"
                     "                resets refused until DURATION is over\n"
                     "  drive_silent  the drive sends nothing (TPDO, heartbeat, EMCY, SDO)\n"
                     "  no_tpdo       the drive's TPDOs are not sent\n"
                     "  no_heartbeat  the drive's heartbeats are not sent\n"
                     "  rpdo_loss     the drive's RPDOs are dropped before it (its 0x1400:5\n"
                     "                deadline then trips its 0x6007 reaction); on a bus:\n"
                     "                every drive of it (a master sending SYNC but no RPDO)\n"
                     "  tpdo_delay[=CYCLES]  the drive's TPDOs of SYNC k go out after SYNC\n"
                     "                k + CYCLES (1..16, default 1)\n"
                     "  tpdo_duplicate  every TPDO of the drive twice\n"
                     "  tpdo_length=N   the drive's TPDOs with DLC N (0..8; zero-padded or cut)\n"
                     "  drive_reboot  the drive resets: boot-up 0x700+n #00, power-on\n"
                     "                dictionary, pre-operational, Switch on disabled (no\n"
                     "                DURATION)\n"
                     "  hard_stop=NM  a constant torque NM [N m] on the exoskeleton joint (+:\n"
                     "                towards its upper limit): drives it into its hard stop\n"
                     "  jerk=NM       the person's rectangular torque pulse NM [N m] at the arm\n"
                     "                joint of the drive's joint (EL2: elbow), DURATION default\n"
                     "                0.1 s\n"
                     "  sensor_silent / sensor_stuck (same bytes again) / sensor_saturated\n"
                     "                (range limit, overload flags) / sensor_garbage\n"
                     "                (values beyond the range, flags clear)\n"
                     "  sensor_drift=N_PER_S  the force axes' bias grows N_PER_S N per second\n"
                     "  sensor_swap=OTHER  the sensor and sensor OTHER answer with each\n"
                     "                other's CAN ids (a swapped cable pair); @0: from\n"
                     "                power-on, so the bring-up's identity read sees it\n"
                     "  bus_warning / bus_passive / bus_off   error frames on the bus (bus_off:\n"
                     "                the bus's devices are mute until the restart frame)\n"
                     "  sync_loss     the bus's devices get no SYNC (the master's other frames\n"
                     "                still come); the physics then runs on its own clock\n"
                     "TARGET: drive joint or node id (EL2, 6), sensor (UA), bus (vcan0).\n"
                     "e.g. --fault emcy=0x2310:EL2@2.5 --fault sensor_stuck:UA@3+1"))
      ->type_name("SPEC")
      ->check(cli::Checked([](const std::string& text) { (void)dev::ParseFaultSpec(text); }));
}

void Report(dev::SimSession& s, double wall_s, double window_s, std::uint64_t cycles_in_window,
            double sim_in_window) {
  dev::SimBus& bus = s.bus();
  const std::int64_t now = MonotonicNs();
  for (std::size_t b = 0; b < bus.num_buses(); ++b) {
    const dev::BusLoadWindow w = bus.load(b).Roll(now);
    const double secs = static_cast<double>(w.duration_ns) * 1e-9;
    std::fprintf(stderr,
                 "exo-sim: [%7.1f s] %s: load %5.1f %% of %" PRIu32
                 " bit/s (worst-case stuffing; %5.1f %% nominal), %.0f frames/s\n",
                 wall_s, std::string(bus.channel(b).Name()).c_str(),
                 100.0 * w.WorstCaseLoad(bus.bitrate(b)), bus.bitrate(b),
                 secs > 0 ? 100.0 * static_cast<double>(w.nominal_bits) /
                                (static_cast<double>(bus.bitrate(b)) * secs)
                          : 0.0,
                 secs > 0 ? static_cast<double>(w.frames) / secs : 0.0);
  }
  std::fprintf(stderr,
               "exo-sim: [%7.1f s] cycles %" PRIu64
               " (%.1f/s), simulated %.3f s, real-time factor "
               "%.2f\n",
               wall_s, bus.stats().cycles, static_cast<double>(cycles_in_window) / window_s,
               s.world().time_s(), sim_in_window / window_s);
  // What the physics is doing now: drives enabled, the true strap forces, the person's task.
  std::size_t enabled = 0;
  for (std::size_t i = 0; i < bus.num_drives(); ++i) {
    if (bus.drive(i).state() == exo::hil::cia402::State::kOperationEnabled) ++enabled;
  }
  std::fprintf(stderr, "exo-sim: [%7.1f s] drives enabled %zu/%zu; true strap force", wall_s,
               enabled, bus.num_drives());
  const exo::sim::SimWorld& w = s.world();
  for (int i = 0; i < w.num_straps(); ++i) {
    std::fprintf(stderr, " %s %.1f N", w.strap(i).params().name.c_str(),
                 w.strap(i).state().force.length());
  }
  if (w.num_straps() == 0) std::fprintf(stderr, " (no arm)");
  if (s.human() != nullptr) {
    std::fprintf(stderr, "; scenario %s%s", s.scenario().name.c_str(),
                 s.human()->Finished(w.time_s()) ? " (complete)" : "");
  }
  std::fprintf(stderr, "\n");
}

/// Everything a run of `opt` with `config` reads, loaded and checked without opening an
/// interface or writing a file (docs/architecture.md "Bad input"): the output paths, a session
/// over in-process buses (bus map, EDS, URDF, subject, scenario, faults and their targets,
/// hardware drives), the saved state against it, and one interface per bus. Returns the line
/// --check prints. @throws what the run would throw at start
std::string CheckSetup(const dev::SimConfig& config, const Options& opt) {
  if (!opt.session.truth_path.empty()) {
    exo::support::CheckOutputFile(opt.session.truth_path, "--log-truth");
  }
  if (!opt.bus_log.empty()) exo::support::CheckOutputFile(opt.bus_log, "--log-bus");
  if (!opt.save_state.empty()) exo::support::CheckOutputFile(opt.save_state, "--save-state");
  dev::SessionOptions dry = opt.session;
  dry.truth_path.clear();  // nothing is written
  // Bus faults need somewhere to put their error frames; the check sends none.
  dry.error_frames = [](std::size_t, const exo::hil::CanFrame&) { return true; };
  std::vector<std::unique_ptr<exo::hil::VirtualBus>> buses;  // outlive the session's channels
  const dev::ChannelOpener offline = [&](const exo::hil::BusEntry& b) {
    buses.push_back(std::make_unique<exo::hil::VirtualBus>(b.name));
    return std::unique_ptr<exo::hil::CanChannel>(buses.back()->Open());
  };
  dev::SimSession session(config, dry, offline);
  if (!opt.load_state.empty()) session.SetState(dev::LoadSimState(opt.load_state));
  const std::size_t bus_count = session.bus_map().buses.size();
  if (!opt.ifaces.empty() && opt.ifaces.size() != bus_count) {
    throw std::invalid_argument("--can: " + std::to_string(opt.ifaces.size()) +
                                " interfaces for the bus map's " + std::to_string(bus_count) +
                                " buses (" + config.bus_map.string() + ")");
  }
  std::string ifaces;
  for (std::size_t b = 0; b < bus_count; ++b) {
    ifaces += (b == 0 ? "" : ",");
    ifaces += opt.ifaces.empty() ? session.bus_map().buses[b].name : opt.ifaces[b];
  }
  return "scenario " + session.scenario().name + ", subject " + std::to_string(session.subject()) +
         ", " + std::to_string(session.bus().num_drives()) + " drive(s), " +
         std::to_string(session.bus().num_sensors()) + " sensor(s) on " +
         std::to_string(bus_count) + " bus(es) (" + ifaces + "), " +
         std::to_string(session.bus().faults().size()) + " fault(s) scheduled";
}

/// The whole tool; main() turns an exception that escapes it into a message and exit code 1.
int Run(int argc, char** argv) {
  Options opt;
  opt.config = exo::hil::tool::ConfigDir() / "sim.yaml";
  std::vector<std::string> faults;
  const std::unique_ptr<CLI::App> app = exo::cli::MakeApp(kText);
  AddOptions(*app, opt, faults);
  if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
  for (const std::string& f : faults) opt.session.faults.push_back(dev::ParseFaultSpec(f));
  dev::SimConfig config;
  try {
    config = dev::LoadSimConfig(opt.config);
  } catch (const std::exception& e) {
    std::cerr << "exo-sim: " << e.what() << '\n';
    return 2;
  }
  if (opt.master_loss_periods >= 0) config.master_loss_periods = opt.master_loss_periods;
  for (const std::string& h : opt.hardware) config.hardware_drives.push_back(h);
  try {
    const std::string checked = CheckSetup(config, opt);
    if (opt.check) {
      std::fprintf(stderr, "exo-sim: check passed: %s, %s; nothing was opened\n",
                   opt.config.c_str(), checked.c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-sim: " << e.what() << '\n';
    return 2;
  }

  boost::asio::io_context io;
  exo::hil::SocketCanPoller poller;
  std::unique_ptr<exo::hil::CandumpRecorder> bus_log;
  exo::hil::SocketCanOptions channel_options;
  // The bus log holds our own frames too: the kernel hands them back (in the interface's order,
  // with its timestamp) to a socket that asks for them.
  channel_options.receive_own = !opt.bus_log.empty();
  std::unique_ptr<dev::SimSession> session;
  std::vector<std::unique_ptr<ErrorFrameSocket>> error_sockets;
  bool bus_faults = false;
  for (const auto& list : {config.faults, opt.session.faults}) {
    for (const dev::FaultSpec& f : list) {
      bus_faults = bus_faults || dev::TargetKindOf(f.kind) == dev::FaultTargetKind::kBus;
    }
  }
  if (bus_faults) {
    opt.session.error_frames = [&](std::size_t bus, const exo::hil::CanFrame& f) {
      return bus < error_sockets.size() && error_sockets[bus]->Send(f);
    };
  }
  try {
    std::size_t next_bus = 0;
    std::size_t bus_count = 0;
    const dev::ChannelOpener open = [&](const exo::hil::BusEntry& b) {
      ++bus_count;
      const std::string iface = opt.ifaces.empty()             ? b.name
                                : next_bus < opt.ifaces.size() ? opt.ifaces[next_bus]
                                                               : std::string();
      ++next_bus;
      if (iface.empty()) {
        throw std::invalid_argument("--can: no interface for bus '" + b.name +
                                    "' of the bus map (" + std::to_string(opt.ifaces.size()) +
                                    " given)");
      }
      auto ch = std::make_unique<exo::hil::SocketCanChannel>(io, iface, channel_options);
      poller.Add(*ch);
      if (bus_faults) error_sockets.push_back(std::make_unique<ErrorFrameSocket>(iface));
      return ch;
    };
    if (!opt.bus_log.empty()) bus_log = std::make_unique<exo::hil::CandumpRecorder>(opt.bus_log);
    session = std::make_unique<dev::SimSession>(config, opt.session, open);
    if (!opt.load_state.empty()) {
      session->SetState(dev::LoadSimState(opt.load_state));
      std::fprintf(stderr, "exo-sim: state %s loaded: simulated time %.4f s\n",
                   opt.load_state.c_str(), session->world().time_s());
    }
    if (!opt.ifaces.empty() && opt.ifaces.size() != bus_count) {
      throw std::invalid_argument("--can: " + std::to_string(opt.ifaces.size()) +
                                  " interfaces for the bus map's " + std::to_string(bus_count) +
                                  " buses (" + config.bus_map.string() + ")");
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-sim: " << e.what() << '\n';
    return 2;
  }

  exo::hil::tool::InstallStopHandlers();
  if (opt.batch_scheduling) {
    const std::string why = exo::hil::tool::UseBatchScheduling();
    if (!why.empty())
      std::fprintf(stderr, "exo-sim: note: SCHED_BATCH refused (%s)\n", why.c_str());
  }
  dev::SimBus& bus = session->bus();
  bus.SetBusLog(bus_log.get());
  std::fprintf(stderr,
               "exo-sim: scenario %s, subject %d, seed %" PRIu64
               ", %zu drive(s), %zu sensor(s) on %zu bus(es); cycle %.3f ms = %d sub-steps of "
               "%.4f ms\n",
               session->scenario().name.c_str(), session->subject(), session->seed(),
               bus.num_drives(), bus.num_sensors(), bus.num_buses(),
               static_cast<double>(config.cycle_period_ns) * 1e-6, bus.sub_steps_per_cycle(),
               session->world().params().world.sub_step_s * 1e3);
  if (const auto& trial = session->trial()) {
    std::string line = "exo-sim: trial seed " + std::to_string(trial->seed) + ":";
    for (const dev::CuffDonning& c : trial->cuffs) line += " " + dev::DescribeCuff(c) + ";";
    line += " " + dev::DescribeMotorNoise(config.trial);
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  if (session->unstrapped()) {
    std::fprintf(stderr,
                 "exo-sim: unstrapped: the straps carry no load (the person without the "
                 "exoskeleton); the devices answer as always\n");
  }

  // The bus map's rated torque against the joint's own limit (the URDF effort): a drive whose
  // rated torque the joint cannot carry clips demands above the limit (statusword bit 11).
  for (std::size_t i = 0; i < bus.num_drives(); ++i) {
    const dev::SimDrivePlant& p = bus.plant(i);
    const double rated_nm = 1000.0 * p.scaling().joint_nm_per_per_mille;
    const double limit_nm = p.joint().params().torque_limit_nm;
    if (rated_nm > limit_nm * (1.0 + 1e-9)) {
      std::fprintf(stderr,
                   "exo-sim: note: %s: rated torque x gear = %.1f N m at the joint exceeds its "
                   "torque limit %.1f N m (URDF effort): demands above %.0f per mille are "
                   "clipped, with statusword bit 11\n",
                   bus.drive_entry(i).joint.c_str(), rated_nm, limit_nm,
                   1000.0 * limit_nm / rated_nm);
    }
  }

  for (std::size_t i = 0; i < bus.num_drives(); ++i) {
    if (!bus.IsHardware(i)) continue;
    std::fprintf(stderr,
                 "exo-sim: node %u %s is played by hardware: not emulated; its joint follows "
                 "that drive's TPDOs\n",
                 unsigned{bus.drive_entry(i).node}, bus.drive_entry(i).joint.c_str());
  }
  for (const dev::ScheduledFault& f : bus.faults()) {
    std::fprintf(stderr, "exo-sim: fault %s: SYNC %" PRIu64 " of %s", f.spec.text.c_str(),
                 f.window.first_sync, bus.bus_name(f.bus).c_str());
    if (f.window.end_sync != UINT64_MAX) {
      std::fprintf(stderr, " until SYNC %" PRIu64, f.window.end_sync);
    }
    std::fprintf(stderr, "\n");
  }
  std::vector<std::uint8_t> fault_told(bus.faults().size(), 0);
  bool sync_lost_told = false;
  std::uint64_t early_told = 0;

  const std::int64_t start = MonotonicNs();
  bus.Start(start);
  for (std::size_t b = 0; b < bus.num_buses(); ++b) bus.load(b).Roll(start);
  const auto report_ns = static_cast<std::int64_t>(config.report_period_s * 1e9);
  std::int64_t next_report = start + report_ns;
  std::int64_t last_report = start;
  std::uint64_t last_cycles = 0;
  double last_sim = 0.0;
  std::vector<bool> period_warned(bus.num_drives(), false);
  bool finished_told = false;
  int exit_code = 0;
  bool state_saved = false;
  const auto save_state = [&] {
    try {
      dev::SaveSimState(session->State(), opt.save_state);
      std::fprintf(stderr,
                   "exo-sim: state saved to %s at simulated time %.4f s (SYNC %" PRIu64 ")\n",
                   opt.save_state.c_str(), session->world().time_s(), bus.syncs(0));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "exo-sim: %s\n", e.what());
      exit_code = 1;
    }
    state_saved = true;
  };

  while (!exo::hil::tool::StopRequested()) {
    // One clock read per wake-up (docs/simulator.md "Closed-loop throughput").
    poller.Wait(std::chrono::milliseconds(1));
    const std::int64_t now = MonotonicNs();
    if (opt.duration_s > 0 && now - start > static_cast<std::int64_t>(opt.duration_s * 1e9)) break;
    bus.Service(now);
    if (!state_saved && opt.save_state_at_s >= 0.0 && !opt.save_state.empty() &&
        session->world().time_s() >= opt.save_state_at_s) {
      save_state();  // between two cycles: the world is at a cycle boundary
    }
    for (std::size_t i = 0; i < fault_told.size(); ++i) {
      const dev::ScheduledFault& f = bus.faults()[i];
      const std::uint8_t phase = f.done ? 2 : f.active ? 1 : 0;
      if (phase <= fault_told[i]) continue;
      std::fprintf(stderr, "exo-sim: fault %s %s at SYNC %" PRIu64 "\n", f.spec.text.c_str(),
                   phase == 2 ? "ended" : "began", bus.syncs(f.bus));
      fault_told[i] = phase;
    }
    if (bus.SyncLost() != sync_lost_told) {
      sync_lost_told = bus.SyncLost();
      if (sync_lost_told) {
        std::fprintf(stderr,
                     "exo-sim: no SYNC for %d cycle periods after SYNC %" PRIu64
                     ": the physics runs on exo-sim's own clock (real time) from simulated "
                     "%.4f s; no TPDOs without SYNC\n",
                     config.master_loss_periods, bus.stats().cycles,
                     session->world().time_s() - static_cast<double>(bus.cycles_since_sync()) *
                                                     static_cast<double>(config.cycle_period_ns) *
                                                     1e-9);
      } else {
        std::fprintf(stderr,
                     "exo-sim: SYNC back (SYNC %" PRIu64 ") after %" PRIu64
                     " cycles without it; simulated %.4f s\n",
                     bus.stats().cycles, bus.stats().cycles_without_sync,
                     session->world().time_s());
      }
    }
    if (bus.stats().early_reactions != early_told) {
      early_told = bus.stats().early_reactions;
      std::fprintf(stderr,
                   "exo-sim: WARNING a drive reacted within the %d periods before the SYNC loss "
                   "was declared: the catch-up applies its reaction from the last SYNC on "
                   "(master_loss_periods should be below the drives' heartbeat timeout)\n",
                   config.master_loss_periods);
    }
    if (now >= next_report) {
      const double window = static_cast<double>(now - last_report) * 1e-9;
      Report(*session, static_cast<double>(now - start) * 1e-9, window,
             bus.stats().cycles - last_cycles, session->world().time_s() - last_sim);
      last_report = now;
      last_cycles = bus.stats().cycles;
      last_sim = session->world().time_s();
      next_report += report_ns;
      if (next_report <= now) next_report = now + report_ns;
      // 0x60C2 against the configured cycle, once the master has started the drive.
      for (std::size_t i = 0; i < bus.num_drives(); ++i) {
        const std::int64_t p = bus.DrivePeriodNs(i);
        if (period_warned[i] ||
            bus.drive(i).node().State() != exo::hil::canopen::NmtState::kOperational ||
            p == config.cycle_period_ns) {
          continue;
        }
        period_warned[i] = true;
        std::fprintf(stderr,
                     "exo-sim: WARNING node %u (%s): the master wrote 0x60C2 = %.3f ms but the "
                     "simulator advances %.3f ms per SYNC (%s: cycle_period_us)\n",
                     unsigned{bus.drive_entry(i).node}, bus.drive_entry(i).joint.c_str(),
                     static_cast<double>(p) * 1e-6,
                     static_cast<double>(config.cycle_period_ns) * 1e-6,
                     config.source.string().c_str());
      }
      if (!finished_told && session->human() != nullptr &&
          session->human()->Finished(session->world().time_s())) {
        finished_told = true;
        std::fprintf(stderr,
                     "exo-sim: scenario %s complete at simulated %.3f s; the arm holds its last "
                     "reference\n",
                     session->scenario().name.c_str(), session->world().time_s());
      }
      session->Flush();
      if (bus_log) (void)bus_log->Flush();
    }
  }

  session->Flush();
  const dev::SimBusStats& st = bus.stats();
  std::fprintf(stderr, "exo-sim: stopped");
  if (exo::hil::tool::StopSignal() != 0)
    std::fprintf(stderr, " by signal %d", exo::hil::tool::StopSignal());
  std::fprintf(
      stderr,
      "; cycles %" PRIu64 ", simulated %.3f s, frames rx %" PRIu64 ", tx failed %" PRIu64
      ", SYNCs held at the barrier %" PRIu64 "; faults begun %" PRIu64 ", frames muted %" PRIu64
      ", over-current trips %" PRIu64 "; master losses %" PRIu64 ", cycles without SYNC %" PRIu64
      ", SYNCs dropped %" PRIu64 ", RPDOs dropped %" PRIu64 ", drive reboots %" PRIu64 "\n",
      st.cycles, session->world().time_s(), st.frames_received, st.tx_failed, st.held_syncs,
      st.faults_begun, st.frames_muted, st.overcurrent_faults, st.master_losses,
      st.cycles_without_sync, st.syncs_dropped, st.rpdos_dropped, st.drive_reboots);
  {
    const exo::sim::SimWorld& w = session->world();
    std::uint64_t unconverged = w.exo_solver().unconverged_solves();
    std::uint64_t skipped = w.exo_solver().skipped_solves();
    if (w.has_arm()) {
      unconverged += w.arm_solver().unconverged_solves();
      skipped += w.arm_solver().skipped_solves();
    }
    std::fprintf(stderr,
                 "  joint constraints (friction, stops): sub-steps %" PRIu64
                 ", unconverged %" PRIu64 ", skipped %" PRIu64 "\n",
                 w.sub_steps(), unconverged, skipped);
  }
  for (std::size_t i = 0; i < bus.num_drives(); ++i) {
    const auto& d = bus.drive(i);
    if (bus.IsHardware(i)) {
      const dev::HardwareDriveSample& hs = bus.hardware_sample(i);
      std::fprintf(stderr,
                   "  node %u %s: hardware (not emulated): TPDOs read %" PRIu64
                   ", last position %.4f rad, velocity %.4f rad/s\n",
                   unsigned{bus.drive_entry(i).node}, bus.drive_entry(i).joint.c_str(), hs.tpdos,
                   hs.position_rad, hs.velocity_rad_s);
      continue;
    }
    std::fprintf(stderr,
                 "  node %u %s: NMT %s, %s, SYNCs %" PRIu64 ", cycles clipped by 0x6072 %" PRIu64
                 ", by the joint's torque limit %" PRIu64 "\n",
                 unsigned{bus.drive_entry(i).node}, bus.drive_entry(i).joint.c_str(),
                 std::string(exo::hil::canopen::ToString(bus.drive(i).node().State())).c_str(),
                 std::string(exo::hil::cia402::ToString(d.state())).c_str(), d.stats().syncs,
                 d.stats().torque_clipped, bus.plant(i).stats().limited);
  }
  for (std::size_t i = 0; i < bus.num_sensors(); ++i) {
    const auto& s = bus.sensor(i);
    std::fprintf(stderr,
                 "  sensor %s: output %s, readings sent %" PRIu64 ", malformed %" PRIu64 "\n",
                 s.entry().name.c_str(), s.streaming() ? "on" : "off", s.stats().readings_sent,
                 s.stats().malformed);
  }
  if (bus_log) {
    bus.DrainToLog();
    const bool ok = bus_log->Flush();
    std::fprintf(stderr, "  bus log %s: %" PRIu64 " frames, %" PRIu64 " lost to write errors\n",
                 bus_log->path().c_str(), bus_log->LinesRecorded(), bus_log->LinesLost());
    if (!ok) exit_code = 1;
  }
  if (session->truth() != nullptr) {
    std::fprintf(stderr, "  ground truth: %" PRIu64 " rows written, %" PRIu64 " write errors\n",
                 session->truth()->rows(), session->truth()->write_errors());
    if (session->truth()->write_errors() != 0) exit_code = 1;
  }
  if (!opt.save_state.empty() && !state_saved) save_state();
  session.reset();  // closes (and flushes) the ground truth
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "exo-sim: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "exo-sim: unknown exception\n";
  }
  return 1;
}
