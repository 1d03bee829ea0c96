#include <stdexcept>
#include <string>

#include "exo/hil/cia402/bus_map_drive.hpp"
#include "exo/hil/cia402/objects.hpp"

namespace exo::hil::cia402 {

std::unique_ptr<Cia402Drive> MakeBusMapDrive(const DriveEntry& entry,
                                             const std::filesystem::path& eds_dir,
                                             canopen::FrameSink& sink, const DriveParams& params) {
  const std::filesystem::path eds = eds_dir / entry.eds;
  auto drive = std::make_unique<Cia402Drive>(eds, entry.node, sink, params);
  canopen::ObjectDictionary& od = drive->od();
  if (od.Set<std::uint32_t>(idx::kRatedTorque, 0, entry.rated_torque_mnm) !=
      canopen::SdoAbortCode::kNone) {
    throw std::invalid_argument("node " + std::to_string(entry.node) + " (" + entry.joint +
                                "): rated torque " + std::to_string(entry.rated_torque_mnm) +
                                " mN m does not fit 0x6076 of " + eds.string());
  }
  od.StoreAsPowerOnValue(idx::kRatedTorque, 0);
  return drive;
}

}  // namespace exo::hil::cia402
