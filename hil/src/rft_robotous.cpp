#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "exo/hil/rft/robotous_rft.hpp"

namespace exo::hil::rft {
namespace {

constexpr std::size_t kFrameBytes = 8;

bool IsClassic8(const CanFrame& f) noexcept {
  return !f.remote && !f.fd && !f.error && !f.extended && f.len == kFrameBytes;
}

double Scale(std::size_t axis) noexcept {
  return axis < 3 ? kRftForceCountsPerN : kRftTorqueCountsPerNm;
}

}  // namespace

RobotousRft::RobotousRft(const RftParams& params)
    : params_(params), response_ids_{params.ids.response1, params.ids.response2} {
  const RftIds& i = params.ids;
  for (const std::uint32_t id : {i.command, i.response1, i.response2}) {
    if (id > kCanSffMask) {
      std::ostringstream msg;
      msg << "RFT sensor: id 0x" << std::hex << id << " is not an 11-bit CAN id (max 0x7FF)";
      throw std::invalid_argument(msg.str());
    }
  }
  if (i.command == i.response1 || i.command == i.response2 || i.response1 == i.response2) {
    throw std::invalid_argument("RFT sensor: command, response 1 and response 2 ids must differ");
  }
  constexpr double kInt16Max = std::numeric_limits<std::int16_t>::max();
  if (!(params.force_range_n > 0.0 && params.force_range_n <= kInt16Max / kRftForceCountsPerN)) {
    throw std::invalid_argument("RFT sensor: force range must be in (0, 655.34] N, got " +
                                std::to_string(params.force_range_n));
  }
  if (!(params.torque_range_nm > 0.0 &&
        params.torque_range_nm <= kInt16Max / kRftTorqueCountsPerNm)) {
    throw std::invalid_argument("RFT sensor: torque range must be in (0, 16.3835] N m, got " +
                                std::to_string(params.torque_range_nm));
  }
}

CanFrame RobotousRft::StartCommand() const noexcept {
  return CanFrame::Classic(params_.ids.command, {kRftStart, 0, 0, 0, 0, 0, 0, 0});
}

CanFrame RobotousRft::StopCommand() const noexcept {
  return CanFrame::Classic(params_.ids.command, {kRftStop, 0, 0, 0, 0, 0, 0, 0});
}

CanFrame RobotousRft::IdentityCommand() const noexcept {
  return CanFrame::Classic(params_.ids.command, {kRftReadSerial, 0, 0, 0, 0, 0, 0, 0});
}

SensorCommand RobotousRft::DecodeCommand(const CanFrame& f) const noexcept {
  if (f.error || f.extended || f.id != params_.ids.command) {
    return SensorCommand::kNotForThisSensor;
  }
  if (!IsClassic8(f)) return SensorCommand::kMalformed;
  for (std::size_t b = 1; b < kFrameBytes; ++b) {
    if (f.data[b] != 0) return SensorCommand::kMalformed;
  }
  if (f.data[0] == kRftStart) return SensorCommand::kStart;
  if (f.data[0] == kRftStop) return SensorCommand::kStop;
  if (f.data[0] == kRftReadSerial) return SensorCommand::kReadIdentity;
  return SensorCommand::kMalformed;
}

EncodeResult RobotousRft::EncodeIdentity(std::string_view identity,
                                         std::span<CanFrame> out) const noexcept {
  EncodeResult r;
  if (out.size() < 2) return r;
  std::array<std::uint8_t, kRftResponseBytes> b{};
  b[0] = kRftReadSerial;
  for (std::size_t i = 0; i < identity.size() && i < kRftSerialChars; ++i) {
    b[1 + i] = static_cast<std::uint8_t>(identity[i]);
  }
  const std::span<const std::uint8_t> bytes(b);
  out[0] = CanFrame::Classic(params_.ids.response1, bytes.subspan(0, kFrameBytes));
  out[1] = CanFrame::Classic(params_.ids.response2, bytes.subspan(kFrameBytes, kFrameBytes));
  r.frames = 2;
  return r;
}

EncodeResult RobotousRft::EncodeReading(const Wrench& w, std::uint8_t overload_mask,
                                        std::span<CanFrame> out) const noexcept {
  EncodeResult r;
  if (out.size() < 2) return r;
  std::array<std::uint8_t, kRftResponseBytes> b{};
  b[0] = kRftStart;
  // The sensor's own saturation (values already clipped to the range) is an overload too.
  auto range_flags = static_cast<std::uint8_t>(overload_mask & 0x3FU);
  std::uint8_t wire_flags = 0;
  for (std::size_t axis = 0; axis < kAxes; ++axis) {
    const auto bit = static_cast<std::uint8_t>(1U << axis);
    const double range = axis < 3 ? params_.force_range_n : params_.torque_range_nm;
    double v = w[axis];
    std::int16_t raw = 0;
    if (std::isnan(v)) {
      wire_flags = static_cast<std::uint8_t>(wire_flags | bit);
    } else {
      if (v > range || v < -range) {
        range_flags = static_cast<std::uint8_t>(range_flags | bit);
        v = v > 0 ? range : -range;
      }
      const double counts = std::round(v * Scale(axis));
      constexpr double kMax = std::numeric_limits<std::int16_t>::max();
      constexpr double kMin = std::numeric_limits<std::int16_t>::min();
      if (counts > kMax || counts < kMin) {
        wire_flags = static_cast<std::uint8_t>(wire_flags | bit);
        raw = counts > 0 ? std::numeric_limits<std::int16_t>::max()
                         : std::numeric_limits<std::int16_t>::min();
      } else {
        raw = static_cast<std::int16_t>(counts);
      }
    }
    PutBe<std::int16_t>(b, 1 + 2 * axis, raw);
  }
  b[13] = range_flags;
  b[14] = wire_flags;
  b[15] = 0;
  const std::span<const std::uint8_t> bytes(b);
  out[0] = CanFrame::Classic(params_.ids.response1, bytes.subspan(0, kFrameBytes));
  out[1] = CanFrame::Classic(params_.ids.response2, bytes.subspan(kFrameBytes, kFrameBytes));
  r.frames = 2;
  r.overload_mask = static_cast<std::uint8_t>(range_flags | wire_flags);
  return r;
}

FtReading RobotousRft::DecodeResponseBytes(
    std::span<const std::uint8_t, kRftResponseBytes> b) noexcept {
  FtReading r;
  for (std::size_t axis = 0; axis < kAxes; ++axis) {
    r.wrench[axis] = GetBe<std::int16_t>(b, 1 + 2 * axis) / Scale(axis);
  }
  r.status = {b[13], b[14], b[15], 0};
  r.overload_mask = static_cast<std::uint8_t>((b[13] | b[14]) & 0x3FU);
  return r;
}

DecodeStatus RobotousRft::Decode(const CanFrame& f, FtDecodeState& s,
                                 FtReading& out) const noexcept {
  if (f.error || f.extended) return DecodeStatus::kNotForThisSensor;
  if (f.id == params_.ids.response1) {
    if (!IsClassic8(f) || (f.data[0] != kRftStart && f.data[0] != kRftReadSerial)) {
      ++s.dropped_malformed;
      return DecodeStatus::kDropped;
    }
    if (s.parts != 0) ++s.dropped_unpaired;
    std::copy_n(f.data.begin(), kFrameBytes, s.buffer.begin());
    s.parts = 1;
    s.pending_answer = f.data[0];
    return DecodeStatus::kPending;
  }
  if (f.id == params_.ids.response2) {
    if (s.parts == 0) {
      ++s.dropped_orphan;
      return DecodeStatus::kDropped;
    }
    s.parts = 0;
    if (!IsClassic8(f)) {
      ++s.dropped_malformed;
      ++s.dropped_unpaired;
      return DecodeStatus::kDropped;
    }
    std::copy_n(f.data.begin(), kFrameBytes, s.buffer.begin() + kFrameBytes);
    if (s.pending_answer == kRftReadSerial) {
      // The serial number: bytes 1..15 up to the first 0x00; anything not printable ASCII
      // makes the answer malformed (it cannot equal a bus map's serial).
      std::uint8_t n = 0;
      while (n < kRftSerialChars && s.buffer[1 + n] != 0) {
        if (s.buffer[1 + n] < 0x20 || s.buffer[1 + n] > 0x7E) {
          ++s.dropped_malformed;
          return DecodeStatus::kDropped;  // the last good identity is kept
        }
        ++n;
      }
      for (std::uint8_t i = 0; i < n; ++i) s.identity[i] = static_cast<char>(s.buffer[1 + i]);
      s.identity_length = n;
      ++s.identities;
      return DecodeStatus::kIdentity;
    }
    out = DecodeResponseBytes(
        std::span<const std::uint8_t, kRftResponseBytes>(s.buffer.data(), kRftResponseBytes));
    ++s.readings;
    return DecodeStatus::kReading;
  }
  return DecodeStatus::kNotForThisSensor;
}

}  // namespace exo::hil::rft
