// ExoskeletonHardware::Deactivate(): quick stop, disable and the confirmation that every drive
// left Operation enabled.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/hex_text.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/socketcan_channel.hpp"
#include "exo/hil/tool_support.hpp"
#include "exoskeleton_hardware_parts.hpp"

namespace exo::controller {

using namespace hardware_detail;  // NOLINT(google-build-using-namespace): this file's own details

void ExoskeletonHardware::SafeCycles(RuntimeClock& clock, int max_cycles,
                                     const std::function<bool()>& done) noexcept {
  for (int k = 0; k < max_cycles; ++k) {
    const std::int64_t start = clock.Now();
    StartCycle(start);
    CollectCycle(clock, start);
    HardwareState st;
    Read(st);
    if (done()) return;
  }
}

DeactivateResult ExoskeletonHardware::Deactivate(RuntimeClock& clock) noexcept {
  DeactivateResult r;
  if (!configured_) {
    r.confirmed = true;
    return r;
  }
  const std::uint64_t start_cycle = cycle_;
  try {
    // Before the bring-up finished the drives never left the bring-up's hands: its safe state
    // (disable voltage, zero torque) is what the mirrors get.
    for (auto& b : buses_) {
      if (b->bringup) b->bringup->CommandSafeState();
    }
    const bool was_active = active_;
    active_ = false;
    HardwareCommand cmd;
    if (was_active) {
      // Quick stop with zero torque: the drives brake (0x605A) rather than let the arm fall.
      cmd.controlword.fill(kCwQuickStop);
      Write(cmd);
      // Done when no drive is in Operation enabled and none is still braking: with 0x605A
      // 5..8 (the bring-up's 6) a drive stays in Quick stop active, holding, and statusword bit
      // 10 says its stop is finished; disabling before that would release a moving joint.
      SafeCycles(clock, options_.quick_stop_cycles, [&] {
        Write(cmd);
        return std::none_of(joints_.begin(), joints_.end(), [](const auto& j) {
          const std::uint16_t sw = j->cycle.state.statusword;
          return (sw & 0x6F) == 0x27 ||                             // Operation enabled
                 ((sw & 0x6F) == 0x07 && (sw & (1U << 10)) == 0U);  // Quick stop, braking
        });
      });
    }
    cmd.controlword.fill(kCwDisableVoltage);
    Write(cmd);
    SafeCycles(clock, options_.disable_cycles, [&] {
      Write(cmd);
      return std::none_of(joints_.begin(), joints_.end(),
                          [](const auto& j) { return PowerStageOn(j->cycle.state.statusword); });
    });
    for (auto& s : sensors_) {
      (void)buses_[static_cast<std::size_t>(s->layout.bus)]->sink->Send(
          s->layout.profile->StopCommand());
    }
    for (auto& j : joints_) {
      (void)buses_[static_cast<std::size_t>(j->layout.bus)]->master->SendNmt(
          hil::canopen::NmtCommand::kEnterPreOperational, j->layout.entry->node);
    }
    FlushAll();
    if (bus_log_) {
      // Our last frames come back from the kernel after the last Spin(): into the log too.
      for (auto& b : buses_) {
        std::size_t n = 0;
        do {
          n = b->channel->ReceiveBatch(rx_);
          for (std::size_t i = 0; i < n; ++i) {
            bus_log_->Record(rx_[i].stamp_ns, b->channel->Name(), rx_[i].frame);
          }
        } while (n == rx_.size());
      }
      (void)bus_log_->Flush();
    }
    r.cycles = static_cast<int>(cycle_ - start_cycle);
    r.confirmed = true;
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      const Joint& j = *joints_[i];
      // A drive never heard from (no boot-up) cannot have been enabled by this master.
      const bool heard =
          buses_[static_cast<std::size_t>(j.layout.bus)]->master->Node(j.layout.entry->node).heard;
      if (heard && j.cycle.state.statusword != 0 && PowerStageOn(j.cycle.state.statusword)) {
        r.confirmed = false;
        if (!r.detail.empty()) r.detail += "; ";
        r.detail += "node " + std::to_string(j.layout.entry->node) + " (" + j.layout.entry->joint +
                    ") still " + StateText(j.cycle.state.statusword);
      }
    }
  } catch (...) {
    r.confirmed = false;
    r.detail = "shutdown interrupted by an exception";
  }
  return r;
}

}  // namespace exo::controller
