// exo-bringup: brings the CiA 402 drives of one bus up as a CANopen master does (boot-up,
// identity, SDO configuration, PDO mapping, NMT start, CiA 402 walk to Operation enabled), holds
// them with zero torque for a while, then disables them. See --help.
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "exo/cli/tool_options.hpp"
#include "exo/hil/bus_map.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/master.hpp"
#include "exo/hil/cia402/objects.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/drive_bringup.hpp"
#include "exo/hil/hex_text.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exo/hil/virtual_bus.hpp"

namespace {

using namespace exo::hil;  // NOLINT(google-build-using-namespace): a tool's main file
namespace cli = exo::cli;

constexpr cli::ToolText kText{
    .name = "exo-bringup",
    .synopsis = R"(exo-bringup --can IFACE [--bus-map FILE] [--nodes LIST] [--cycle-us N]
                   [--hold S] [--heartbeat-timeout-ms N] [--rpdo-timeout-ms N]
                   [--allow-fault-reset] [--no-reset] [--lock-step] [--check])",
    .description =
        R"(Brings up the CiA 402 drives of the bus map on bus IFACE as the controller does: NMT reset
communication, wait for every boot-up, read and check each drive's device type and identity
against its EDS, configure 0x6060 = 10 (cyclic synchronous torque), 0x60C2, 0x6007, heartbeats
and the PDO mapping by SDO, NMT start, and walk each drive to Operation enabled with target
torque 0. If any check fails on any drive, no drive is enabled and the node and the reason are
printed. After success the drives are held enabled at zero torque for --hold seconds, then
disabled (controlword 0x0000) and put back to pre-operational.
Before the interface is opened, the bus map and every EDS are loaded and checked; --check does
only that and exits.)",
    .footer =
        R"(exit status: 0 every drive reached Operation enabled and was disabled again (--check: all
checked); 1 bring-up refused
(reason on stderr); 2 bad usage or configuration.)",
    .column = 23,
};

struct Options {
  std::string iface;
  std::filesystem::path bus_map;
  std::vector<std::uint8_t> nodes;
  BringupOptions bringup;
  double hold_s = 0.5;
  bool lock_step = false;
  int rpdo_timeout_ms = -1;
  bool check = false;
};

/// The options of `o` on `app`; o's members hold the defaults.
void AddOptions(CLI::App& app, Options& o) {
  app.add_option("--can", o.iface, "SocketCAN interface; required")->type_name("IFACE")->required();
  app.add_option("--bus-map", o.bus_map, "bus map YAML; default: config/can/bus_map.yaml")
      ->type_name("FILE");
  cli::AddNodeList(app, "--nodes", o.nodes,
                   "only these drives (e.g. 1,2,5-9); default: all drives on IFACE");
  app.add_option("--cycle-us", o.bringup.cycle_period_us,
                 "control cycle [us], written to 0x60C2; default 12500 (80 Hz)")
      ->type_name("N")
      ->transform(cli::IntegerIn(1, 255'000));
  app.add_option("--hold", o.hold_s,
                 "seconds to hold the drives enabled at zero torque; default 0.5")
      ->type_name("S")
      ->transform(cli::NumberIn(0, 1e6));
  app.add_option("--heartbeat-timeout-ms", o.bringup.heartbeat_timeout_ms,
                 "heartbeat loss time, both ways; default 3 heartbeat periods (300 ms)")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, 0xFFFF));
  app.add_option("--rpdo-timeout-ms", o.rpdo_timeout_ms,
                 "the drives' RPDO deadline 0x1400:5 [ms], 0 = off; default: the bus map's\n"
                 "event_timer_ms")
      ->type_name("N")
      ->transform(cli::IntegerIn(0, 0xFFFF));
  app.add_flag("--allow-fault-reset", o.bringup.allow_fault_reset,
               "reset drives found in Fault; default: a drive in Fault fails the bring-up");
  app.add_flag_callback(
      "--no-reset", [&o] { o.bringup.reset_communication = false; },
      "do not send NMT reset communication first");
  app.add_flag("--lock-step", o.lock_step,
               "send the next cycle as soon as every TPDO1 of the last one arrived");
  app.add_flag("--check", o.check, "load and check the bus map and every EDS, open nothing, exit");
}

/// The master and the bring-up of `map`'s drives over `sink`. @throws a bad EDS
struct Bringup {
  std::unique_ptr<canopen::Master> master;
  std::unique_ptr<DriveBringup> bringup;
};
Bringup MakeBringup(const BusMap& map, const Options& opt, canopen::FrameSink& sink) {
  canopen::MasterOptions mo;
  mo.node_id = opt.bringup.master_node_id;
  mo.heartbeat_period_ns = std::int64_t{opt.bringup.master_heartbeat_ms} * 1'000'000;
  Bringup b;
  b.master = std::make_unique<canopen::Master>(sink, mo);
  b.bringup = std::make_unique<DriveBringup>(*b.master, map, opt.iface, opt.bus_map.parent_path(),
                                             opt.bringup);
  return b;
}

// Runs the bus for `duration_ns`: frames to the master, its timers, and a cycle every period
// (RPDOs from the mirrors, then SYNC). Returns false when stopped by a signal.
bool RunCycles(CanChannel& ch, canopen::Master& master, std::int64_t duration_ns,
               std::int64_t period_ns, const std::function<bool()>& done = {}) {
  const std::int64_t end = tool::MonotonicNs() + duration_ns;
  std::int64_t next = tool::MonotonicNs();
  ReceivedFrame rf;
  while (tool::MonotonicNs() < end) {
    if (tool::StopRequested()) return false;
    ch.Wait(std::chrono::microseconds(200));
    while (ch.Receive(rf)) master.HandleFrame(rf.frame, tool::MonotonicNs());
    const std::int64_t now = tool::MonotonicNs();
    master.Poll(now);
    if (now >= next) {
      master.SendRpdos();
      master.SendSync(now);
      next += period_ns;
      // Late (the process was not scheduled): skip the missed cycles instead of bursting them.
      if (next <= now) next = now + period_ns;
    }
    if (done && done()) return true;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  opt.bringup.master_node_id = 127;
  opt.bringup.master_heartbeat_ms = 100;
  BusMap map;
  try {
    opt.bus_map = tool::ConfigDir() / "can" / "bus_map.yaml";
    const std::unique_ptr<CLI::App> app = cli::MakeApp(kText);
    AddOptions(*app, opt);
    if (const std::optional<int> status = cli::Parse(*app, argc, argv)) return *status;
    if (opt.rpdo_timeout_ms >= 0) {
      opt.bringup.rpdo_timeout_ms = static_cast<std::uint16_t>(opt.rpdo_timeout_ms);
    }
    map = LoadBusMap(opt.bus_map);
    map.drives = tool::SelectDrives(map, opt.iface, opt.nodes, opt.bus_map.string());
    // Everything checked on an in-process bus first (docs/architecture.md "Bad input").
    VirtualBus offline(opt.iface);
    const std::unique_ptr<VirtualBus::Channel> channel = offline.Open();
    canopen::ChannelSink sink(*channel);
    const Bringup checked = MakeBringup(map, opt, sink);
    if (opt.check) {
      std::cout << "exo-bringup: check passed: " << opt.bus_map.string() << ", "
                << checked.bringup->Drives().size() << " drive(s) on " << opt.iface
                << "; nothing was opened\n";
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-bringup: " << e.what() << '\n';
    return 2;
  }

  std::unique_ptr<SocketCanChannel> channel;
  std::unique_ptr<canopen::ChannelSink> sink;
  std::unique_ptr<canopen::Master> master;
  std::unique_ptr<DriveBringup> bringup;
  try {
    channel = std::make_unique<SocketCanChannel>(opt.iface);
    sink = std::make_unique<canopen::ChannelSink>(*channel);
    Bringup b = MakeBringup(map, opt, *sink);
    master = std::move(b.master);
    bringup = std::move(b.bringup);
  } catch (const std::exception& e) {
    std::cerr << "exo-bringup: " << e.what() << '\n';
    return 2;
  }
  tool::InstallStopHandlers();

  std::cout << "exo-bringup: " << bringup->Drives().size() << " drive(s) on " << opt.iface
            << ", cycle " << opt.bringup.cycle_period_us << " us\n";
  BringupPhase last = BringupPhase::kWaitBoot;
  const std::int64_t t0 = tool::MonotonicNs();
  ReceivedFrame rf;
  while (!tool::StopRequested()) {
    channel->Wait(std::chrono::microseconds(200));
    while (channel->Receive(rf)) master->HandleFrame(rf.frame, tool::MonotonicNs());
    const std::int64_t now = tool::MonotonicNs();
    master->Poll(now);
    const BringupPhase p = bringup->Step(now);
    if (bringup->CycleDue(now, opt.lock_step)) {
      master->SendRpdos();
      master->SendSync(now);
      bringup->CycleSent(now);
    }
    if (p != last) {
      std::cout << "  [" << (now - t0) / 1'000'000 << " ms] " << ToString(p) << '\n';
      last = p;
    }
    if (p == BringupPhase::kDone || p == BringupPhase::kFailed) break;
  }

  for (const DriveIdentity& d : bringup->Drives()) {
    const auto state = cia402::StateFromStatusword(d.statusword);
    std::cout << "  node " << int{d.node} << " " << d.joint << ": device type "
              << HexText(d.device_type, 8) << ", vendor " << HexText(d.vendor_id, 8) << ", product "
              << HexText(d.product_code, 8) << ", \"" << d.device_name << "\", statusword "
              << HexText(d.statusword, 4) << " " << (state ? cia402::ToString(*state) : "?")
              << '\n';
  }

  const std::int64_t period = std::int64_t{opt.bringup.cycle_period_us} * 1000;
  const bool ok = bringup->Phase() == BringupPhase::kDone;
  if (ok) {
    std::cout << "exo-bringup: all drives in Operation enabled (CST, target torque 0); holding "
              << opt.hold_s << " s\n";
    RunCycles(*channel, *master, static_cast<std::int64_t>(opt.hold_s * 1e9), period);
  } else if (tool::StopRequested()) {
    std::cerr << "exo-bringup: interrupted by signal " << tool::StopSignal() << " during "
              << ToString(bringup->Phase()) << '\n';
  } else {
    std::cerr << "exo-bringup: REFUSED, no drive enabled: " << bringup->FailureReason() << '\n';
  }

  // Leave nothing enabled: disable voltage with zero torque on every drive, confirmed by TPDO1
  // (waiting at most 20 cycles or 3 s, whichever is longer: the wait ends as soon as every drive
  // reports disabled, and a drive process under User-Mode Linux on a loaded machine was seen
  // stalled for longer than 20 cycles), then NMT pre-operational.
  bringup->CommandSafeState();
  const auto all_disabled = [&] {
    for (const DriveIdentity& d : bringup->Drives()) {
      const auto sw =
          bringup->Image(d.node)->Get<std::uint16_t>(cia402::idx::kStatusword, 0).value_or(0);
      const auto s = cia402::StateFromStatusword(sw);
      if (s == cia402::State::kOperationEnabled || s == cia402::State::kQuickStopActive) {
        return false;
      }
    }
    return true;
  };
  RunCycles(*channel, *master, std::max<std::int64_t>(20 * period, 3'000'000'000), period,
            all_disabled);
  for (const DriveIdentity& d : bringup->Drives()) {
    master->SendNmt(canopen::NmtCommand::kEnterPreOperational, d.node);
  }
  const bool disabled = all_disabled();
  std::cout << "exo-bringup: drives " << (disabled ? "disabled" : "NOT CONFIRMED DISABLED")
            << " (controlword 0x0000, target torque 0) and set pre-operational; SYNCs sent "
            << master->Stats().sync_sent << ", RPDOs " << master->Stats().rpdo_sent
            << ", TPDOs received " << master->Stats().tpdo_received << '\n';
  if (!disabled) return 1;
  return ok ? 0 : 1;
}
