#pragma once
/// @file
/// The NMT slave state machine of a CANopen device (CiA 301 7.3.2.2): its state, which NMT
/// commands reach it, where each command leads, and which services each state serves. Part of
/// SlaveNode (slave_node.hpp), which carries out what a transition implies (the dictionary
/// resets, the boot-up and heartbeat frames, the hooks); public so that it can be tested alone.
///
/// States and services: initialising (before power-on and during a reset) serves nothing;
/// stopped serves NMT and heartbeat only; pre-operational adds SDO, SYNC and EMCY; operational
/// adds PDOs. Run time: noexcept, no allocation.

#include <cstdint>
#include <optional>

#include "exo/hil/can_frame.hpp"
#include "exo/hil/canopen/types.hpp"

namespace exo::hil::canopen {

/// See the file comment.
class NmtSlave {
 public:
  /// Counters since construction.
  struct Stats {
    std::uint64_t commands = 0;  ///< commands addressed to this node (or to all) and accepted
    std::uint64_t dropped = 0;   ///< NMT frames with DLC != 2, remote, or an unknown command
  };

  /// @param node_id 1..127 (checked by SlaveNode).
  explicit NmtSlave(std::uint8_t node_id) noexcept : node_id_(node_id) {}

  /// Decodes a frame received on the NMT COB-ID 0x000. @returns the command when it addresses
  /// this node (node byte 0 or our id; counted in commands); nullopt for a command to another
  /// node (not counted) and for a malformed frame (counted in dropped).
  std::optional<NmtCommand> Accept(const CanFrame& frame) noexcept;

  /// The state command `c` leads to: start -> operational, stop -> stopped, enter
  /// pre-operational -> pre-operational; the two resets -> pre-operational, through
  /// initialising and the boot-up.
  static constexpr NmtState TargetState(NmtCommand c) noexcept {
    switch (c) {
      case NmtCommand::kStart: return NmtState::kOperational;
      case NmtCommand::kStop: return NmtState::kStopped;
      case NmtCommand::kEnterPreOperational:
      case NmtCommand::kResetNode:
      case NmtCommand::kResetCommunication: return NmtState::kPreOperational;
    }
    return NmtState::kPreOperational;
  }

  /// Power-on or a reset: the node (re)initialises. Marks the node powered on.
  void BeginInitialisation() noexcept {
    powered_on_ = true;
    state_ = NmtState::kInitialising;
  }
  /// End of initialisation (the boot-up frame has gone): enters pre-operational.
  void CompleteBootUp() noexcept { state_ = NmtState::kPreOperational; }
  /// Switches to `s` (stopped, pre-operational or operational). @returns the previous state.
  NmtState Enter(NmtState s) noexcept {
    const NmtState previous = state_;
    state_ = s;
    return previous;
  }

  [[nodiscard]] NmtState State() const noexcept { return state_; }
  /// True once BeginInitialisation() was called (frames before power-on are ignored).
  [[nodiscard]] bool PoweredOn() const noexcept { return powered_on_; }
  /// True in pre-operational and operational: SDO, SYNC and EMCY are served.
  [[nodiscard]] bool ServesSdoSyncEmcy() const noexcept {
    return state_ == NmtState::kPreOperational || state_ == NmtState::kOperational;
  }
  /// True in operational only: PDOs are served.
  [[nodiscard]] bool ServesPdo() const noexcept { return state_ == NmtState::kOperational; }
  [[nodiscard]] std::uint8_t NodeId() const noexcept { return node_id_; }
  [[nodiscard]] const Stats& GetStats() const noexcept { return stats_; }

 private:
  std::uint8_t node_id_;
  NmtState state_ = NmtState::kInitialising;
  bool powered_on_ = false;
  Stats stats_;
};

}  // namespace exo::hil::canopen
