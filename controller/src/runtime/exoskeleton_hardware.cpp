// ExoskeletonHardware: construction, Configure() (the bus map checked by CheckBusMapLayout,
// then one channel, master and bring-up per bus) and the accessors.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/hex_text.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exoskeleton_hardware_parts.hpp"

namespace exo::controller {

using namespace hardware_detail;  // NOLINT(google-build-using-namespace): this file's own details

std::int64_t MonotonicClock::Now() noexcept { return hil::tool::MonotonicNs(); }

void MonotonicClock::Wait(ExoskeletonHardware& hw, std::int64_t timeout_ns) noexcept {
  hw.WaitForFrames(timeout_ns);
}

bool MonotonicClock::StopRequested() noexcept { return hil::tool::StopRequested(); }

ExoskeletonHardware::ExoskeletonHardware(HardwareOptions options, ChannelFactory factory)
    : options_(std::move(options)), factory_(std::move(factory)) {}

ExoskeletonHardware::~ExoskeletonHardware() = default;

hil::BringupOptions ExoskeletonHardware::EffectiveBringup() const {
  hil::BringupOptions b = options_.bringup;
  if (!options_.lock_step || b.rpdo_timeout_ms) return b;
  // Lock-step: the drives count their RPDO deadline (0x1400:5) on their own wall clock, and a
  // cycle lasts as long as the two processes take: up to the frame timeout when a frame is
  // missing, seconds when a process stalls. So the deadline is the heartbeat timeout (the same
  // stall tolerance), and never shorter than a cycle's longest wait plus two periods, else one
  // missed sensor frame would trip every drive.
  const std::int64_t heartbeat_ms =
      b.heartbeat_timeout_ms != 0 ? b.heartbeat_timeout_ms : 3 * std::int64_t{b.drive_heartbeat_ms};
  const std::int64_t wait_ms =
      options_.frame_timeout_ns / 1'000'000 + 2 * std::int64_t{b.cycle_period_us} / 1000 + 1;
  b.rpdo_timeout_ms = static_cast<std::uint16_t>(std::min<std::int64_t>(
      std::max(heartbeat_ms, wait_ms), std::numeric_limits<std::uint16_t>::max()));
  return b;
}

void ExoskeletonHardware::Configure() {
  if (configured_) throw std::logic_error("ExoskeletonHardware::Configure() called twice");
  map_ = hil::LoadBusMap(options_.bus_map);
  const BusMapLayout layout =
      CheckBusMapLayout(map_, options_.bus_map.string(), options_.interfaces.size());
  for (std::size_t j = 0; j < kJoints; ++j) {
    joints_[j] = std::make_unique<Joint>();
    joints_[j]->layout.entry = &map_.drives[layout.drive[j]];
    joints_[j]->layout.bus = static_cast<int>(layout.drive_bus[j]);
  }
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const hil::SensorEntry& s = map_.sensors[layout.sensor[c]];
    sensors_[c] = std::make_unique<Sensor>();
    sensors_[c]->layout.entry = &s;
    sensors_[c]->layout.bus = static_cast<int>(layout.sensor_bus[c]);
    sensors_[c]->layout.profile = std::make_unique<hil::rft::RobotousRft>(s.rft);
  }

  // One channel, master and bring-up per bus that carries a device.
  hil::canopen::MasterOptions mo;
  mo.node_id = options_.bringup.master_node_id;
  mo.heartbeat_period_ns = std::int64_t{options_.bringup.master_heartbeat_ms} * 1'000'000;
  mo.sdo_timeout_ns = options_.sdo_timeout_ns;
  bool all_socketcan = true;
  for (std::size_t b = 0; b < map_.buses.size(); ++b) {
    const hil::BusEntry& entry = map_.buses[b];
    auto bus = std::make_unique<Bus>();
    bus->name = entry.name;
    bus->iface = options_.interfaces.empty() ? entry.name : options_.interfaces[b];
    hil::SocketCanOptions so;
    so.receive_own = !options_.bus_log.empty();  // the bus log holds our own frames too
    bus->channel = factory_ ? factory_(entry, bus->iface)
                            : std::make_unique<hil::SocketCanChannel>(bus->iface, so);
    if (dynamic_cast<hil::SocketCanChannel*>(bus->channel.get()) == nullptr) all_socketcan = false;
    bus->sink = std::make_unique<hil::canopen::BatchingSink>(*bus->channel);
    bus->master = std::make_unique<hil::canopen::Master>(*bus->sink, mo);
    const bool has_drive =
        std::any_of(map_.drives.begin(), map_.drives.end(),
                    [&](const hil::DriveEntry& d) { return d.bus == entry.name; });
    if (has_drive) {
      bus->bringup = std::make_unique<hil::DriveBringup>(
          *bus->master, map_, entry.name, options_.bus_map.parent_path(), EffectiveBringup());
    }
    buses_.push_back(std::move(bus));
  }
  for (auto& j : joints_) {
    Bus& bus = *buses_[static_cast<std::size_t>(j->layout.bus)];
    j->layout.image = bus.bringup->Image(j->layout.entry->node);
    j->layout.has_tpdo2 = j->layout.entry->pdos.tpdo[1].has_value();
    j->layout.max_per_mille = j->layout.image->Get<std::uint16_t>(kMaxTorque, 0).value_or(1000);
    j->layout.per_mille_per_nm = 1e6 / (static_cast<double>(j->layout.entry->rated_torque_mnm) *
                                        j->layout.entry->gear_ratio);
    j->cycle.state.node = j->layout.entry->node;
    j->cycle.state.bus = static_cast<std::uint8_t>(j->layout.bus);
  }
  for (std::size_t c = 0; c < sensors_.size(); ++c) {
    buses_[static_cast<std::size_t>(sensors_[c]->layout.bus)]->sensors.push_back(
        static_cast<int>(c));
  }
  if (!options_.bus_log.empty()) {
    bus_log_ = std::make_unique<hil::CandumpRecorder>(options_.bus_log);
  }
  if (all_socketcan && buses_.size() > 1) {
    poller_ = std::make_unique<hil::SocketCanPoller>();
    for (auto& b : buses_) poller_->Add(*dynamic_cast<hil::SocketCanChannel*>(b->channel.get()));
  }
  configured_ = true;
}

const hil::canopen::MasterStats& ExoskeletonHardware::MasterStatsOf(int bus) const noexcept {
  return buses_[static_cast<std::size_t>(bus)]->master->Stats();
}

const hil::DriveEntry& ExoskeletonHardware::DriveOf(int joint) const noexcept {
  return *joints_[static_cast<std::size_t>(joint)]->layout.entry;
}

}  // namespace exo::controller
