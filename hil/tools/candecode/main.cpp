// exo-candecode: prints each frame of a candump log decoded in CANopen / CiA 402 / F/T sensor
// terms. See --help.
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "exo/cli/tool_options.hpp"
#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/cia402/frame_decoder.hpp"
#include "exo/support/input_files.hpp"

namespace {

constexpr exo::cli::ToolText kText{
    .name = "exo-candecode",
    .synopsis = "exo-candecode [--bus-map FILE] [LOG]",
    .description =
        R"(Reads a candump log (`candump -l` / `candump -L` text: "(sec.usec) iface ID#DATA") from LOG or,
without LOG or with LOG "-", from standard input, and prints every frame followed by its meaning
in CANopen / CiA 402 / force-torque sensor terms:

  (1700000000.000000) vcan0 183#37123930000083FF  node 3 (SH1) TPDO1 statusword 0x1237
      Operation enabled, position 12345 counts, torque -12.5 %

NMT, SYNC, EMCY (error class), heartbeat, SDO (object names, abort code text), PDOs (by the bus
map's mapping; torque in % of the rated torque 0x6076) and Robotous RFT sensor frames (N, N m,
overload flags) are decoded. Frames that match nothing are printed with "unknown", never dropped.
Blank lines and lines starting with '#' are skipped. A corrupt line is reported on standard error
as LOG:LINE: reason, counted, and skipped.)",
    .footer =
        "exit status: 0 all lines read; 1 some lines were corrupt; 2 bad usage, unreadable log "
        "or bus map.",
    .column = 18,
};

}  // namespace

int main(int argc, char** argv) {
  std::string bus_map_path;
  std::string log_path;
  exo::hil::BusMap map;
  try {
    const std::unique_ptr<CLI::App> app = exo::cli::MakeApp(kText);
    app->add_option("--bus-map", bus_map_path,
                    "the bus map (YAML) to decode with; default: the built-in default bus map,\n"
                    "equal to config/can/bus_map.yaml")
        ->type_name("FILE");
    app->add_option("LOG", log_path, "the candump log; without LOG, or with \"-\": standard input")
        ->type_name("");
    if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
    map = bus_map_path.empty() ? exo::hil::DefaultBusMap() : exo::hil::LoadBusMap(bus_map_path);
  } catch (const std::exception& e) {
    std::cerr << "exo-candecode: " << e.what() << '\n';
    return 2;
  }
  std::ifstream file;
  std::istream* in = &std::cin;
  std::string source = "<stdin>";
  if (!log_path.empty() && log_path != "-") {
    try {
      exo::support::CheckInputFile(log_path);  // a folder reads as an empty log otherwise
    } catch (const std::exception& e) {
      std::cerr << "exo-candecode: " << e.what() << " (the log)\n";
      return 2;
    }
    file.open(log_path);
    if (!file) {
      std::cerr << "exo-candecode: " << log_path << ": cannot open the log\n";
      return 2;
    }
    in = &file;
    source = log_path;
  }
  exo::hil::cia402::FrameDecoder decoder(std::move(map));
  std::string line;
  std::size_t line_no = 0;
  std::size_t corrupt = 0;
  exo::hil::CandumpRecord rec;
  while (std::getline(*in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string reason = exo::hil::ParseCandumpLine(line, rec);
    if (!reason.empty()) {
      ++corrupt;
      std::cerr << source << ':' << line_no << ": " << reason << ": '" << line << "'\n";
      continue;
    }
    std::cout << exo::hil::FormatCandumpLine(rec) << "  " << decoder.Describe(rec.iface, rec.frame)
              << '\n';
  }
  if (corrupt != 0) {
    std::cerr << "exo-candecode: " << corrupt << " corrupt line" << (corrupt == 1 ? "" : "s")
              << " skipped\n";
    return 1;
  }
  return 0;
}
