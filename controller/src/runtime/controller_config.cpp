#include "exo/controller/runtime/controller_config.hpp"

#include <yaml-cpp/yaml.h>

#include <functional>
#include <limits>
#include <map>
#include <string_view>

#include "exo/controller/law/law_config.hpp"

namespace exo::controller {

std::string_view ToString(Pacing p) noexcept {
  switch (p) {
    case Pacing::kLockStep: return "lock-step";
    case Pacing::kRealTime: return "real-time";
  }
  return "?";
}

namespace {

class Reader {
 public:
  explicit Reader(std::filesystem::path file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key,
                         const std::string& problem) const {
    const int line = node.IsDefined() ? node.Mark().line + 1 : 0;
    throw ControllerConfigError(file_.string() + ":" + std::to_string(line) + ": " + key + ": " +
                                problem);
  }

  template <typename T>
  T Integer(const YAML::Node& node, const std::string& key, T lo, T hi) const {
    long long v = 0;
    try {
      if (!node.IsScalar()) throw YAML::Exception(node.Mark(), "not a scalar");
      v = node.as<long long>();
    } catch (const YAML::Exception&) {
      Fail(node, key,
           "expected an integer " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" +
               (node.IsScalar() ? node.Scalar() : std::string("(not a scalar)")) + "'");
    }
    if (v < static_cast<long long>(lo) || v > static_cast<long long>(hi)) {
      Fail(node, key,
           "expected " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " +
               std::to_string(v));
    }
    return static_cast<T>(v);
  }

  bool Bool(const YAML::Node& node, const std::string& key) const {
    try {
      if (!node.IsScalar()) throw YAML::Exception(node.Mark(), "not a scalar");
      return node.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(node, key, "expected true or false");
    }
  }

  std::string Text(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(node, key, "expected a string");
    return node.Scalar();
  }

  std::filesystem::path Path(const YAML::Node& node, const std::string& key) const {
    const std::string t = Text(node, key);
    if (t.empty()) Fail(node, key, "expected a path, got an empty string");
    const std::filesystem::path p(t);
    return p.is_absolute() ? p : file_.parent_path() / p;
  }

  /// Calls `on(key, value)` for each entry of mapping `node`; keys not in `known` are errors.
  void Section(
      const YAML::Node& node, const std::string& prefix,
      const std::map<std::string, std::function<void(const YAML::Node&, const std::string&)>>&
          known) const {
    if (!node.IsMap()) Fail(node, prefix, "expected a mapping");
    for (const auto& kv : node) {
      const std::string k = kv.first.as<std::string>();
      const std::string full = prefix.empty() ? k : std::string(prefix).append(".").append(k);
      const auto it = known.find(k);
      if (it == known.end()) {
        std::string list;
        for (const auto& [name, fn] : known) list += (list.empty() ? "" : ", ") + name;
        Fail(kv.first, full, "unknown key (expected one of: " + list + ")");
      }
      it->second(kv.second, full);
    }
  }

 private:
  std::filesystem::path file_;
};

using Handlers = std::map<std::string, std::function<void(const YAML::Node&, const std::string&)>>;

}  // namespace

ControllerConfig LoadControllerConfig(const std::filesystem::path& path) {
  ControllerConfig c;
  c.source = path;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::BadFile&) {
    throw ControllerConfigError(path.string() + ":0: (file): cannot be read");
  } catch (const YAML::Exception& e) {
    throw ControllerConfigError(path.string() + ":" + std::to_string(e.mark.line + 1) +
                                ": (file): not valid YAML: " + e.msg);
  }
  const Reader r(path);
  if (!root.IsMap()) r.Fail(root, "(file)", "expected a mapping of keys");
  const std::filesystem::path dir = path.parent_path();
  c.bus_map = dir / "can/bus_map.yaml";
  c.exoskeleton = dir / "exoskeleton.yaml";
  c.law_config = dir / "controller_law.yaml";
  constexpr auto kU16 = std::numeric_limits<std::uint16_t>::max();

  const Handlers cycle = {
      {"period_us",
       [&](const YAML::Node& n, const std::string& k) {
         c.period_us = r.Integer<std::uint32_t>(n, k, 100, 255'000);
       }},
      {"pacing",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string t = r.Text(n, k);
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
         c.frame_timeout_ms = r.Integer<std::uint32_t>(n, k, 1, 60'000);
       }},
  };
  const Handlers master = {
      {"node_id",
       [&](const YAML::Node& n, const std::string& k) {
         c.master_node_id = r.Integer<std::uint8_t>(n, k, 1, 127);
       }},
      {"heartbeat_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.master_heartbeat_ms = r.Integer<std::uint16_t>(n, k, 0, kU16);
       }},
  };
  const Handlers bringup = {
      {"reset_communication",
       [&](const YAML::Node& n, const std::string& k) { c.reset_communication = r.Bool(n, k); }},
      {"boot_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.boot_timeout_ms = r.Integer<std::uint32_t>(n, k, 1, 600'000);
       }},
      {"configure_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.configure_timeout_ms = r.Integer<std::uint32_t>(n, k, 1, 600'000);
       }},
      {"start_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.start_timeout_ms = r.Integer<std::uint32_t>(n, k, 1, 600'000);
       }},
      {"enable_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.enable_timeout_ms = r.Integer<std::uint32_t>(n, k, 1, 600'000);
       }},
      {"drive_heartbeat_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.drive_heartbeat_ms = r.Integer<std::uint16_t>(n, k, 1, kU16);
       }},
      {"heartbeat_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.heartbeat_timeout_ms = r.Integer<std::uint16_t>(n, k, 0, kU16);
       }},
      {"sdo_timeout_ms",
       [&](const YAML::Node& n, const std::string& k) {
         c.sdo_timeout_ms = r.Integer<std::uint32_t>(n, k, 1, 60'000);
       }},
      {"allow_fault_reset",
       [&](const YAML::Node& n, const std::string& k) { c.allow_fault_reset = r.Bool(n, k); }},
      {"sensor_start_cycles",
       [&](const YAML::Node& n, const std::string& k) {
         c.sensor_start_cycles = r.Integer<int>(n, k, 1, 100'000);
       }},
  };
  const Handlers shutdown = {
      {"quick_stop_cycles",
       [&](const YAML::Node& n, const std::string& k) {
         c.quick_stop_cycles = r.Integer<int>(n, k, 0, 100'000);
       }},
      {"disable_cycles",
       [&](const YAML::Node& n, const std::string& k) {
         c.disable_cycles = r.Integer<int>(n, k, 1, 100'000);
       }},
  };
  const Handlers log = {
      {"path",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string t = r.Text(n, k);
         c.log_path = t.empty() ? std::filesystem::path() : std::filesystem::path(t);
       }},
      {"capacity",
       [&](const YAML::Node& n, const std::string& k) {
         c.log_capacity = r.Integer<int>(n, k, 16, 1'000'000);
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
           c.method = ParseMethod(r.Text(n, k), where);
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
