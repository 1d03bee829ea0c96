#pragma once
// The test bench of tests/controller/runtime: nine emulated CiA 402 drives
// (config/devices/cst_drive.eds, the default bus map) with a recording plant and three emulated
// Robotous RFT sensors on an in-process VirtualBus, and a simulated clock that runs them while the
// hardware waits.
#include <algorithm>
#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/controller/runtime/exoskeleton_hardware.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/bus_map_drive.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/virtual_bus.hpp"

namespace exo::controller::testing {

inline constexpr std::int64_t kMs = 1'000'000;
inline constexpr double kPi = 3.14159265358979323846;
inline std::filesystem::path SourceDir() { return EXO_SOURCE_DIR; }

// Records the command of each SYNC and reports a settable joint state.
struct TestPlant final : hil::cia402::DrivePlant {
  void OnSync(const hil::cia402::PlantCommand& command,
              hil::cia402::PlantState& state) noexcept override {
    last = command;
    state.position_counts = position_counts;
    state.velocity_counts_s = velocity_counts_s;
    state.torque_per_mille = command.torque_per_mille;
  }
  hil::cia402::PlantCommand last;
  std::int32_t position_counts = 0;
  std::int32_t velocity_counts_s = 0;
};

struct EmulatedDrive {
  EmulatedDrive(hil::VirtualBus& bus, const hil::DriveEntry& entry)
      : channel(bus.Open()),
        sink(*channel),
        drive(hil::cia402::MakeBusMapDrive(entry, SourceDir() / "config/can", sink)) {
    drive->SetPlant(&plant);
  }
  std::unique_ptr<hil::VirtualBus::Channel> channel;
  hil::canopen::ChannelSink sink;
  TestPlant plant;
  std::unique_ptr<hil::cia402::Cia402Drive> drive;
  bool silent = false;  // frames to it are lost (it sees no SYNC, sends no TPDO)
};

// An RFT sensor: 0x0B starts, 0x0C stops, 0x02 answers `serial` (the bus map's); while on,
// one reading per SYNC.
struct EmulatedSensor {
  EmulatedSensor(hil::VirtualBus& bus, const hil::SensorEntry& entry)
      : channel(bus.Open()), profile(entry.rft), serial(entry.serial) {}
  void Handle(const hil::CanFrame& f) {
    const auto c = profile.DecodeCommand(f);
    if (c == hil::rft::SensorCommand::kStart) streaming = true;
    if (c == hil::rft::SensorCommand::kStop) streaming = false;
    if (c == hil::rft::SensorCommand::kReadIdentity && answer_identity) {
      std::array<hil::CanFrame, hil::rft::kMaxResponseFrames> out{};
      const auto r = profile.EncodeIdentity(serial, out);
      for (std::uint8_t i = 0; i < r.frames; ++i) (void)channel->Send(out[i]);
    }
    if (f.id == 0x080 && !f.remote && streaming && send_readings) {
      std::array<hil::CanFrame, hil::rft::kMaxResponseFrames> out{};
      const auto r = profile.EncodeReading(wrench, out);
      for (std::uint8_t i = 0; i < r.frames; ++i) (void)channel->Send(out[i]);
    }
  }
  std::unique_ptr<hil::VirtualBus::Channel> channel;
  hil::rft::RobotousRft profile;
  hil::rft::Wrench wrench{};
  std::string serial;
  bool answer_identity = true;
  bool send_readings = true;
  bool streaming = false;
};

// The bench: devices on a VirtualBus, a simulated clock that runs them while the hardware waits.
class Bench final : public RuntimeClock {
 public:
  Bench() : map_(hil::LoadBusMap(SourceDir() / "config/can/bus_map.yaml")) {}

  // Creates the devices (leaving out drive `absent_node` and sensor `absent_sensor`) and the
  // hardware, configured.
  /// The factory that opens the bench's bus for every bus of the map.
  ChannelFactory Factory() {
    return [this](const hil::BusEntry&, const std::string&) { return bus_.Open(); };
  }
  /// Creates the devices only (for a ControllerRuntime that builds its own hardware); call
  /// StartDevices() after the hardware was configured.
  void CreateDevices() {
    for (const auto& d : map_.drives) drives_.push_back(std::make_unique<EmulatedDrive>(bus_, d));
    for (const auto& s : map_.sensors)
      sensors_.push_back(std::make_unique<EmulatedSensor>(bus_, s));
  }
  void StartDevices() {
    for (auto& d : drives_) d->drive->Start(now_);
  }

  void Create(std::uint8_t absent_node = 0, const std::string& absent_sensor = "") {
    for (const auto& d : map_.drives) {
      if (d.node != absent_node) drives_.push_back(std::make_unique<EmulatedDrive>(bus_, d));
    }
    for (const auto& s : map_.sensors) {
      if (s.name != absent_sensor) sensors_.push_back(std::make_unique<EmulatedSensor>(bus_, s));
    }
    HardwareOptions o;
    o.bus_map = SourceDir() / "config/can/bus_map.yaml";
    o.bringup.master_node_id = 127;
    o.bringup.master_heartbeat_ms = 100;
    hw_ = std::make_unique<ExoskeletonHardware>(
        o, [this](const hil::BusEntry&, const std::string&) { return bus_.Open(); });
    hw_->Configure();
    for (auto& d : drives_) d->drive->Start(now_);
  }

  std::int64_t Now() noexcept override { return now_; }
  void Wait(ExoskeletonHardware&, std::int64_t timeout_ns) noexcept override {
    now_ += std::clamp<std::int64_t>(timeout_ns, 100'000, kMs);
    RunDevices();
  }

  void RunDevices() {
    hil::ReceivedFrame rf;
    for (auto& d : drives_) {
      while (d->channel->Receive(rf)) {
        if (!d->silent) d->drive->HandleFrame(rf.frame, now_);
      }
      d->drive->Poll(now_);
    }
    for (auto& s : sensors_) {
      while (s->channel->Receive(rf)) s->Handle(rf.frame);
    }
    if (each_tick) each_tick();
  }

  // One cycle as the runtime runs it: SYNC, frames until complete or one period, Read.
  HardwareState Cycle() {
    HardwareState st;
    const std::int64_t start = now_;
    hw_->StartCycle(start);
    while (!hw_->CycleComplete() && now_ - start < 12'500'000) {
      Wait(*hw_, kMs);
      hw_->Spin(now_);
    }
    hw_->Read(st);
    return st;
  }

  EmulatedDrive& Drive(std::uint8_t node) {
    for (auto& d : drives_) {
      if (d->drive->node().NodeId() == node) return *d;
    }
    throw std::out_of_range("no drive");
  }
  EmulatedSensor& Sensor(std::size_t i) { return *sensors_[i]; }
  [[nodiscard]] bool AnyEnabled() const {
    for (const auto& d : drives_) {
      if (d->drive->state() == hil::cia402::State::kOperationEnabled) return true;
    }
    return false;
  }

  ExoskeletonHardware& hw() { return *hw_; }
  std::function<void()> each_tick;

 private:
  hil::VirtualBus bus_{"vcan0"};
  hil::BusMap map_;
  std::vector<std::unique_ptr<EmulatedDrive>> drives_;
  std::vector<std::unique_ptr<EmulatedSensor>> sensors_;
  std::unique_ptr<ExoskeletonHardware> hw_;
  std::int64_t now_ = 1'000 * kMs;
};

}  // namespace exo::controller::testing
