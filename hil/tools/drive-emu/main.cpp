// exo-drive-emu: emulates the CiA 402 drives of a bus map on one SocketCAN interface, each with
// the object dictionary of its EDS. No physics: the position holds and the torque actual follows
// the demand (exo-sim puts a plant behind the same drives). See --help.
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "exo/cli/tool_options.hpp"
#include "exo/hil/bus_map.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/bus_map_drive.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exo/hil/virtual_bus.hpp"

namespace {

using namespace exo::hil;  // NOLINT(google-build-using-namespace): a tool's main file
namespace cli = exo::cli;

constexpr cli::ToolText kText{
    .name = "exo-drive-emu",
    .synopsis = R"(exo-drive-emu --can IFACE [--bus-map FILE] [--nodes LIST] [--duration S]
                     [--sdo-timeout-ms N] [--fault NODE:CODE@S] [--check])",
    .description =
        R"(Emulates the CiA 402 drives of the bus map that sit on bus IFACE (all of them, or those in
LIST, e.g. 1,2,5-9) on the SocketCAN interface IFACE. Each drive boots up (0x700+id#00), serves
its object dictionary by SDO, follows NMT, heartbeats, SYNC and PDOs as its EDS describes, and
runs the CiA 402 state machine. There is no plant: position and velocity hold, torque actual
follows the torque demand.
Before the interface is opened, the bus map, every EDS and the faults' nodes are loaded and
checked; --check does only that and exits.)",
    .footer =
        "exit status: 0 stopped by signal or --duration (--check: all checked); 2 bad usage or "
        "configuration; 1 runtime error.",
    .column = 21,
};

struct Fault {
  std::uint8_t node = 0;
  std::uint16_t code = 0;
  std::int64_t at_ns = 0;
  bool done = false;
};

/// "N:CODE@S". Throws std::invalid_argument with the reason (the --fault validator's text).
Fault ParseFault(std::string_view s) {
  const std::size_t colon = s.find(':');
  const std::size_t at = s.find('@');
  if (colon == std::string_view::npos || at == std::string_view::npos || at < colon) {
    throw std::invalid_argument("expected NODE:CODE@SECONDS, got '" + std::string(s) + "'");
  }
  // Each part's reason, named: "CODE '23G0' is not a hex integer in 0..FFFF".
  const auto part = [](const char* name, const auto& parse) {
    try {
      return parse();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(name) + " " + e.what());
    }
  };
  Fault f;
  f.node = part("NODE", [&] { return cli::ParseNodeList(s.substr(0, colon), "").at(0); });
  f.code = part("CODE", [&] {
    return static_cast<std::uint16_t>(
        cli::ParseInteger(s.substr(colon + 1, at - colon - 1), "", 0, 0xFFFF, 16));
  });
  f.at_ns = part("S", [&] {
    return static_cast<std::int64_t>(cli::ParseNumber(s.substr(at + 1), "", 0, 1e6) * 1e9);
  });
  return f;
}

struct Options {
  std::string iface;
  std::filesystem::path bus_map;
  std::vector<std::uint8_t> nodes;
  double duration_s = -1;
  std::int64_t sdo_timeout_ms = 1000;
  std::vector<std::string> faults;
  bool check = false;
};

/// The options of `o` on `app`; o's members hold the defaults.
void AddOptions(CLI::App& app, Options& o) {
  app.add_option("--can", o.iface, "SocketCAN interface (vcan0, can0, ...); required")
      ->type_name("IFACE")
      ->required();
  app.add_option("--bus-map", o.bus_map, "bus map YAML; default: config/can/bus_map.yaml")
      ->type_name("FILE");
  cli::AddNodeList(app, "--nodes", o.nodes,
                   "node ids to emulate; default: every drive of the map on IFACE");
  app.add_option("--duration", o.duration_s,
                 "exit after S seconds; default: run until SIGINT / SIGTERM")
      ->type_name("S")
      ->transform(cli::NumberIn(0, 1e9));
  app.add_option("--sdo-timeout-ms", o.sdo_timeout_ms,
                 "abort a segmented SDO transfer idle for N ms (0x05040000); default 1000")
      ->type_name("N")
      ->transform(cli::IntegerIn(1, 3'600'000));
  cli::Repeatable(
      app.add_option("--fault", o.faults,
                     "inject fault CODE (hex, e.g. 2310) into node N at S seconds (repeatable)"))
      ->type_name("N:CODE@S")
      ->check(cli::Checked([](const std::string& text) { (void)ParseFault(text); }));
  app.add_flag("--check", o.check,
               "load and check the bus map, every EDS and the faults, open nothing, exit");
}

/// The drives of `opt` on `sink`, each from its EDS. @throws a bad EDS, a node not on the bus
std::vector<std::unique_ptr<cia402::Cia402Drive>> MakeDrives(const BusMap& map, const Options& opt,
                                                             canopen::FrameSink& sink) {
  cia402::DriveParams params;
  params.slave.sdo_timeout_ns = opt.sdo_timeout_ms * 1'000'000;
  std::vector<std::unique_ptr<cia402::Cia402Drive>> drives;
  for (const DriveEntry& d : tool::SelectDrives(map, opt.iface, opt.nodes, opt.bus_map.string())) {
    drives.push_back(cia402::MakeBusMapDrive(d, opt.bus_map.parent_path(), sink, params));
  }
  return drives;
}

/// Everything the run reads, checked on an in-process bus (docs/architecture.md "Bad input"):
/// the drives from their EDS, and every fault's node among them.
void CheckSetup(const BusMap& map, const Options& opt, const std::vector<Fault>& faults) {
  VirtualBus bus(opt.iface);
  const std::unique_ptr<VirtualBus::Channel> channel = bus.Open();
  canopen::ChannelSink sink(*channel);
  const auto drives = MakeDrives(map, opt, sink);
  for (const Fault& f : faults) {
    bool found = false;
    for (const auto& d : drives) found = found || d->node().NodeId() == f.node;
    if (!found) {
      throw std::invalid_argument("--fault: node " + std::to_string(f.node) +
                                  " is not one of the drives emulated on " + opt.iface);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  std::vector<Fault> faults;
  BusMap map;
  try {
    opt.bus_map = tool::ConfigDir() / "can" / "bus_map.yaml";
    const std::unique_ptr<CLI::App> app = cli::MakeApp(kText);
    AddOptions(*app, opt);
    if (const std::optional<int> status = cli::Parse(*app, argc, argv)) return *status;
    for (const std::string& f : opt.faults) faults.push_back(ParseFault(f));
    map = LoadBusMap(opt.bus_map);
    CheckSetup(map, opt, faults);
    if (opt.check) {
      std::cerr << "exo-drive-emu: check passed: " << opt.bus_map.string() << ", bus " << opt.iface
                << ", " << faults.size() << " fault(s); nothing was opened\n";
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-drive-emu: " << e.what() << '\n';
    return 2;
  }

  std::unique_ptr<SocketCanChannel> channel;
  std::unique_ptr<canopen::ChannelSink> sink;
  std::vector<std::unique_ptr<cia402::Cia402Drive>> drives;
  try {
    channel = std::make_unique<SocketCanChannel>(opt.iface);
    sink = std::make_unique<canopen::ChannelSink>(*channel);
    drives = MakeDrives(map, opt, *sink);
  } catch (const std::exception& e) {
    std::cerr << "exo-drive-emu: " << e.what() << '\n';
    return 2;
  }

  tool::InstallStopHandlers();
  const std::int64_t start = tool::MonotonicNs();
  std::cerr << "exo-drive-emu: " << drives.size() << " drive(s) on " << opt.iface << ", nodes";
  for (const auto& d : drives) std::cerr << ' ' << int{d->node().NodeId()};
  std::cerr << '\n';
  for (auto& d : drives) d->Start(start);

  ReceivedFrame rf;
  while (!tool::StopRequested()) {
    const std::int64_t now = tool::MonotonicNs();
    if (opt.duration_s >= 0 && now - start > static_cast<std::int64_t>(opt.duration_s * 1e9)) {
      break;
    }
    channel->Wait(std::chrono::microseconds(500));
    while (channel->Receive(rf)) {
      const std::int64_t t = tool::MonotonicNs();
      for (auto& d : drives) d->HandleFrame(rf.frame, t);
    }
    const std::int64_t t = tool::MonotonicNs();
    for (Fault& f : faults) {
      if (!f.done && t - start >= f.at_ns) {
        for (auto& d : drives) {
          if (d->node().NodeId() == f.node) d->Fault(f.code);
        }
        f.done = true;
      }
    }
    for (auto& d : drives) d->Poll(t);
  }

  const ChannelStats st = channel->Stats();
  std::cerr << "exo-drive-emu: stopped";
  if (tool::StopSignal() != 0) std::cerr << " by signal " << tool::StopSignal();
  std::cerr << "; frames rx " << st.rx_frames << " tx " << st.tx_frames << " tx dropped "
            << st.tx_dropped_full + st.tx_dropped_busoff + st.tx_errors << "\n";
  for (const auto& d : drives) {
    std::cerr << "  node " << int{d->node().NodeId()} << ": NMT "
              << canopen::ToString(d->node().State()) << ", " << cia402::ToString(d->state())
              << ", SYNCs " << d->stats().syncs << '\n';
  }
  return 0;
}
