#pragma once
/// @file
/// The five control methods of the paper's experiments as ControlLaw implementations, and the
/// factory the runtime uses. Every method sends tau_cmd = tau_com + tau_ft (feed-forward plus
/// its own force feedback); docs/control-law.md has the equations.
///
/// - "ff"      tau_ft = gain * (J_SC1^UA^T F^s (SC1..SH2), J_EL1^FA^T F^e (EL1, EL2),
///             J_WR1^HA^T F^w (WR1..WR3)): decoupled, full wrenches, local Jacobians.
/// - "vmc"     virtual mass control (the paper's reference): tau_ft = 0 and the inertia part of
///             tau_com is rho .* (M qdd_hat) = rho .* tau_net, the wrench-balance acceleration
///             through the inverse dynamics (acceleration_estimate.hpp): apparent inertia
///             (1 - rho) M. Every method's tau_com has s_M tau_net and the breakaway assistance.
/// - "bas"     tau_ft = tau_BAS;  "fcm": tau_ft = tau_FCM;  "bas+fcm": tau_BAS + tau_FCM.
///
/// Construction is configuration (throws); Compute()/Reset() are real-time: noexcept, no heap,
/// no I/O. Each law owns its model workspace (Data<9>); the Model must outlive the law.

#include <memory>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// The law of `method` with `config`'s parameters on `model` (the exoskeleton's Model<9>).
/// Validates `config` first (ValidateControlLawConfig).
/// @throws std::runtime_error naming config.source and the key, or the missing model frame
std::unique_ptr<ControlLaw> MakeControlLaw(Method method, const ControlLawConfig& config,
                                           const model::Model<kJoints>& model);

}  // namespace exo::controller
