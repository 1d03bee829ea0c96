// Uses an installed exohil as a user's tool would: the bus map and a frame from exohil::hil, the
// exoskeleton's model from exohil::model, and the data installed with them.
#include <cstdio>
#include <string>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/model/vocabulary.hpp"

int main() {
  const exo::hil::BusMap map =
      exo::hil::LoadBusMap(std::string(EXOHIL_CONFIG_DIR) + "/can/bus_map.yaml");
  const exo::hil::CandumpRecord r{1, "vcan0", exo::hil::CanFrame::Classic(0x080, {})};
  const auto urdf =
      exo::model::LoadConfiguredExoskeleton(std::string(EXOHIL_CONFIG_DIR) + "/exoskeleton.yaml");
  const auto model = exo::model::Model<exo::model::kJoints>::FromUrdf(*urdf, "exoskeleton");
  exo::model::Data<exo::model::kJoints> data;
  exo::model::ForwardKinematics(model, data, exo::model::JointVector::Zero());
  std::printf("consumer: %zu drives, %zu sensors; %s; model of %d joints\n", map.drives.size(),
              map.sensors.size(), exo::hil::FormatCandumpLine(r).c_str(), exo::model::kJoints);
  return map.drives.size() == 9 ? 0 : 1;
}
