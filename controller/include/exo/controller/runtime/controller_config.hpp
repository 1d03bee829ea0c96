#pragma once
/// @file
/// The runtime's configuration file, config/controller.yaml (docs/controller.md, "Configuration",
/// lists every key; the file itself comments each one). Paths in it are relative to its folder.
///
/// Top-level keys: bus_map, exoskeleton, law_config, method, cycle {period_us, pacing,
/// frame_timeout_ms}, master {node_id, heartbeat_ms}, bringup {reset_communication,
/// boot_timeout_ms, configure_timeout_ms, start_timeout_ms, enable_timeout_ms,
/// drive_heartbeat_ms, heartbeat_timeout_ms, rpdo_timeout_ms, sync_timeout_ms,
/// quick_stop_option, sdo_timeout_ms, allow_fault_reset,
/// sensor_start_cycles}, shutdown {quick_stop_cycles, disable_cycles}, log {path, capacity},
/// and the sections `signals:` and `safety:`, which belong to the signal chain
/// (signals/signal_chain.hpp) and the supervisor (safety/supervisor.hpp) and are read by their
/// own loaders. Every key of this file's own sections is optional (defaults below); unknown
/// keys are errors.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "exo/controller/law/control_law.hpp"
#include "exo/support/config_error.hpp"

namespace exo::controller {

/// A configuration error; what() is "<file>:<line>: <key>: <problem>".
using ControllerConfigError = support::ConfigError;

/// How SYNCs are paced.
enum class Pacing : std::uint8_t {
  kLockStep,  ///< next SYNC once every frame of the cycle is in (or frame_timeout) and computed
  kRealTime,  ///< SYNC every period from CLOCK_MONOTONIC
};
/// "lock-step", "real-time".
std::string_view ToString(Pacing p) noexcept;

/// The runtime's configuration (see the file comment).
struct ControllerConfig {
  std::filesystem::path source;       ///< the file read
  std::filesystem::path bus_map;      ///< absolute or relative to the working directory
  std::filesystem::path exoskeleton;  ///< exoskeleton.yaml
  std::filesystem::path law_config;   ///< controller_law.yaml
  Method method = Method::kBasFcm;
  std::uint32_t period_us = 12'500;  ///< cycle period T [us] (80 Hz, the paper's rate)
  Pacing pacing = Pacing::kLockStep;
  std::uint32_t frame_timeout_ms = 100;  ///< lock-step: longest wait for a cycle's frames [ms]
  std::uint8_t master_node_id = 127;     ///< the master's own heartbeat id
  std::uint16_t master_heartbeat_ms = 100;
  bool reset_communication = true;
  std::uint32_t boot_timeout_ms = 3000;
  std::uint32_t configure_timeout_ms = 10'000;
  std::uint32_t start_timeout_ms = 1000;
  std::uint32_t enable_timeout_ms = 2000;
  std::uint16_t drive_heartbeat_ms = 100;
  std::uint16_t heartbeat_timeout_ms = 300;
  /// The drives' RPDO deadline (0x1400:5) [ms], overriding the bus map's event_timer_ms; 0 =
  /// off; -1: the bus map's in real-time pacing, in lock-step heartbeat_timeout_ms, at least
  /// frame_timeout_ms + 2 periods (a lock-step cycle lasts as long as both processes take, on
  /// the wall clock the drive counts the deadline in; ExoskeletonHardware applies it).
  int rpdo_timeout_ms = -1;
  /// The drives' SYNC deadline (0x2010) [ms]; 0 = off; -1: the RPDO1 deadline.
  int sync_timeout_ms = -1;
  /// 0x605A written to every drive, 0..8 (6: brake and hold; hil::BringupOptions).
  int quick_stop_option = 6;
  std::uint32_t sdo_timeout_ms = 500;
  bool allow_fault_reset = false;
  int sensor_start_cycles = 20;
  int quick_stop_cycles = 40;
  int disable_cycles = 20;
  std::filesystem::path
      log_path;             ///< empty = no signal log; as read, relative to the file's folder
  int log_capacity = 4096;  ///< records buffered for the log writer thread
};

/// Reads and checks config/controller.yaml (not the signals/safety sections, nor the law's
/// file). Throws ControllerConfigError naming the file, line and key: unreadable, not YAML,
/// unknown key, wrong type, out of range, unknown method or pacing.
ControllerConfig LoadControllerConfig(const std::filesystem::path& path);

}  // namespace exo::controller
