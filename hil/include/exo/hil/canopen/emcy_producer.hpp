#pragma once
/// @file
/// The EMCY producer of a CANopen slave (CiA 301 7.2.7) and the error state it reports: the
/// error register 0x1001, the pre-defined error field 0x1003 (newest error at sub 1, sub 0 =
/// count), the CiA 402 error code 0x603F when present, and the EMCY frames on the COB-ID of
/// 0x1014 (default 0x80 + node id, bit 31 disables) spaced by the inhibit time 0x1015
/// [100 us], up to kQueueCapacity waiting. Part of SlaveNode (slave_node.hpp), which decides
/// from the NMT state whether EMCYs may be sent; public so that it can be tested alone.
///
/// Configuration (constructor) throws OdError for a missing 0x1001 or a communication object
/// of the wrong data type; run time is noexcept and allocates nothing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/object_dictionary.hpp"
#include "exo/hil/canopen/types.hpp"

namespace exo::hil::canopen {

/// See the file comment. Times are on the owner's monotonic clock [ns].
class EmcyProducer {
 public:
  /// EMCYs that can wait for the inhibit time to pass.
  static constexpr std::size_t kQueueCapacity = 8;

  /// Counters since construction.
  struct Stats {
    std::uint64_t sent = 0;     ///< EMCY frames handed to the sink
    std::uint64_t dropped = 0;  ///< EMCYs not sent (not allowed, 0x1014 invalid, queue full,
                                ///< or queued when the node stopped)
  };

  /// @param od the node's dictionary (0x1001 mandatory; 0x1003, 0x1014, 0x1015, 0x603F
  /// optional); must outlive the producer. @param node_id 1..127 (default EMCY COB-ID).
  /// @param sink where the frames go; must outlive the producer.
  /// Throws OdError when 0x1001 is missing or an object has the wrong data type.
  EmcyProducer(ObjectDictionary& od, std::uint8_t node_id, FrameSink& sink);

  /// Reads the COB-ID (0x1014) and the inhibit time (0x1015) from the dictionary.
  void Reload() noexcept;
  /// SDO write rules of the objects it owns: writing sub 0 of 0x1003 other than 0, and a 0x1014
  /// naming a 29-bit or (while valid) a restricted COB-ID give kValueRangeExceeded.
  /// @returns kNone for anything else. `value` is the written value (up to 4 bytes, LE).
  [[nodiscard]] SdoAbortCode ValidateWrite(std::uint16_t index, std::uint8_t sub,
                                           std::uint32_t value) const noexcept;
  /// After an SDO write: 0x1003 sub 0 (= 0) clears the history, 0x1014 / 0x1015 reload.
  void Written(std::uint16_t index, std::uint8_t sub) noexcept;

  /// Raises an error: ORs `register_bits` | generic into 0x1001, stores `code` in 0x603F and
  /// pushes it to 0x1003 (when present), and sends the EMCY (code, 0x1001, up to 5
  /// manufacturer bytes) now or, while the inhibit time runs, later from Poll().
  /// @param may_send false when the NMT state forbids EMCY (counted as dropped).
  /// @returns kOk when sent or queued; kBufferFull when not sent (not allowed, 0x1014 invalid,
  /// queue full); else the sink's status. The dictionary is updated regardless.
  SendStatus Signal(std::uint16_t code, std::uint8_t register_bits,
                    std::span<const std::uint8_t> manufacturer, bool may_send,
                    std::int64_t now_ns) noexcept;
  /// Clears `register_bits` from 0x1001 (the generic bit too when no other bit remains) and,
  /// when 0x1001 becomes 0, sets 0x603F to 0 and sends the error-reset EMCY (code 0x0000).
  SendStatus Clear(std::uint8_t register_bits, bool may_send, std::int64_t now_ns) noexcept;
  /// Sends the waiting EMCYs whose inhibit time has passed. @returns the last sink status.
  SendStatus Poll(std::int64_t now_ns) noexcept;
  /// Entering stopped: the waiting EMCYs are discarded and counted as dropped.
  void DropQueued() noexcept;
  /// NMT reset: the waiting EMCYs are discarded (not counted) and the inhibit time restarts.
  void Reset() noexcept;

  /// The current error register 0x1001.
  [[nodiscard]] std::uint8_t ErrorRegister() const noexcept;
  /// Number of error history entries (0x1003 subs 1..n; 0 when 0x1003 is missing).
  [[nodiscard]] std::uint8_t HistoryCapacity() const noexcept { return history_capacity_; }
  /// EMCYs waiting for the inhibit time.
  [[nodiscard]] std::size_t Queued() const noexcept { return count_; }
  /// The 11-bit COB-ID and validity of 0x1014 as last loaded.
  [[nodiscard]] std::uint32_t CobId() const noexcept { return cob_id_; }
  [[nodiscard]] bool Enabled() const noexcept { return valid_; }
  [[nodiscard]] const Stats& GetStats() const noexcept { return stats_; }

 private:
  SendStatus Queue(const EmcyMessage& m, bool may_send, std::int64_t now_ns) noexcept;

  ObjectDictionary& od_;
  std::uint8_t node_id_;
  FrameSink& sink_;
  EntryRef<std::uint8_t> error_register_{};
  std::optional<EntryRef<std::uint16_t>> device_error_code_;
  std::uint8_t history_capacity_ = 0;

  bool valid_ = true;
  std::uint32_t cob_id_ = 0;
  std::int64_t inhibit_ns_ = 0;
  std::int64_t last_sent_ns_ = 0;
  bool sent_once_ = false;
  std::array<EmcyMessage, kQueueCapacity> queue_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  Stats stats_;
};

}  // namespace exo::hil::canopen
