#pragma once
/// @file
/// The Robotous RFT CAN protocol, exohil's default F/T sensor profile (classic CAN, 11-bit ids).
///
/// Host -> sensor, command id, 8 bytes: byte 0 = 0x0B start continuous output, 0x0C stop,
/// 0x02 read serial number; bytes 1..7 = 0.
///
/// Answer to 0x02 (the sensor's identity), 16 bytes in two frames as below: byte 0 = 0x02,
/// bytes 1..15 = the serial number, ASCII, padded with 0x00 (Robotous's command set; the
/// other reads, model name 0x01, firmware 0x03, are not used).
///
/// Sensor -> host, 16 bytes in two 8-byte frames, first on response id 1 then on response id 2
/// (frame 1 carries bytes 0..7, frame 2 bytes 8..15):
///
/// | byte  | content                                   | scaling                 |
/// |-------|-------------------------------------------|-------------------------|
/// | 0     | 0x0B (the command being answered)         |                         |
/// | 1..2  | Fx, int16 big-endian                      | raw / 50 [N]            |
/// | 3..4  | Fy                                        | raw / 50 [N]            |
/// | 5..6  | Fz                                        | raw / 50 [N]            |
/// | 7..8  | Tx (byte 7 ends frame 1, byte 8 starts 2) | raw / 2000 [N m]        |
/// | 9..10 | Ty                                        | raw / 2000 [N m]        |
/// | 11..12| Tz                                        | raw / 2000 [N m]        |
/// | 13    | overload flags: bit i = axis i (0 Fx .. 5 Tz) exceeded the sensor's range and reads |
/// |       | the range limit; bits 6..7 = 0                                                    |
/// | 14    | wire-saturation flags: bit i = axis i did not fit int16 (or was NaN) and reads the  |
/// |       | int16 limit (0 for NaN); bits 6..7 = 0. Always 0 with the default ranges.           |
/// | 15    | reserved, 0                                                                         |
///
/// Note the split: Tx straddles the two frames (its high byte is the last byte of frame 1).
/// FtReading::overload_mask is byte 13 | byte 14.
///
/// Byte 13 on encoding: an axis beyond the range given to EncodeReading() is clipped and
/// flagged; an axis in its `overload_mask` (the sensor's own saturation, its value already
/// clipped to the range by the sensor model) is flagged and encoded as given. A value exactly
/// at the range without its mask bit is not flagged (a true reading can round to the limit).

#include <array>

#include "exo/hil/rft/ft_sensor_profile.hpp"

namespace exo::hil::rft {

/// The three identifiers of one RFT sensor.
struct RftIds {
  std::uint32_t command = 0;
  std::uint32_t response1 = 0;
  std::uint32_t response2 = 0;
  friend bool operator==(const RftIds&, const RftIds&) = default;
};

/// Default identifier triples (those of CORC's upper-body exoskeleton).
inline constexpr RftIds kUpperArmIds{0xF0, 0xF1, 0xF2};
inline constexpr RftIds kForearmIds{0xE6, 0xE7, 0xE8};
inline constexpr RftIds kHandIds{0xEC, 0xED, 0xEE};

/// Constant parameters of one RFT sensor.
struct RftParams {
  RftIds ids = kUpperArmIds;
  double force_range_n = 50.0;   ///< |Fx|, |Fy|, |Fz| limit [N], > 0, <= 32767 / 50
  double torque_range_nm = 5.0;  ///< |Tx|, |Ty|, |Tz| limit [N m], > 0, <= 32767 / 2000
  friend bool operator==(const RftParams&, const RftParams&) = default;
};

/// Wire constants of the RFT protocol.
inline constexpr std::uint8_t kRftStart = 0x0B;
inline constexpr std::uint8_t kRftStop = 0x0C;
inline constexpr std::uint8_t kRftReadSerial = 0x02;
inline constexpr std::size_t kRftSerialChars = 15;  ///< bytes 1..15 of the answer
inline constexpr double kRftForceCountsPerN = 50.0;
inline constexpr double kRftTorqueCountsPerNm = 2000.0;
inline constexpr std::size_t kRftResponseBytes = 16;

/// The Robotous RFT profile. See the file comment.
class RobotousRft final : public FtSensorProfile {
 public:
  /// Throws std::invalid_argument when an id is not an 11-bit id, the three ids are not
  /// distinct, or a range is not in (0, int16 limit / scale].
  explicit RobotousRft(const RftParams& params);

  [[nodiscard]] const RftParams& params() const noexcept { return params_; }

  [[nodiscard]] std::string_view Name() const noexcept override { return "robotous-rft"; }
  [[nodiscard]] std::uint32_t CommandId() const noexcept override { return params_.ids.command; }
  [[nodiscard]] std::span<const std::uint32_t> ResponseIds() const noexcept override {
    return response_ids_;
  }
  [[nodiscard]] CanFrame StartCommand() const noexcept override;
  [[nodiscard]] CanFrame StopCommand() const noexcept override;
  [[nodiscard]] CanFrame IdentityCommand() const noexcept override;
  DecodeStatus Decode(const CanFrame& frame, FtDecodeState& state,
                      FtReading& out) const noexcept override;
  [[nodiscard]] SensorCommand DecodeCommand(const CanFrame& frame) const noexcept override;
  using FtSensorProfile::EncodeReading;
  EncodeResult EncodeReading(const Wrench& wrench, std::uint8_t overload_mask,
                             std::span<CanFrame> out) const noexcept override;
  EncodeResult EncodeIdentity(std::string_view identity,
                              std::span<CanFrame> out) const noexcept override;

  /// Decodes a complete 16-byte response (both frames' payloads concatenated).
  static FtReading DecodeResponseBytes(std::span<const std::uint8_t, kRftResponseBytes> b) noexcept;

 private:
  RftParams params_;
  std::array<std::uint32_t, 2> response_ids_;
};

}  // namespace exo::hil::rft
