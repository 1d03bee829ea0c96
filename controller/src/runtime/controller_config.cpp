#include "exo/controller/runtime/controller_config.hpp"

#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <string_view>

#include "exo/controller/law/law_config.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::controller {

std::string_view ToString(Pacing p) noexcept {
  switch (p) {
    case Pacing::kLockStep: return "lock-step";
    case Pacing::kRealTime: return "real-time";
  }
  return "?";
}

namespace {

using support::YamlReader;
using Handlers = YamlReader::KeyHandlers;

/// An integer in [lo, hi] as T.
template <typename T>
T Integer(const YamlReader& r, const YAML::Node& node, const std::string& key, T lo, T hi) {
  return static_cast<T>(
      r.Integer(node, key, static_cast<std::int64_t>(lo), static_cast<std::int64_t>(hi)));
}

}  // namespace

ControllerConfig LoadControllerConfig(const std::filesystem::path& path) {
  ControllerConfig c;
  c.source = path;
  const YamlReader r = YamlReader::FromFile(path);
  const YAML::Node& root = r.root();
  if (!root.IsMap()) r.Fail(root, "(file)", "expected a mapping of keys");
  const std::filesystem::path dir = path.parent_path();
  c.bus_map = dir / "can/bus_map.yaml";
  c.exoskeleton = dir / "exoskeleton.yaml";
  c.law_config = dir / "controller_law.yaml";
  // The times that detect a fault (a lost heartbeat, a missing RPDO, SYNC or frame): at most
  // 10 s, so that a dead master or drive is noticed within that (docs/controller.md
  // "Configuration"; under User-Mode Linux the tests use 5 s, processes stall there).
  constexpr int kMaxDetectionMs = 10'000;

  const Handlers cycle = {
      {"period_us",
       [&](const YAML::Node& n, const std::string& k) {
         c.period_us = Integer<std::uint32_t>(r, n, k, 100, 255'000);
       }},
      {"pacing",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string t = r.String(n, k);
         if (t == "lock-step") {
           c.pacing = Pacing::kLockStep;
         } else if (t == "real-time") {
           c.pacing = Pacing::kRealTime;
         } else {
           r.Fail(n, k, "unknown pacing '" + t + "' (expected lock-step or real-time)");
         }
       }},
      {"frame_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.frame_timeout_ms = Integer<std::uint32_t>(r, n, k, 1, kMaxDetectionMs);
       }},
  };
  const Handlers master = {
      {"node_id",
       [&](const YAML::Node& n, const std::string& k) {
         c.master_node_id = Integer<std::uint8_t>(r, n, k, 1, 127);
       }},
      {"heartbeat_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.master_heartbeat_ms = Integer<std::uint16_t>(r, n, k, 0, kMaxDetectionMs);
       }},
  };
  const Handlers bringup = {
      {"reset_communication",
       [&](const YAML::Node& n, const std::string& k) { c.reset_communication = r.Bool(n, k); }},
      {"boot_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.boot_timeout_ms = Integer<std::uint32_t>(r, n, k, 1, 600'000);
       }},
      {"configure_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.configure_timeout_ms = Integer<std::uint32_t>(r, n, k, 1, 600'000);
       }},
      {"start_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.start_timeout_ms = Integer<std::uint32_t>(r, n, k, 1, 600'000);
       }},
      {"enable_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.enable_timeout_ms = Integer<std::uint32_t>(r, n, k, 1, 600'000);
       }},
      {"drive_heartbeat_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.drive_heartbeat_ms = Integer<std::uint16_t>(r, n, k, 1, kMaxDetectionMs);
       }},
      {"heartbeat_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.heartbeat_timeout_ms = Integer<std::uint16_t>(r, n, k, 0, kMaxDetectionMs);
       }},
      {"rpdo_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.rpdo_timeout_ms = Integer<int>(r, n, k, 0, kMaxDetectionMs);
       }},
      {"sync_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.sync_timeout_ms = Integer<int>(r, n, k, 0, kMaxDetectionMs);
       }},
      {"quick_stop_option",
       [&](const YAML::Node& n, const std::string& k) {
         c.quick_stop_option = Integer<int>(r, n, k, 0, 8);
       }},
      {"sdo_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.sdo_timeout_ms = Integer<std::uint32_t>(r, n, k, 1, 60'000);
       }},
      {"allow_fault_reset",
       [&](const YAML::Node& n, const std::string& k) { c.allow_fault_reset = r.Bool(n, k); }},
      {"sensor_start_cycles",
       [&](const YAML::Node& n, const std::string& k) {
         c.sensor_start_cycles = Integer<int>(r, n, k, 1, 100'000);
       }},
  };
  const Handlers shutdown = {
      {"quick_stop_cycles",
       [&](const YAML::Node& n, const std::string& k) {
         c.quick_stop_cycles = Integer<int>(r, n, k, 0, 100'000);
       }},
      {"disable_cycles",
       [&](const YAML::Node& n, const std::string& k) {
         c.disable_cycles = Integer<int>(r, n, k, 1, 100'000);
       }},
  };
  const Handlers log = {
      {"path",
       [&](const YAML::Node& n, const std::string& k) {
         // Relative to the file's folder, as every other path of the file ("" = none).
         c.log_path = r.String(n, k).empty() ? std::filesystem::path() : r.Path(n, k);
       }},
      {"capacity",
       [&](const YAML::Node& n, const std::string& k) {
         c.log_capacity = Integer<int>(r, n, k, 16, 1'000'000);
       }},
  };
  const auto ignore = [](const YAML::Node&, const std::string&) {};
  const Handlers top = {
      {"bus_map", [&](const YAML::Node& n, const std::string& k) { c.bus_map = r.Path(n, k); }},
      {"exoskeleton",
       [&](const YAML::Node& n, const std::string& k) { c.exoskeleton = r.Path(n, k); }},
      {"law_config",
       [&](const YAML::Node& n, const std::string& k) { c.law_config = r.Path(n, k); }},
      {"method",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string where =
             path.string() + ":" + std::to_string(n.Mark().line + 1) + ": " + k;
         try {
           c.method = ParseMethod(r.String(n, k), where);
         } catch (const ControllerConfigError&) {
           throw;
         } catch (const std::exception& e) {
           throw ControllerConfigError(e.what());
         }
       }},
      {"cycle", [&](const YAML::Node& n, const std::string& k) { r.Section(n, k, cycle); }},
      {"master", [&](const YAML::Node& n, const std::string& k) { r.Section(n, k, master); }},
      {"bringup", [&](const YAML::Node& n, const std::string& k) { r.Section(n, k, bringup); }},
      {"shutdown", [&](const YAML::Node& n, const std::string& k) { r.Section(n, k, shutdown); }},
      {"log", [&](const YAML::Node& n, const std::string& k) { r.Section(n, k, log); }},
      {"signals", ignore},  // LoadSignalConfig()
      {"safety", ignore},   // LoadSafetyConfig()
  };
  r.Section(root, "", top);
  return c;
}

}  // namespace exo::controller
