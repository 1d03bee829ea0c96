// exo-candiff: compares two candump logs of one bus, per CAN id and cycle by cycle from each
// log's first enabled cycle. See --help.
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "candiff.hpp"
#include "exo/cli/tool_options.hpp"
#include "exo/hil/bus_map.hpp"

namespace {

constexpr exo::cli::ToolText kText{
    .name = "exo-candiff",
    .synopsis = "exo-candiff [--bus-map FILE] A.log B.log",
    .description =
        R"(Compares two candump logs (`candump -l` / `candump -L` text) of one bus: two lock-step runs
of exo-sim and exo-controller, two controller versions, or a run on the exoskeleton against the
same run in simulation. Prints:

  - per CAN id, over the whole of each log: the frames in A and in B, the mean period and the
    jitter (standard deviation and largest deviation of the period), named from the bus map
    (SYNC, TPDO1 node 3 (SH1), sensor UA response 1, ...);
  - cycle by cycle from each log's first enabled cycle: the cycles compared, how many are
    identical, the first divergent cycle (counted from the first enabled cycle, 0 = that cycle,
    and its SYNC number and line in each log), the frames that differ there (id and bytes of A
    and B) and, in the table's diff column, the differing frames per id over all cycles;
  - a one-line verdict.

A cycle is the frames from a SYNC (0x080) up to the next SYNC. The first enabled cycle is the
first cycle at whose end the latest TPDO1 statusword of every drive of the bus map is
"Operation enabled" ((sw & 0x6F) == 0x27; the statusword found by the TPDO1 mapping). Two cycles
are identical when their frames are equal in order, id, flags, length and bytes; timestamps and
interface names are not compared. NMT (0x000) and heartbeat / boot-up frames (0x701..0x77F) are
left out of the cycle comparison: CiA 301 times them by the wall clock (a heartbeat producer's
timer), so they fall into different cycles from run to run; they are compared by count and
period in the table only (marked "async"). The comparison is exact: no tolerance.
A log must hold one interface (one bus).)",
    .footer =
        "exit status: 0 identical from the first enabled cycle; 1 divergent, or a log has no\n"
        "enabled cycle; 2 bad usage, an unreadable or corrupt log (FILE:LINE: reason), a log\n"
        "with several interfaces, or a bad bus map.",
    .column = 18,
};

}  // namespace

int main(int argc, char** argv) {
  std::string bus_map_path;
  std::string path_a;
  std::string path_b;
  exo::hil::BusMap map;
  exo::hil::candiff::Log a;
  exo::hil::candiff::Log b;
  try {
    const std::unique_ptr<CLI::App> app = exo::cli::MakeApp(kText);
    app->add_option("--bus-map", bus_map_path,
                    "the bus map (YAML): the drives whose statusword defines the first enabled\n"
                    "cycle and the names of the ids; default: the built-in default bus map,\n"
                    "equal to config/can/bus_map.yaml (as exo-candecode)")
        ->type_name("FILE");
    app->add_option("A", path_a, "the first candump log")->required()->type_name("");
    app->add_option("B", path_b, "the second candump log")->required()->type_name("");
    if (const std::optional<int> status = exo::cli::Parse(*app, argc, argv)) return *status;
    map = bus_map_path.empty() ? exo::hil::DefaultBusMap() : exo::hil::LoadBusMap(bus_map_path);
    a = exo::hil::candiff::ReadLog(path_a);
    b = exo::hil::candiff::ReadLog(path_b);
    for (const exo::hil::candiff::Log* log : {&a, &b}) {
      if (log->ifaces.size() > 1) {
        std::cerr << "exo-candiff: " << log->source << ": frames of " << log->ifaces.size()
                  << " interfaces (" << log->ifaces[0] << ", " << log->ifaces[1]
                  << (log->ifaces.size() > 2 ? ", ..." : "")
                  << "); compare one bus at a time (e.g. grep ' vcan0 ' LOG)\n";
        return 2;
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "exo-candiff: " << e.what() << '\n';
    return 2;
  }
  const exo::hil::candiff::Comparison c = exo::hil::candiff::Compare(a, b, map);
  exo::hil::candiff::PrintReport(std::cout, c, a, b, map);
  return c.Identical() ? 0 : 1;
}
