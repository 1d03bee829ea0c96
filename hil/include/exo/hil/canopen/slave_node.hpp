#pragma once
/// @file
/// A CANopen CiA 301 slave (NMT slave, SDO server, PDOs, SYNC, EMCY, heartbeat producer and
/// consumer) over an ObjectDictionary. The CiA 402 drive and the F/T emulators build on it.
///
/// Structure: SlaveNode composes one part per service, each with its own header and tests:
/// NmtSlave (nmt_slave.hpp: the NMT state and commands), HeartbeatProducer
/// (heartbeat_producer.hpp: boot-up and heartbeat frames), EmcyProducer (emcy_producer.hpp:
/// 0x1001, 0x1003, 0x603F and the EMCY frames), PdoService (pdo_service.hpp: RPDOs and TPDOs
/// and the writes to their parameters), SdoServer (sdo.hpp) and HeartbeatConsumer (nmt.hpp).
/// SlaveNode itself routes frames and SDO writes to them, carries out NMT transitions across
/// them, and serves SYNC (0x1005, 0x1006, 0x1019), 0x1016 with 0x1029 and the communication
/// error bit of 0x1001 that heartbeat, SYNC and PDO errors share.
///
/// Threading and time: single-threaded. The owner feeds every received frame to HandleFrame() and
/// calls Poll() regularly (at least every millisecond for 1 ms heartbeat resolution); both take
/// the current time on one monotonic clock [ns] and are real-time safe (noexcept, no allocation).
/// Frames are emitted through the FrameSink given at construction, from inside those calls.
///
/// Which objects it serves (each optional unless marked mandatory; missing objects switch the
/// feature off):
/// - 0x1000 device type, 0x1001 error register, 0x1018 identity (mandatory; constructor throws).
/// - 0x1003 pre-defined error field: newest error at sub 1, sub 0 = count; writing 0 to sub 0
///   clears it, other writes to sub 0 give kValueRangeExceeded.
/// - 0x1005 COB-ID SYNC (bit 30: this node produces SYNC), 0x1006 communication cycle period
///   [us] (SYNC production period), 0x1019 synchronous counter overflow (0 = no counter,
///   2..240; 1 and 241..255 refused with kValueRangeExceeded; writable only while 0x1006 = 0,
///   else kWrongDeviceState).
/// - 0x1014 COB-ID EMCY (default 0x80 + node id, bit 31 disables), 0x1015 inhibit time EMCY
///   [100 us].
/// - 0x1016 consumer heartbeat times (sub n: node << 16 | time [ms]; two active entries for one
///   node give kParameterIncompatible), 0x1017 producer heartbeat time [ms].
/// - 0x1029 error behaviour sub 1 (communication errors: 0 = enter pre-operational if
///   operational, 1 = no change, 2 = enter stopped).
/// - 0x1400..0x15FF / 0x1600..0x17FF RPDO communication / mapping, 0x1800..0x19FF /
///   0x1A00..0x1BFF TPDO communication / mapping, with the CiA 301 remap procedure enforced:
///   mapping entries (sub >= 1) are writable only while the PDO's COB-ID has bit 31 set and
///   sub 0 == 0; sub 0 only while bit 31 is set (kWrongDeviceState otherwise); a mapping word
///   naming a missing or non-mappable object, or a bit length other than the object's full size
///   (byte granularity), gives kCannotMap; sub 0 = n with more than 64 bits in total gives
///   kPdoLengthExceeded; a COB-ID change while the PDO stays valid, a restricted or 29-bit COB-ID,
///   and a reserved transmission type give kValueRangeExceeded; inhibit time and SYNC start value
///   are writable only while the PDO is invalid (kWrongDeviceState). The mapping is compiled to a
///   PdoMap when the PDO becomes valid, so PDO traffic never looks anything up.
///
/// NMT: Start() is power-on: the node initialises, sends its boot-up frame (0x700+id, 0x00) and
/// enters pre-operational. NMT commands (DLC 2, node 0 or our id) switch states; reset node
/// restores 0x1000..0xFFFF to their power-on values, reset communication 0x1000..0x1FFF, and both
/// then boot up again. NMT frames with DLC != 2 or an unknown command are dropped and counted.
/// Stopped serves NMT and heartbeat only; pre-operational adds SDO, SYNC, EMCY; operational adds
/// PDOs.
///
/// SDO server: expedited and segmented upload and download on 0x600+id / 0x580+id (CiA 301
/// 7.2.4). Segmented uploads send a snapshot of the value taken at the initiate request.
/// Block transfer and unknown command specifiers are answered with kUnknownCommand
/// (0x05040001); a segment whose toggle bit did not alternate with kToggleBit (0x05030000); a
/// segmented transfer idle for longer than SlaveOptions::sdo_timeout_ns is aborted with kTimeout
/// (0x05040000). SDO requests with DLC != 8 are dropped and counted in sdo_dropped: CiA 301
/// defines every SDO frame as 8 bytes, a shorter one may not even carry the multiplexer an abort
/// would have to name, and CANopenNode ignores them as well; the client's own timeout reports it.
///
/// PDOs (operational only; otherwise counted in rpdo_dropped_state): RPDO transmission types
/// 0..240 are synchronous (the data is latched and written to the dictionary at the next SYNC),
/// 254/255 write at once. An RPDO whose DLC differs from its mapped length is dropped, counted
/// in rpdo_dropped_length, and raises EMCY 0x8210 (shorter) or 0x8220 (longer) with error
/// register bit 4 once per episode; the next RPDO of correct length clears it (EMCY 0x0000 when
/// no error bit remains). (CiA 301 lets a device use the first bytes of a longer RPDO; exohil
/// drops it, because a longer frame means the master's mapping differs from ours.) TPDO types
/// 1..240 are sent every n-th SYNC (from the SYNC whose counter equals the sync start value
/// 0x18xx:6 when the counter is on), 0 at the next SYNC after TriggerTpdo(), 252 sampled at SYNC
/// and sent on RTR, 253 sampled and sent on RTR, 254/255 on TriggerTpdo(), on a change of the
/// mapped data (checked at every Poll()), on expiry of the event timer (0x18xx:5, ms) and once
/// on entering operational, never sooner than the inhibit time (0x18xx:3, 100 us) after the
/// previous one. Order at a SYNC: latch RPDOs, run the SYNC hook, send TPDOs.
///
/// Heartbeat consumer (0x1016): a timeout raises EMCY 0x8130 with error register bit 4, applies
/// 0x1029:1 and calls the heartbeat hook (kTimeout); the CiA 402 layer applies 0x6007 there.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "exo/hil/can_channel.hpp"
#include "exo/hil/can_frame.hpp"
#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/nmt.hpp"
#include "exo/hil/canopen/object_dictionary.hpp"
#include "exo/hil/canopen/types.hpp"

namespace exo::hil::canopen {

/// Parameters of a SlaveNode that are not in its dictionary.
struct SlaveOptions {
  /// Idle time after which a segmented SDO transfer is aborted with 0x05040000 [ns].
  std::int64_t sdo_timeout_ns = 1'000'000'000;
};

/// Counters of a SlaveNode since construction. "Dropped" frames were not acted on.
struct SlaveStats {
  std::uint64_t nmt_commands = 0;         ///< NMT commands addressed to us and executed
  std::uint64_t nmt_dropped = 0;          ///< NMT frames with DLC != 2 or an unknown command
  std::uint64_t sdo_requests = 0;         ///< SDO requests served (answered)
  std::uint64_t sdo_aborts_sent = 0;      ///< of which answered with an abort
  std::uint64_t sdo_dropped = 0;          ///< SDO requests with DLC != 8, remote or stopped
  std::uint64_t sync_received = 0;        ///< SYNC frames acted on
  std::uint64_t sync_dropped = 0;         ///< SYNC frames of unexpected length (EMCY 0x8240)
  std::uint64_t rpdo_received = 0;        ///< RPDOs accepted
  std::uint64_t rpdo_dropped_length = 0;  ///< RPDOs of wrong DLC
  std::uint64_t rpdo_dropped_state = 0;   ///< RPDOs received while not operational
  std::uint64_t rpdo_writes_refused = 0;  ///< mapped values refused (limits or a hook's veto)
  std::uint64_t tpdo_sent = 0;            ///< TPDOs emitted
  std::uint64_t emcy_sent = 0;            ///< EMCY frames emitted
  std::uint64_t emcy_dropped = 0;         ///< EMCYs not sent (stopped, disabled, queue of 8 full)
  std::uint64_t heartbeats_sent = 0;      ///< heartbeat and boot-up frames emitted
  std::uint64_t sync_sent = 0;            ///< SYNC frames produced (0x1005 bit 30)
  std::uint64_t tx_failed = 0;            ///< frames the sink refused (not retried)
  /// PDOs whose COB-ID says valid but whose stored mapping does not compile (e.g. a bad EDS
  /// default) when the communication parameters are (re)loaded; such a PDO is kept invalid.
  std::uint64_t pdo_mapping_errors = 0;
};

/// An NMT state change of the node, for the application (e.g. CiA 402's 0x6007 handling).
struct NmtEvent {
  NmtState previous = NmtState::kInitialising;
  NmtState current = NmtState::kInitialising;
  /// True when the change came from reset node: the application's own objects were restored
  /// to their power-on values and the application should restart.
  bool reset_node = false;
  /// True when the change came from reset communication (or reset node).
  bool reset_communication = false;
};
/// NMT state change callback. Real-time path: must not block, throw or allocate.
using NmtHook = std::function<void(const NmtEvent&)>;
/// SYNC callback: `counter` is the SYNC counter (0 when the SYNC carries none). Runs after RPDOs
/// are latched and before TPDOs are sampled, so the application can apply the new commands and
/// update the values the TPDOs send. Real-time path: must not block, throw or allocate.
using SyncHook = std::function<void(std::uint8_t counter, std::int64_t now_ns)>;

/// See the file comment. Not copyable or movable (it holds references to its dictionary and
/// sink, which must outlive it).
class SlaveNode {
 public:
  /// @param od the node's dictionary (its parameters and process data); must outlive the node.
  /// @param node_id 1..127.
  /// @param sink where emitted frames go; must outlive the node.
  /// Throws std::invalid_argument for a bad node id, OdError when 0x1000, 0x1001 or 0x1018 is
  /// missing or a communication object has the wrong data type (e.g. 0x1017 not UNSIGNED16).
  SlaveNode(ObjectDictionary& od, std::uint8_t node_id, FrameSink& sink,
            const SlaveOptions& options = {});
  ~SlaveNode();
  SlaveNode(const SlaveNode&) = delete;
  SlaveNode& operator=(const SlaveNode&) = delete;
  SlaveNode(SlaveNode&&) = delete;
  SlaveNode& operator=(SlaveNode&&) = delete;

  // ---- configuration ----

  /// Called on every NMT state change (also the boot-up at Start()).
  void SetNmtHook(NmtHook hook);
  /// Called at every SYNC acted on (see SyncHook).
  void SetSyncHook(SyncHook hook);
  /// Called for every heartbeat consumer event (0x1016): kTimeout once per loss, kRecovered, ...
  void SetHeartbeatHook(HeartbeatHook hook);

  // ---- run time (noexcept, no allocation) ----

  /// Power-on: initialisation, boot-up frame, pre-operational. Call once before anything else;
  /// frames before Start() are ignored.
  void Start(std::int64_t now_ns) noexcept;
  /// Acts on one received frame (NMT, SYNC, SDO request, RPDO, heartbeat, RTR for a TPDO);
  /// frames not for this node are ignored.
  void HandleFrame(const CanFrame& frame, std::int64_t now_ns) noexcept;
  /// Timers: heartbeat production, heartbeat consumer timeouts, SDO timeout, TPDO event timers
  /// and change detection, pending inhibited EMCYs, SYNC production.
  void Poll(std::int64_t now_ns) noexcept;

  /// Raises an error: ORs `register_bits` | generic (bit 0) into 0x1001, stores `code` in 0x603F
  /// when that exists (UNSIGNED16), pushes it to 0x1003 when that exists, and sends the EMCY
  /// (code, 0x1001, manufacturer bytes: up to 5, the rest zero) on 0x1014's COB-ID, delayed while
  /// the inhibit time 0x1015 runs (up to 8 queued). Uses the time of the last HandleFrame()/Poll().
  /// @returns kOk when sent or queued; kBufferFull when it cannot be sent (queue full, node
  /// stopped or not started, 0x1014 invalid; counted in emcy_dropped; 0x1001 / 0x1003 / 0x603F
  /// are updated regardless); else the sink's status.
  SendStatus SignalError(std::uint16_t code, std::uint8_t register_bits,
                         std::span<const std::uint8_t> manufacturer = {}) noexcept;
  /// Clears `register_bits` from 0x1001 (the generic bit too when no other bit remains) and,
  /// when 0x1001 becomes 0, sends the error-reset EMCY (code 0x0000) and sets 0x603F to 0.
  SendStatus ClearError(std::uint8_t register_bits) noexcept;
  /// Requests TPDO `n` (1..512): type 0 goes at the next SYNC, 254/255 now (or when the inhibit
  /// time has passed). Ignored for other types, invalid PDOs and outside operational.
  void TriggerTpdo(unsigned n) noexcept;

  // ---- observation ----

  [[nodiscard]] NmtState State() const noexcept;
  [[nodiscard]] std::uint8_t NodeId() const noexcept;
  /// The counters, gathered from the parts at each call (the reference stays valid; its values
  /// are those of the latest call).
  [[nodiscard]] const SlaveStats& Stats() const noexcept;
  /// The heartbeat consumer (slots per producer node, its own counters).
  [[nodiscard]] const HeartbeatConsumer& Consumer() const noexcept;
  [[nodiscard]] ObjectDictionary& Od() noexcept;
  [[nodiscard]] const ObjectDictionary& Od() const noexcept;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace exo::hil::canopen
