#pragma once
/// @file
/// The PDO service of a CANopen slave (CiA 301 7.2.2 and 7.4.8): the RPDOs and TPDOs described
/// by the dictionary's communication (0x1400.., 0x1800..) and mapping (0x1600.., 0x1A00..)
/// parameters. It checks SDO writes to those objects (the remap procedure), compiles each valid
/// PDO's mapping to a PdoMap, writes received RPDOs into the dictionary (at once or latched
/// until SYNC), and sends TPDOs on SYNC, on RTR, on request, on a change of the mapped data,
/// on the event timer and once on entering operational, never sooner than the inhibit time
/// after the previous one. Part of SlaveNode (slave_node.hpp, whose file comment gives the
/// rules in full), which feeds it frames and NMT and SYNC events; public so that it can be
/// tested alone.
///
/// Configuration (constructor) throws OdError for a PDO object of the wrong data type or a
/// communication parameter without its mapping object; run time is noexcept and allocates
/// nothing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "exo/hil/can_frame.hpp"
#include "exo/hil/canopen/cob_id.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/object_dictionary.hpp"
#include "exo/hil/canopen/pdo.hpp"
#include "exo/hil/canopen/types.hpp"

namespace exo::hil::canopen {

/// Told when an RPDO's length error starts and ends (SlaveNode raises and clears EMCY 0x8210 /
/// 0x8220 with error register bit 4). Real-time path: noexcept, no allocation.
class PdoErrorListener {
 public:
  PdoErrorListener() = default;
  PdoErrorListener(const PdoErrorListener&) = delete;
  PdoErrorListener& operator=(const PdoErrorListener&) = delete;
  virtual ~PdoErrorListener() = default;
  /// An RPDO arrived with a DLC other than its mapped length, the first of an episode.
  /// @param emcy_code emcy::kPdoLength (shorter) or emcy::kPdoLengthExceeded (longer).
  /// @param manufacturer the EMCY's bytes 3..5: COB-ID low byte, COB-ID bits 8..10, the DLC.
  virtual void OnRpdoLengthError(std::uint16_t emcy_code,
                                 std::span<const std::uint8_t> manufacturer) noexcept = 0;
  /// An RPDO's length error ended (a correct RPDO, or its parameters were rewritten);
  /// PdoService::HasLengthError() already tells whether another one remains.
  virtual void OnRpdoLengthErrorEnded() noexcept = 0;
};

/// See the file comment. Times are on the owner's monotonic clock [ns].
class PdoService {
 public:
  /// Counters since construction.
  struct Stats {
    std::uint64_t rpdo_received = 0;        ///< RPDOs accepted
    std::uint64_t rpdo_dropped_length = 0;  ///< RPDOs of wrong DLC
    std::uint64_t rpdo_dropped_state = 0;   ///< RPDOs received while not operational
    std::uint64_t rpdo_writes_refused = 0;  ///< mapped values refused (limits or a hook's veto)
    std::uint64_t tpdo_sent = 0;            ///< TPDOs handed to the sink
    /// PDOs whose COB-ID says valid but whose stored mapping does not compile when the
    /// parameters are (re)loaded; such a PDO is kept invalid.
    std::uint64_t mapping_errors = 0;
  };

  /// @param od the dictionary holding the PDO parameters and the mapped objects; must outlive
  /// the service. @param sink where TPDOs go; must outlive the service. @param listener told of
  /// RPDO length errors (may be null); must outlive the service.
  /// Throws OdError when a PDO parameter has the wrong data type or a communication parameter
  /// has no mapping object.
  PdoService(ObjectDictionary& od, FrameSink& sink, PdoErrorListener* listener = nullptr);
  ~PdoService();
  PdoService(const PdoService&) = delete;
  PdoService& operator=(const PdoService&) = delete;
  PdoService(PdoService&&) = delete;
  PdoService& operator=(PdoService&&) = delete;

  // ---- configuration from the dictionary (run time: noexcept) ----

  /// Reloads every PDO from the dictionary (power-on and NMT resets). Length errors end without
  /// telling the listener (the owner resets the error state itself).
  void Reload(std::int64_t now_ns) noexcept;
  /// Whether SYNCs carry a counter (0x1019 != 0). A TPDO with a SYNC start value (0x18xx:6) then
  /// waits for the SYNC of that counter; takes effect when the TPDO next restarts (reload or
  /// entering operational).
  void SetSyncCounter(bool on) noexcept { sync_counter_ = on; }
  /// SDO write rules of 0x1400..0x1BFF (see slave_node.hpp). `value` is the written value (up
  /// to 4 bytes, LE). @returns kNone for other indices.
  [[nodiscard]] SdoAbortCode ValidateWrite(std::uint16_t index, std::uint8_t sub,
                                           std::uint32_t value) const noexcept;
  /// After an SDO write to `index` in 0x1400..0x1BFF: reloads that PDO (a length error it had
  /// ends and the listener is told). Other indices are ignored.
  void Written(std::uint16_t index, std::int64_t now_ns) noexcept;

  // ---- NMT ----

  /// Entering (true) or leaving (false) operational. Entering restarts every TPDO and requests
  /// the event-driven ones (types 254/255) once; leaving discards latched RPDOs.
  void SetOperational(bool operational, std::int64_t now_ns) noexcept;

  // ---- run time ----

  /// Acts on a frame whose id may be an RPDO (data frame) or a TPDO (RTR). Frames on other ids
  /// are ignored. RPDOs outside operational are counted in rpdo_dropped_state.
  void HandleFrame(const CanFrame& frame, std::int64_t now_ns) noexcept;
  /// First step at a SYNC: writes the latched synchronous RPDOs into the dictionary.
  void LatchSynchronousRpdos() noexcept;
  /// Last step at a SYNC with counter `counter` (0 when none): sends the synchronous TPDOs due
  /// and samples the type 252 ones.
  void SendSynchronousTpdos(std::uint8_t counter, std::int64_t now_ns) noexcept;
  /// Sends the event-driven TPDOs (types 254/255) that are requested, whose event timer expired
  /// or whose mapped data changed, once their inhibit time has passed.
  void Poll(std::int64_t now_ns) noexcept;
  /// Requests TPDO `n` (1..512): type 0 goes at the next SYNC, 254/255 now (or when the inhibit
  /// time has passed). Ignored for other types, invalid PDOs and outside operational.
  void TriggerTpdo(unsigned n, std::int64_t now_ns) noexcept;

  // ---- observation ----

  /// True while some RPDO's length error is outstanding.
  [[nodiscard]] bool HasLengthError() const noexcept { return length_errors_ != 0; }
  /// Number of RPDOs / TPDOs the dictionary describes (valid or not).
  [[nodiscard]] std::size_t RpdoCount() const noexcept;
  [[nodiscard]] std::size_t TpdoCount() const noexcept;
  [[nodiscard]] const Stats& GetStats() const noexcept { return stats_; }

 private:
  struct Rpdo;
  struct Tpdo;

  void ReloadRpdo(Rpdo& r) noexcept;
  void ReloadTpdo(Tpdo& t, std::int64_t now_ns) noexcept;
  void RestartTpdo(Tpdo& t, std::int64_t now_ns) const noexcept;
  void RebuildIdTables() noexcept;
  [[nodiscard]] SdoAbortCode ValidateComm(PdoDirection d, std::uint16_t comm, std::uint8_t sub,
                                          std::uint32_t v, std::uint16_t map_index) const noexcept;
  [[nodiscard]] SdoAbortCode ValidateMap(PdoDirection d, std::uint16_t map_index, std::uint8_t sub,
                                         std::uint32_t v, std::uint16_t comm) const noexcept;
  void HandleRpdo(Rpdo& r, const CanFrame& f) noexcept;
  void Unpack(const Rpdo& r, std::span<const std::uint8_t> data) noexcept;
  void HandleRtr(Tpdo& t, std::int64_t now_ns) noexcept;
  void SendTpdo(Tpdo& t, std::int64_t now_ns) noexcept;
  void SendTpdoBytes(Tpdo& t, std::span<const std::uint8_t> bytes, std::int64_t now_ns) noexcept;
  void ProcessEventTpdo(Tpdo& t, std::int64_t now_ns) noexcept;

  ObjectDictionary& od_;
  FrameSink& sink_;
  PdoErrorListener* listener_;
  bool operational_ = false;
  bool sync_counter_ = false;
  std::vector<Rpdo> rpdos_;
  std::vector<Tpdo> tpdos_;
  std::vector<std::uint16_t> tpdo_by_number_;  // PDO number -> slot in tpdos_, kNoSlot if none
  std::array<std::uint16_t, kCobIdMask11 + 1> rpdo_by_id_{};  // COB-ID -> slot in rpdos_
  std::array<std::uint16_t, kCobIdMask11 + 1> tpdo_by_id_{};  // COB-ID -> slot in tpdos_
  unsigned length_errors_ = 0;  // RPDOs with an outstanding length error
  Stats stats_;
};

}  // namespace exo::hil::canopen
