#include <algorithm>
#include <span>
#include <stdexcept>
#include <string>

#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/sim/devices/sim_ft_sensor.hpp"

namespace exo::sim::devices {
namespace {

std::unique_ptr<hil::rft::FtSensorProfile> MakeProfile(const hil::SensorEntry& entry) {
  if (entry.profile == "robotous-rft") {
    try {
      return std::make_unique<hil::rft::RobotousRft>(entry.rft);
    } catch (const std::exception& e) {
      throw std::runtime_error("sensor " + entry.name + ": " + e.what());
    }
  }
  throw std::runtime_error("sensor " + entry.name + ": profile '" + entry.profile +
                           "' is not emulated (expected robotous-rft)");
}

FtSensorParams WithDeviceRanges(FtSensorParams p, const hil::SensorEntry& entry) {
  p.name = entry.name;
  p.force_range_n = entry.rft.force_range_n;
  p.torque_range_nm = entry.rft.torque_range_nm;
  return p;
}

/// The wire's full scale: int16 counts / counts per unit.
constexpr double kFullScaleN = 32767.0 / hil::rft::kRftForceCountsPerN;
constexpr double kFullScaleNm = 32767.0 / hil::rft::kRftTorqueCountsPerNm;

/// splitmix64 (Steele, Lea, Flood 2014): a small, seedable, well-mixed generator.
std::uint64_t SplitMix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

}  // namespace

SimFtSensor::SimFtSensor(const hil::SensorEntry& entry, FtSensorParams model,
                         hil::canopen::FrameSink& sink)
    : entry_(entry),
      profile_(MakeProfile(entry)),
      model_(WithDeviceRanges(std::move(model), entry)),
      sink_(&sink),
      garbage_state_(model_.params().seed ^ 0xFA17'0000'0000ULL) {
  hil::rft::RftParams wide = entry.rft;
  wide.force_range_n = kFullScaleN;
  wide.torque_range_nm = kFullScaleNm;
  garbage_encoder_ = std::make_unique<hil::rft::RobotousRft>(wide);
  wire_ = profile_.get();
  serial_ = entry.serial.empty() ? "SIM-" + entry.name : entry.serial;
}

SimFtSensor::~SimFtSensor() = default;

bool SimFtSensor::HandleFrame(const hil::CanFrame& frame) noexcept {
  switch (wire_->DecodeCommand(frame)) {
    case hil::rft::SensorCommand::kNotForThisSensor: return false;
    case hil::rft::SensorCommand::kStart:
      ++stats_.start_commands;
      streaming_ = true;
      return true;
    case hil::rft::SensorCommand::kStop:
      ++stats_.stop_commands;
      streaming_ = false;
      return true;
    case hil::rft::SensorCommand::kReadIdentity: {
      if (fault_ == SensorFault::kSilent) return true;
      std::array<hil::CanFrame, hil::rft::kMaxResponseFrames> frames;
      const hil::rft::EncodeResult r = wire_->EncodeIdentity(serial_, frames);
      for (std::size_t i = 0; i < r.frames; ++i) {
        if (sink_->Send(frames[i]) != hil::SendStatus::kOk) ++stats_.tx_failed;
      }
      ++stats_.identity_reads;
      return true;
    }
    case hil::rft::SensorCommand::kMalformed: ++stats_.malformed; return true;
  }
  return false;
}

void SimFtSensor::Update(double time_s, const Wrench& true_wrench) noexcept {
  true_wrench_ = true_wrench;
  if (drift_rate_ == 0.0) {
    drift_n_ = 0.0;
    model_.Update(time_s, true_wrench);
    return;
  }
  drift_n_ = drift_rate_ * std::max(0.0, time_s - drift_t0_);
  Wrench w = true_wrench;
  for (std::size_t a = 0; a < 3; ++a) w[a] += drift_n_;
  model_.Update(time_s, w);
}

void SimFtSensor::SetFault(SensorFault fault) noexcept {
  if (fault == SensorFault::kStuck && fault_ != SensorFault::kStuck && last_frames_ == 0) {
    // Nothing sent yet: the sensor sticks at the reading it holds now.
    const FtSample& held = model_.output();
    last_frames_ = wire_->EncodeReading(held.wrench, held.overload_mask, last_).frames;
  }
  fault_ = fault;
}

void SimFtSensor::OnSync() noexcept {
  if (!streaming_) return;
  if (fault_ != SensorFault::kNone) ++stats_.faulted;
  if (fault_ == SensorFault::kSilent) return;
  std::array<hil::CanFrame, hil::rft::kMaxResponseFrames> frames;
  hil::rft::EncodeResult r;
  const hil::rft::Wrench& held = model_.output().wrench;
  if (fault_ == SensorFault::kStuck) {
    frames = last_;
    r.frames = static_cast<std::uint8_t>(last_frames_);
  } else if (fault_ == SensorFault::kSaturated) {
    hil::rft::Wrench w{};
    for (std::size_t a = 0; a < w.size(); ++a) {
      const double range = a < 3 ? entry_.rft.force_range_n : entry_.rft.torque_range_nm;
      w[a] = (held[a] < 0.0 ? -2.0 : 2.0) * range;  // far beyond: the encoder clips and flags
    }
    r = wire_->EncodeReading(w, frames);
  } else if (fault_ == SensorFault::kGarbage) {
    // Every axis beyond its range by a pseudo-random margin, within the wire's int16: encoded
    // with a range of the wire's full scale so no overload flag is set.
    hil::rft::Wrench w{};
    for (std::size_t a = 0; a < w.size(); ++a) {
      const double range = a < 3 ? entry_.rft.force_range_n : entry_.rft.torque_range_nm;
      const double full = a < 3 ? kFullScaleN : kFullScaleNm;
      const std::uint64_t u = SplitMix64(garbage_state_);
      const double frac = static_cast<double>(u >> 11U) * 0x1.0p-53;  // [0, 1)
      const double mag = range + (0.05 + 0.9 * frac) * (full - range);
      w[a] = (u & 1U) != 0 ? -mag : mag;
    }
    r = garbage_encoder_->EncodeReading(w, frames);
  } else {
    // The model's saturation goes out as the profile's overload flags: its clipped values sit
    // exactly at the range, where the encoder alone would not flag them.
    r = wire_->EncodeReading(held, model_.output().overload_mask, frames);
    last_ = frames;
    last_frames_ = r.frames;
  }
  bool ok = r.frames > 0;
  for (std::size_t i = 0; i < r.frames; ++i) {
    if (sink_->Send(frames[i]) != hil::SendStatus::kOk) {
      ++stats_.tx_failed;
      ok = false;
    }
  }
  if (ok) ++stats_.readings_sent;
  if (r.overload_mask != 0) ++stats_.overloads;
}

}  // namespace exo::sim::devices
