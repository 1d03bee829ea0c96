#include <cmath>
#include <limits>
#include <numbers>

#include "exo/sim/devices/sim_drive_plant.hpp"

namespace exo::sim::devices {
namespace {

template <typename T>
T Quantise(double value, std::uint64_t& saturated) noexcept {
  constexpr auto kLo = static_cast<double>(std::numeric_limits<T>::min());
  constexpr auto kHi = static_cast<double>(std::numeric_limits<T>::max());
  if (!std::isfinite(value)) {
    ++saturated;
    return T{0};
  }
  const double r = std::round(value);
  if (r < kLo || r > kHi) {
    ++saturated;
    return r < kLo ? std::numeric_limits<T>::min() : std::numeric_limits<T>::max();
  }
  return static_cast<T>(r);
}

}  // namespace

DriveScaling DriveScaling::FromEntry(const hil::DriveEntry& entry) noexcept {
  DriveScaling s;
  s.counts_per_rad = entry.counts_per_rev * entry.gear_ratio / (2.0 * std::numbers::pi);
  s.joint_nm_per_per_mille =
      static_cast<double>(entry.rated_torque_mnm) / 1000.0 / 1000.0 * entry.gear_ratio;
  return s;
}

void SimDrivePlant::OnSync(const hil::cia402::PlantCommand& command,
                           hil::cia402::PlantState& state) noexcept {
  ++stats_.syncs;
  // Sampled at this SYNC: the joint's state now, and the torque it produced up to now.
  state.position_counts =
      Quantise<std::int32_t>(joint_->position_rad() * scaling_.counts_per_rad, stats_.saturated);
  state.velocity_counts_s =
      Quantise<std::int32_t>(joint_->velocity_rad_s() * scaling_.counts_per_rad, stats_.saturated);
  state.torque_per_mille = Quantise<std::int16_t>(
      joint_->motor_torque_nm() / scaling_.joint_nm_per_per_mille, stats_.saturated);
  // The command for the coming cycle.
  const double per_mille_nm =
      static_cast<double>(command.torque_per_mille) * scaling_.joint_nm_per_per_mille;
  bool limited = false;
  switch (command.function) {
    case hil::cia402::DriveFunction::kFollowTarget:
      demand_nm_ = per_mille_nm;
      joint_->SetBrake(0.0);
      limited = joint_->SetTorqueCommand(demand_nm_);
      break;
    case hil::cia402::DriveFunction::kBraking:
      // The brake runs in the joint's model every sub-step, bounded by the drive's limit.
      demand_nm_ = 0.0;
      joint_->SetTorqueCommand(0.0);
      joint_->SetBrake(std::abs(per_mille_nm));  // a bound, not a demand: nothing is clipped
      break;
    case hil::cia402::DriveFunction::kOff:
    case hil::cia402::DriveFunction::kPoweredIdle:
      demand_nm_ = 0.0;
      joint_->SetBrake(0.0);
      joint_->SetTorqueCommand(0.0);
      break;
  }
  if (limited) ++stats_.limited;
  state.torque_limited = limited;
  joint_->SetHoldingBrake(command.holding_brake ? holding_brake_nm_ : 0.0);
}

void SimDrivePlant::SetPowered(bool powered) noexcept {
  if (powered) return;
  if (demand_nm_ != 0.0 || joint_->command_nm() != 0.0) ++stats_.powered_off;
  demand_nm_ = 0.0;
  joint_->SetBrake(0.0);
  joint_->SetTorqueCommand(0.0);
  joint_->SetHoldingBrake(holding_brake_nm_);  // the power stage is off: the brake falls in
}

}  // namespace exo::sim::devices
