#pragma once
/// @file
/// Bring-up of the CiA 402 drives of one bus, as a real CANopen master does it:
///
///  1. (optional) NMT reset communication to every drive, then wait for each drive's boot-up
///     frame (0x700+id, 0x00) within a timeout;
///  2. identify: SDO upload of 0x1000 device type, 0x1018:1..3 identity, 0x1008 device name,
///     0x6076 motor rated torque; the device type must be a CiA 402 drive (low 16 bits 0x0192)
///     and equal the EDS's, the vendor id and product code must equal the EDS's (when the EDS
///     gives them, i.e. non-zero), and the rated torque must equal the bus map's (every torque
///     on the bus is in per mille of it);
///  3. configure by SDO: 0x6060 modes of operation = 10 (cyclic synchronous torque), 0x60C2 cycle
///     period, 0x6007 abort connection option, 0x1017 heartbeat period, 0x1016:1 consumer of the
///     master's heartbeat (when the master sends one), every PDO of the bus map with the CiA 301
///     remap procedure, and every other PDO the EDS has switched off; then read back 0x6061 and
///     require 10;
///  4. NMT start of each drive, wait for its operational heartbeat;
///  5. walk each drive through the CiA 402 state machine to Operation enabled with synchronous
///     RPDO1 controlwords (target torque 0 throughout), resetting a fault only when the options
///     allow it.
///
/// Torque is never enabled on any drive unless steps 1..4 passed for every drive: a failed check
/// anywhere fails the whole bring-up, with the node and the reason in FailureReason().
///
/// Use: construct (configuration: loads each drive's EDS as the master's mirror and adds the
/// nodes to the master; throws naming the file or node), then call Step(now) after feeding the
/// master its frames, until Phase() is kDone or kFailed. In phase kEnabling, Step() writes each
/// drive's next controlword and a zero target torque into its mirror; the caller then sends a
/// cycle (Master::SendRpdos() and Master::SendSync()) whenever CycleDue() says so, which lets the
/// same object serve real-time and lock-step pacing. Single-threaded. Step() is not a real-time
/// call: it allocates once per drive when it queues the drive's SDO configuration and whenever
/// it records a failure; in kEnabling (the cycles) it does not allocate otherwise.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/canopen/master.hpp"
#include "exo/hil/canopen/object_dictionary.hpp"

namespace exo::hil {

/// Parameters of a bring-up.
struct BringupOptions {
  /// Send NMT reset communication to each drive first, so every drive boots up again [bool].
  bool reset_communication = true;
  /// Longest wait for all boot-ups [ns].
  std::int64_t boot_timeout_ns = 3'000'000'000;
  /// Longest wait for the SDO identification and configuration of all drives [ns].
  std::int64_t configure_timeout_ns = 10'000'000'000;
  /// Longest wait for every drive to report operational after NMT start [ns].
  std::int64_t start_timeout_ns = 1'000'000'000;
  /// Longest wait for every drive to reach Operation enabled [ns].
  std::int64_t enable_timeout_ns = 2'000'000'000;
  /// Control cycle period written to 0x60C2 and used as the bring-up's cycle [us], 1..255 000.
  std::uint32_t cycle_period_us = 12'500;
  /// Heartbeat period each drive produces (0x1017) [ms].
  std::uint16_t drive_heartbeat_ms = 100;
  /// After how long without a heartbeat the master counts a drive lost, and a drive counts the
  /// master lost (0x1016:1) [ms]; 0 = three periods of the producer. Raise it where the
  /// processes are not scheduled in time (User-Mode Linux on a loaded machine).
  std::uint16_t heartbeat_timeout_ms = 0;
  /// The master's own node id and heartbeat period [ms]; when both are non-zero, each drive's
  /// 0x1016:1 consumes the master's heartbeat (timeout: heartbeat_timeout_ms). Must match the
  /// Master's options.
  std::uint8_t master_node_id = 0;
  std::uint16_t master_heartbeat_ms = 0;
  /// Overrides the bus map's `event_timer_ms` of every RPDO that has one (0x1400+i:5, the
  /// drive's deadline) [ms], 0 = off; nullopt: the bus map's value. The drive counts the
  /// deadline on its own clock (wall time), so a master whose process stalls (User-Mode Linux,
  /// lock-step) needs it as long as its heartbeat timeout.
  std::optional<std::uint16_t> rpdo_timeout_ms;
  /// 0x6007 abort connection option code written to each drive: 0 no action, 1 fault, 2 disable
  /// voltage, 3 quick stop (default: a lost master stops the drive).
  std::int16_t abort_connection_option = 3;
  /// 0x605A quick stop option code written to each drive whose EDS has it, 0..8. Default 6:
  /// brake on the quick-stop ramp and stay in Quick stop active, holding the joint (stop
  /// category 2), so a quick stop the master cannot follow up (a master death) leaves the arm
  /// held instead of releasing the exoskeleton's weight onto it; the master's own shutdown
  /// disables once statusword bit 10 says the stop is finished (docs/safety.md "Master failure
  /// on the bench"). 2 (the EDS default) releases the joint at standstill.
  std::int16_t quick_stop_option = 6;
  /// The drives' SYNC deadline (0x2010, manufacturer-specific, on drives whose EDS has it) [ms],
  /// 0 = off; nullopt: the RPDO1 deadline (rpdo_timeout_ms, else the bus map's RPDO1
  /// event_timer_ms), the same tolerance for a master that stops commanding.
  std::optional<std::uint16_t> sync_timeout_ms;
  /// Reset a drive found in Fault (rising edges of controlword bit 7). Off: a drive in Fault
  /// fails the bring-up.
  bool allow_fault_reset = false;
};

/// Where the bring-up is.
enum class BringupPhase : std::uint8_t {
  kWaitBoot,     ///< waiting for boot-up frames
  kConfiguring,  ///< SDO identification and configuration
  kStarting,     ///< NMT start sent, waiting for operational heartbeats
  kEnabling,     ///< CiA 402 walk to Operation enabled (cycles running)
  kDone,         ///< every drive in Operation enabled
  kFailed,       ///< a check failed; see FailureReason()
};
std::string_view ToString(BringupPhase p) noexcept;

/// What the bring-up learnt about one drive.
struct DriveIdentity {
  std::uint8_t node = 0;
  std::string joint;
  std::uint32_t device_type = 0;       ///< 0x1000
  std::uint32_t vendor_id = 0;         ///< 0x1018:1
  std::uint32_t product_code = 0;      ///< 0x1018:2
  std::uint32_t revision = 0;          ///< 0x1018:3
  std::uint32_t rated_torque_mnm = 0;  ///< 0x6076 [mN m]
  std::string device_name;             ///< 0x1008 (empty when the drive has none)
  std::uint16_t statusword = 0;        ///< last 0x6041 seen
};

/// See the file comment. Not copyable or movable: the master holds pointers to its mirrors.
class DriveBringup {
 public:
  /// @param master the bus's master; the drives of `bus` in `map` are added to it here.
  /// @param map the bus map; only drives whose bus is `bus` are brought up.
  /// @param eds_dir folder that the bus map's relative `eds` paths are relative to.
  /// Throws std::runtime_error (EDS problems, naming the file) or std::invalid_argument (bad
  /// options, no drive on `bus`, a bus-map PDO that does not compile against the drive's EDS,
  /// no statusword 0x6041 in TPDO1 or no controlword 0x6040 in an RPDO).
  DriveBringup(canopen::Master& master, const BusMap& map, std::string_view bus,
               const std::filesystem::path& eds_dir, const BringupOptions& options);
  ~DriveBringup();
  DriveBringup(const DriveBringup&) = delete;
  DriveBringup& operator=(const DriveBringup&) = delete;
  DriveBringup(DriveBringup&&) = delete;
  DriveBringup& operator=(DriveBringup&&) = delete;

  /// Advances the bring-up to time `now_ns` (monotonic). Call after the master has seen the
  /// frames received so far. @returns the phase after the step.
  BringupPhase Step(std::int64_t now_ns);

  /// True in kEnabling when the caller should send a cycle now (RPDOs, then SYNC): one cycle
  /// period after the previous one, or at once when every drive's TPDO1 of the previous cycle
  /// has arrived and `lock_step` is set.
  [[nodiscard]] bool CycleDue(std::int64_t now_ns, bool lock_step) const noexcept;
  /// Records that the caller sent a cycle at `now_ns`.
  void CycleSent(std::int64_t now_ns) noexcept;

  /// Writes a disable-voltage controlword (0x0000) and zero torque into every mirror: what to
  /// send when giving up (the caller sends one more cycle).
  void CommandSafeState() noexcept;

  [[nodiscard]] BringupPhase Phase() const noexcept { return phase_; }
  /// "node 3 (EL1): device type 0x00020191 is not a CiA 402 drive ..." when kFailed.
  [[nodiscard]] const std::string& FailureReason() const noexcept { return failure_; }
  /// The node the failure is about (0 when none or all).
  [[nodiscard]] std::uint8_t FailedNode() const noexcept { return failed_node_; }
  [[nodiscard]] const std::vector<DriveIdentity>& Drives() const noexcept { return identities_; }
  /// The master's mirror of drive `node` (nullptr for nodes not brought up here).
  [[nodiscard]] canopen::ObjectDictionary* Image(std::uint8_t node) noexcept;

 private:
  struct NodeRun;
  void Fail(std::uint8_t node, std::string reason);
  void StepIdentify(NodeRun& n, std::int64_t now_ns);
  void QueueConfiguration(NodeRun& n);

  canopen::Master& master_;
  BringupOptions options_;
  std::vector<std::unique_ptr<NodeRun>> nodes_;
  std::vector<DriveIdentity> identities_;
  BringupPhase phase_ = BringupPhase::kWaitBoot;
  std::int64_t phase_start_ns_ = -1;
  std::int64_t last_cycle_ns_ = -1;
  std::uint64_t cycles_ = 0;
  std::string failure_;
  std::uint8_t failed_node_ = 0;
};

}  // namespace exo::hil
