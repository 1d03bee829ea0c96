#pragma once
/// @file
/// The interface of a 6-axis force/torque sensor's CAN protocol ("profile"), both sides: the
/// host (controller) that commands the sensor and decodes its readings, and the sensor (the
/// simulator's emulator) that decodes commands and encodes readings.
///
/// A profile object holds only constant parameters (identifiers, scaling, range); the host's
/// reassembly state lives in FtDecodeState, owned by the caller (one per sensor). Every method
/// is noexcept, allocation-free and real-time safe. Another protocol (ATI Net CAN next) is one
/// more class implementing this interface plus its DBC file.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "exo/hil/can_frame.hpp"

namespace exo::hil::rft {

/// A wrench in the sensor frame: {Fx, Fy, Fz [N], Tx, Ty, Tz [N m]}.
using Wrench = std::array<double, 6>;
/// Number of axes of a Wrench; axis i of an overload mask is bit i (0 = Fx ... 5 = Tz).
inline constexpr std::size_t kAxes = 6;

/// Most CAN frames any profile uses for one reading.
inline constexpr std::size_t kMaxResponseFrames = 4;
/// Most response bytes any profile reassembles for one reading.
inline constexpr std::size_t kMaxResponseBytes = 64;
/// Longest identity (serial number) any profile reports [characters].
inline constexpr std::size_t kMaxIdentityChars = 32;

/// What a sensor was asked to do (sensor side).
enum class SensorCommand : std::uint8_t {
  kNotForThisSensor,  ///< the frame is not on this sensor's command identifier
  kStart,             ///< start continuous output
  kStop,              ///< stop continuous output
  kReadIdentity,      ///< answer with the sensor's identity (serial number)
  kMalformed,         ///< on the command identifier but not a command this profile knows
};

/// Result of encoding one reading (sensor side).
struct EncodeResult {
  std::uint8_t frames = 0;         ///< frames written to the output span (0: span too small)
  std::uint8_t overload_mask = 0;  ///< bit i: axis i was clipped (range or wire limit, or NaN)
};

/// One decoded reading (host side).
struct FtReading {
  Wrench wrench{};                 ///< [N, N m], already scaled
  std::uint8_t overload_mask = 0;  ///< bit i: axis i at/over its range (see the profile's doc)
  std::array<std::uint8_t, 4> status{};  ///< the profile's raw status bytes, zero-padded
};

/// Outcome of feeding one frame to the host-side decoder.
enum class DecodeStatus : std::uint8_t {
  kNotForThisSensor,  ///< identifier not one of this sensor's response identifiers
  kPending,           ///< a first part was stored; the reading needs more frames
  kReading,           ///< a complete reading was written to the output
  kIdentity,          ///< a complete identity answer: FtDecodeState::identity
  kDropped,           ///< the frame (or a pending part) was dropped; see FtDecodeState
};

/// Host-side reassembly state of one sensor, plus drop counters (monotonic).
struct FtDecodeState {
  std::array<std::uint8_t, kMaxResponseBytes> buffer{};
  std::uint8_t parts = 0;           ///< response frames collected for the pending reading
  std::uint8_t pending_answer = 0;  ///< the profile's code of the answer being collected
  /// The last identity answer (serial number, printable ASCII), `identity_length` characters.
  std::array<char, kMaxIdentityChars> identity{};
  std::uint8_t identity_length = 0;
  std::uint64_t identities = 0;         ///< identity answers decoded
  std::uint64_t readings = 0;           ///< complete readings returned
  std::uint64_t dropped_orphan = 0;     ///< later part without the parts before it
  std::uint64_t dropped_unpaired = 0;   ///< first part never completed (a new first came)
  std::uint64_t dropped_malformed = 0;  ///< wrong length, RTR/FD frame, or wrong command byte
};

/// A force/torque sensor CAN protocol. See the file comment.
class FtSensorProfile {
 public:
  FtSensorProfile() = default;
  FtSensorProfile(const FtSensorProfile&) = delete;
  FtSensorProfile& operator=(const FtSensorProfile&) = delete;
  virtual ~FtSensorProfile() = default;

  /// Short profile name, e.g. "robotous-rft".
  [[nodiscard]] virtual std::string_view Name() const noexcept = 0;
  /// The identifier the host sends commands on.
  [[nodiscard]] virtual std::uint32_t CommandId() const noexcept = 0;
  /// The identifiers the sensor answers on, in transmission order.
  [[nodiscard]] virtual std::span<const std::uint32_t> ResponseIds() const noexcept = 0;

  /// Host side: the frame that starts continuous output.
  [[nodiscard]] virtual CanFrame StartCommand() const noexcept = 0;
  /// Host side: the frame that stops continuous output.
  [[nodiscard]] virtual CanFrame StopCommand() const noexcept = 0;
  /// Host side: the frame that asks the sensor for its identity (serial number): the bring-up
  /// compares it with the bus map's, so that a swapped cable is refused before anything moves.
  [[nodiscard]] virtual CanFrame IdentityCommand() const noexcept = 0;
  /// Host side: feeds one received frame; on kReading `out` holds the reading, on kIdentity
  /// `state.identity` the identity.
  virtual DecodeStatus Decode(const CanFrame& frame, FtDecodeState& state,
                              FtReading& out) const noexcept = 0;

  /// Sensor side: classifies a received frame.
  [[nodiscard]] virtual SensorCommand DecodeCommand(const CanFrame& frame) const noexcept = 0;
  /// Sensor side: encodes `wrench` [N, N m] as the response frames, in transmission order,
  /// saturating at the sensor's range and the wire's integer range. `overload_mask` (bit i =
  /// axis i) is the sensor's own saturation: axes its transducer found beyond the range, whose
  /// values in `wrench` are already clipped to the range (so the encoder cannot tell them from
  /// a reading exactly at the range). The profile reports them as overloaded in its overload
  /// indication, together with the axes it clips itself; EncodeResult::overload_mask has both.
  virtual EncodeResult EncodeReading(const Wrench& wrench, std::uint8_t overload_mask,
                                     std::span<CanFrame> out) const noexcept = 0;
  /// Sensor side: encodes the answer to an identity read (`identity`: printable ASCII,
  /// truncated to what the profile carries).
  virtual EncodeResult EncodeIdentity(std::string_view identity,
                                      std::span<CanFrame> out) const noexcept = 0;
  /// As above for a reading with no saturation of the sensor's own (overload only where the
  /// encoder clips).
  EncodeResult EncodeReading(const Wrench& wrench, std::span<CanFrame> out) const noexcept {
    return EncodeReading(wrench, 0, out);
  }
};

}  // namespace exo::hil::rft
