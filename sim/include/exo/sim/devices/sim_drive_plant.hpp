#pragma once
/// @file
/// The motor and load behind one emulated CiA 402 drive (hil::cia402::Cia402Drive): one joint
/// of the simulator's exoskeleton (sim::JointDriveModel), scaled as the bus map states.
///
/// At each SYNC the drive calls OnSync(command, state):
///  - command: torque demand [per mille of 0x6076] -> joint torque
///      tau [N m] = per_mille / 1000 x rated_torque_mnm / 1000 x gear_ratio   (ideal gear)
///    set as the JointDriveModel's command for the coming cycle (the model clips it to the
///    joint's physical torque limit, JointDriveParams::torque_limit_nm, the URDF effort; a
///    clipped command sets PlantState::torque_limited, so statusword bit 11, and is counted).
///    kBraking (Quick stop active): the JointDriveModel's quick-stop brake for the coming
///    cycle, bounded by |per_mille| (the drive's 0x6072) and the physical limit, run every
///    sub-step (joint_drive_model.hpp). A function of kOff (power stage off) commands 0.
///  - state, sampled from the joint's true state at this SYNC:
///      0x6064 position = round(q x counts_per_rev x gear_ratio / 2 pi)   [counts, motor side]
///      0x606C velocity = round(qd x counts_per_rev x gear_ratio / 2 pi)  [counts/s]
///      0x6077 torque actual = the joint torque the motor produced in the last sub-step of the
///             cycle that just ended (the command after the physical limit, or the brake's
///             motor torque), in per mille
///    i.e. encoder quantisation of the position and of a velocity measured at the encoder's
///    resolution, and a current measurement sampled at the SYNC. Values beyond int32 / int16
///    saturate and are counted.
///
/// Holding brake (holding_brake_nm > 0; docs/simulator.md "Holding brake"): the motor's
/// spring-applied brake, engaged while PlantCommand::holding_brake says so (every drive state
/// but Operation enabled and Quick stop active) and whenever the power stage goes off
/// (SetPowered(false): a fault, an NMT reset, power loss), released at the SYNC that finds the
/// drive in Operation enabled. It holds the joint with up to holding_brake_nm besides friction
/// (JointDriveModel::SetHoldingBrake); 0 = a joint without a brake, which coasts when unpowered.
///
/// SetPowered(false) zeroes the command between SYNCs (a fault, an NMT reset: the power stage
/// is off at once, not at the next SYNC). Everything here is noexcept and allocation-free.

#include <cstdint>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/cia402/drive.hpp"
#include "exo/sim/joint_drive_model.hpp"

namespace exo::sim::devices {

/// Wire scaling of one drive, from its bus map entry.
struct DriveScaling {
  double counts_per_rad = 0.0;          ///< encoder counts per joint radian (motor side)
  double joint_nm_per_per_mille = 0.0;  ///< joint torque of one per mille of 0x6076 [N m]

  /// From a bus map drive entry (counts_per_rev, gear_ratio, rated_torque_mnm).
  static DriveScaling FromEntry(const hil::DriveEntry& entry) noexcept;
};

/// Counters of a SimDrivePlant (monotonic).
struct DrivePlantStats {
  std::uint64_t syncs = 0;        ///< OnSync() calls
  std::uint64_t limited = 0;      ///< cycles whose demand the joint's physical limit clipped
  std::uint64_t saturated = 0;    ///< state values that did not fit their object's type
  std::uint64_t powered_off = 0;  ///< SetPowered(false) calls that zeroed a non-zero command
};

/// See the file comment. Refers to (does not own) the joint, which must outlive it.
class SimDrivePlant final : public hil::cia402::DrivePlant {
 public:
  /// @param holding_brake_nm  the holding brake's torque [N m at the joint]; 0 = none. A drive
  ///        starts unpowered (Switch on disabled), so a brake is engaged from construction.
  SimDrivePlant(const DriveScaling& scaling, JointDriveModel& joint,
                double holding_brake_nm = 0.0) noexcept
      : scaling_(scaling), joint_(&joint), holding_brake_nm_(holding_brake_nm) {
    joint_->SetHoldingBrake(holding_brake_nm_);
  }

  void OnSync(const hil::cia402::PlantCommand& command,
              hil::cia402::PlantState& state) noexcept override;

  /// False: the power stage is off, the joint command becomes 0 now.
  void SetPowered(bool powered) noexcept;

  /// Torque demanded at the last SYNC [N m at the joint], before the physical limit.
  [[nodiscard]] double demand_nm() const noexcept { return demand_nm_; }
  /// The holding brake's torque [N m], 0 = the joint has none.
  [[nodiscard]] double holding_brake_nm() const noexcept { return holding_brake_nm_; }
  [[nodiscard]] const DriveScaling& scaling() const noexcept { return scaling_; }
  [[nodiscard]] const JointDriveModel& joint() const noexcept { return *joint_; }
  [[nodiscard]] const DrivePlantStats& stats() const noexcept { return stats_; }

 private:
  DriveScaling scaling_;
  JointDriveModel* joint_;
  double holding_brake_nm_;
  double demand_nm_ = 0.0;
  DrivePlantStats stats_;
};

}  // namespace exo::sim::devices
