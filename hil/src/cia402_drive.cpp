#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/objects.hpp"
#include "exo/hil/canopen/pdo.hpp"
#include "exo/hil/cia402/drive.hpp"
#include "exo/hil/cia402/objects.hpp"

namespace exo::hil::cia402 {
namespace {

using canopen::SdoAbortCode;

/// Error register (0x1001) bit for an error code's class (CiA 301 table 48).
std::uint8_t RegisterBits(std::uint16_t code) noexcept {
  switch (code >> 12) {
    case 0x2: return canopen::error_register::kCurrent;
    case 0x3: return canopen::error_register::kVoltage;
    case 0x4: return canopen::error_register::kTemperature;
    case 0x8: return canopen::error_register::kCommunication;
    case 0xF: return canopen::error_register::kManufacturer;
    case 0x1: return canopen::error_register::kGeneric;
    default: return canopen::error_register::kDeviceProfile;
  }
}

/// Communication error (0x8100, CiA 301: "communication - generic"): the node left NMT
/// operational while the drive was powered.
constexpr std::uint16_t kErrCommunication = 0x8100;

}  // namespace

Cia402Drive::Cia402Drive(const std::filesystem::path& eds, std::uint8_t node_id,
                         canopen::FrameSink& sink, const DriveParams& params)
    : Cia402Drive(canopen::LoadEds(eds, node_id), node_id, sink, params) {}

Cia402Drive::Cia402Drive(canopen::ObjectDictionary od, std::uint8_t node_id,
                         canopen::FrameSink& sink, const DriveParams& params)
    : params_(params), od_(std::move(od)) {
  node_ = std::make_unique<canopen::SlaveNode>(od_, node_id, sink, params_.slave);
  Init();
}

Cia402Drive::~Cia402Drive() = default;

void Cia402Drive::Init() {
  statusword_ = od_.Ref<std::uint16_t>(idx::kStatusword, 0);
  mode_display_ = od_.Ref<std::int8_t>(idx::kModesDisplay, 0);
  target_torque_ = od_.Ref<std::int16_t>(idx::kTargetTorque, 0);
  max_torque_ = od_.Ref<std::uint16_t>(idx::kMaxTorque, 0);
  position_ = od_.Ref<std::int32_t>(idx::kPositionActual, 0);
  velocity_ = od_.Ref<std::int32_t>(idx::kVelocityActual, 0);
  torque_actual_ = od_.Ref<std::int16_t>(idx::kTorqueActual, 0);
  (void)od_.Ref<std::uint16_t>(idx::kControlword, 0);  // checks the type
  (void)od_.Ref<std::int8_t>(idx::kModesOfOperation, 0);
  (void)od_.Ref<std::int16_t>(idx::kQuickStopOption, 0);
  (void)od_.Ref<std::int16_t>(idx::kAbortConnectionOption, 0);
  if (od_.Find(idx::kTorqueOffset, 0) != nullptr) {
    torque_offset_ = od_.Ref<std::int16_t>(idx::kTorqueOffset, 0);
  }
  const std::uint16_t rpdo1 = canopen::PdoCommIndex(canopen::PdoDirection::kRpdo, 1);
  if (od_.Find(rpdo1, canopen::pdo_comm_sub::kEventTimer) != nullptr) {
    rpdo1_event_timer_ = od_.Ref<std::uint16_t>(rpdo1, canopen::pdo_comm_sub::kEventTimer);
  }
  if (od_.Find(idx::kSyncTimeout, 0) != nullptr) {
    sync_timeout_ms_ = od_.Ref<std::uint16_t>(idx::kSyncTimeout, 0);
  }

  od_.SetWriteHook(idx::kControlword, 0, [this](const canopen::WriteRequest& r) {
    AfterTransitions(sm_.ApplyControlword(canopen::DecodeValue<std::uint16_t>(r.data)));
    return SdoAbortCode::kNone;
  });
  od_.SetWriteHook(idx::kModesOfOperation, 0, [this](const canopen::WriteRequest& r) {
    const auto m = canopen::DecodeValue<std::int8_t>(r.data);
    const SdoAbortCode code = sm_.SetModeOfOperation(m);
    if (code != SdoAbortCode::kNone) return code;
    od_.Set(mode_display_, sm_.ModeDisplay());
    Publish();
    return SdoAbortCode::kNone;
  });
  od_.SetWriteHook(idx::kQuickStopOption, 0, [this](const canopen::WriteRequest& r) {
    return sm_.SetQuickStopOption(canopen::DecodeValue<std::int16_t>(r.data));
  });
  od_.SetWriteHook(idx::kAbortConnectionOption, 0, [this](const canopen::WriteRequest& r) {
    return sm_.SetAbortConnectionOption(canopen::DecodeValue<std::int16_t>(r.data));
  });
  node_->SetSyncHook([this](std::uint8_t, std::int64_t now_ns) { OnSync(now_ns); });
  node_->SetHeartbeatHook([this](const canopen::HeartbeatEvent& e) {
    if (e.kind == canopen::HeartbeatEventKind::kTimeout) {
      // The SlaveNode has sent EMCY 0x8130 already.
      OnConnectionLost(err::kHeartbeat);
    }
  });
  node_->SetNmtHook([this](const canopen::NmtEvent& e) {
    if (e.reset_node) {
      RestartMachine();
      return;
    }
    const bool powered =
        sm_.state() == State::kReadyToSwitchOn || sm_.state() == State::kSwitchedOn ||
        sm_.state() == State::kOperationEnabled || sm_.state() == State::kQuickStopActive;
    if (e.previous == canopen::NmtState::kOperational &&
        e.current != canopen::NmtState::kOperational && powered) {
      if (sm_.abort_connection_option() == AbortConnectionOption::kFault) {
        node_->SignalError(kErrCommunication, canopen::error_register::kCommunication);
      }
      OnConnectionLost(kErrCommunication);
    }
  });
  RestartMachine();
  // Validate the EDS's power-on values through the state machine's rules.
  const auto check = [](SdoAbortCode code, const char* what) {
    if (code != SdoAbortCode::kNone) {
      throw std::invalid_argument(std::string("CiA 402 drive: the EDS default of ") + what +
                                  " is not a supported value");
    }
  };
  check(sm_.SetModeOfOperation(od_.Get<std::int8_t>(idx::kModesOfOperation, 0).value_or(0)),
        "0x6060 modes of operation");
  check(sm_.SetQuickStopOption(od_.Get<std::int16_t>(idx::kQuickStopOption, 0).value_or(0)),
        "0x605A quick stop option code (0..8)");
  check(sm_.SetAbortConnectionOption(
            od_.Get<std::int16_t>(idx::kAbortConnectionOption, 0).value_or(0)),
        "0x6007 abort connection option code (0..3)");
}

void Cia402Drive::RestartMachine() noexcept {
  sm_ = Cia402StateMachine{};
  sm_.SetModeOfOperation(od_.Get<std::int8_t>(idx::kModesOfOperation, 0).value_or(0));
  sm_.SetQuickStopOption(od_.Get<std::int16_t>(idx::kQuickStopOption, 0).value_or(2));
  sm_.SetAbortConnectionOption(od_.Get<std::int16_t>(idx::kAbortConnectionOption, 0).value_or(1));
  od_.Set(mode_display_, sm_.ModeDisplay());
  command_ = {};
  last_sync_ns_ = -1;
  last_rpdo_ns_ = -1;
  rpdo_timed_out_ = false;
  sync_timed_out_ = false;
  Publish();
}

void Cia402Drive::Publish() noexcept { od_.Set(statusword_, sm_.Statusword()); }

void Cia402Drive::AfterTransitions(Transitions t) noexcept {
  if ((t & TransitionBit(15)) != 0U) node_->ClearError(0xFF);
  Publish();
}

void Cia402Drive::Start(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  node_->Start(now_ns);
  AfterTransitions(sm_.Tick({}));  // transition 1: initialisation is instantaneous
}

void Cia402Drive::HandleFrame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  const std::uint64_t rpdos = node_->Stats().rpdo_received;
  node_->HandleFrame(frame, now_ns);
  if (node_->Stats().rpdo_received != rpdos) {
    last_rpdo_ns_ = now_ns;
    rpdo_timed_out_ = false;
  }
}

void Cia402Drive::Poll(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  node_->Poll(now_ns);
  const bool standstill = std::abs(plant_state_.velocity_counts_s) <= params_.standstill_counts_s;
  const Transitions t = sm_.Tick({.standstill = standstill});
  if (t != 0U) AfterTransitions(t);
  if (last_sync_ns_ >= 0 && now_ns - last_sync_ns_ > params_.sync_timeout_ns) {
    sm_.SetSynchronised(false);
    Publish();
  }
  if (rpdo1_event_timer_ && sm_.state() == State::kOperationEnabled && last_rpdo_ns_ >= 0 &&
      !rpdo_timed_out_) {
    const std::int64_t timeout_ns = std::int64_t{od_.Get(*rpdo1_event_timer_)} * 1'000'000;
    if (timeout_ns > 0 && now_ns - last_rpdo_ns_ > timeout_ns) {
      rpdo_timed_out_ = true;
      ++stats_.rpdo_timeouts;
      node_->SignalError(err::kRpdoTimeout, canopen::error_register::kCommunication);
      OnConnectionLost(err::kRpdoTimeout);
    }
  }
  // The SYNC deadline: synchronous RPDOs are applied at SYNC only, so a master that sends its
  // RPDOs (and heartbeat) but no SYNC would leave the drive on its last torque for good.
  if (sync_timeout_ms_ && sm_.state() == State::kOperationEnabled && last_sync_ns_ >= 0 &&
      !sync_timed_out_) {
    const std::int64_t timeout_ns = std::int64_t{od_.Get(*sync_timeout_ms_)} * 1'000'000;
    if (timeout_ns > 0 && now_ns - last_sync_ns_ > timeout_ns) {
      sync_timed_out_ = true;
      ++stats_.sync_timeouts;
      node_->SignalError(err::kSyncTimeout, canopen::error_register::kCommunication);
      OnConnectionLost(err::kSyncTimeout);
    }
  }
}

void Cia402Drive::OnConnectionLost(std::uint16_t code) noexcept {
  ++stats_.connection_lost;
  AfterTransitions(sm_.ConnectionLost(code));
}

void Cia402Drive::Fault(std::uint16_t error_code, bool persistent) noexcept {
  ++stats_.faults_injected;
  sm_.RaiseFault(error_code, persistent);
  node_->SignalError(error_code, RegisterBits(error_code));
  Publish();
}

void Cia402Drive::SetWarning(bool on) noexcept {
  sm_.SetWarning(on);
  Publish();
}

void Cia402Drive::OnSync(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  ++stats_.syncs;
  last_sync_ns_ = now_ns;
  sync_timed_out_ = false;
  sm_.SetSynchronised(true);
  ControlCycle();
}

void Cia402Drive::RunWithoutSync(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  ++stats_.cycles_without_sync;
  ControlCycle();
}

void Cia402Drive::ControlCycle() noexcept {
  const std::int32_t limit = std::min<std::int32_t>(od_.Get(max_torque_), 32767);
  const DriveFunction f = sm_.Function();
  std::int32_t demand = 0;
  bool clipped = false;
  if (f == DriveFunction::kFollowTarget) {
    demand = od_.Get(target_torque_);
    if (torque_offset_) demand += od_.Get(*torque_offset_);
    clipped = demand > limit || demand < -limit;
  } else if (f == DriveFunction::kBraking) {
    demand = limit;  // the brake's bound; the plant runs the brake
  }
  demand = std::clamp(demand, -limit, limit);
  if (clipped) ++stats_.torque_clipped;
  const State s = sm_.state();
  command_ = {f, static_cast<std::int16_t>(demand),
              s != State::kOperationEnabled && s != State::kQuickStopActive};
  if (plant_ != nullptr) {
    plant_->OnSync(command_, plant_state_);
  } else {  // no motor: the demand is the torque, no brake torque without a motion to stop
    plant_state_.torque_per_mille =
        f == DriveFunction::kFollowTarget ? command_.torque_per_mille : 0;
    plant_state_.torque_limited = false;
  }
  od_.Set(position_, plant_state_.position_counts);
  od_.Set(velocity_, plant_state_.velocity_counts_s);
  od_.Set(torque_actual_, plant_state_.torque_per_mille);
  sm_.SetInternalLimit(clipped || plant_state_.torque_limited);
  // Automatic transitions on the state just sampled (quick stop complete at standstill, fault
  // reaction complete), before the TPDOs are sampled.
  const bool standstill = std::abs(plant_state_.velocity_counts_s) <= params_.standstill_counts_s;
  AfterTransitions(sm_.Tick({.standstill = standstill}));
}

}  // namespace exo::hil::cia402
