#include <yaml-cpp/yaml.h>

#include <fstream>
#include <span>
#include <stdexcept>

#include "exo/sim/devices/sim_state.hpp"
#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::sim::devices {
namespace {

using support::FormatNumber;
using support::YamlReader;

constexpr const char* kFormat = "exohil-sim-state 1";

std::string List(std::span<const double> v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ", ";
    out += FormatNumber(v[i]);
  }
  return out + "]";
}

std::string Bool(bool b) { return b ? "true" : "false"; }

// ---- reading --------------------------------------------------------------------------------

std::vector<double> ReadList(const YamlReader& r, const YAML::Node& parent, const std::string& key,
                             const char* name) {
  const YAML::Node n = r.Required(parent, key, name, "a list of numbers");
  const std::string full = YamlReader::Child(key, name);
  if (!n.IsSequence()) r.Fail(n, full, "expected a list of numbers");
  return r.Numbers(n, full, n.size());
}

double ReadNumber(const YamlReader& r, const YAML::Node& parent, const std::string& key,
                  const char* name) {
  return r.Number(r.Required(parent, key, name, "a number"), YamlReader::Child(key, name));
}

std::uint64_t ReadCount(const YamlReader& r, const YAML::Node& parent, const std::string& key,
                        const char* name) {
  return static_cast<std::uint64_t>(r.Integer(r.Required(parent, key, name, "a count"),
                                              YamlReader::Child(key, name), 0,
                                              std::numeric_limits<std::int64_t>::max()));
}

bool ReadBool(const YamlReader& r, const YAML::Node& parent, const std::string& key,
              const char* name) {
  return r.Bool(r.Required(parent, key, name, "true or false"), YamlReader::Child(key, name));
}

JointDriveState ReadDrive(const YamlReader& r, const YAML::Node& n, const std::string& key) {
  r.CheckKeys(n, key,
              {"command_nm", "brake_nm", "holding_brake_nm", "last_dry_nm", "last_dt_s",
               "anchor_rad", "sliding", "motor_active", "explicit_dry_nm", "impulse_limit",
               "target_velocity", "applied_impulse"});
  JointDriveState d;
  d.command_nm = ReadNumber(r, n, key, "command_nm");
  d.brake_nm = ReadNumber(r, n, key, "brake_nm");
  // Optional: states saved before the holding brake existed have none (released).
  if (n["holding_brake_nm"]) {
    d.holding_brake_nm =
        r.Number(n["holding_brake_nm"], YamlReader::Child(key, "holding_brake_nm"), 0, 1e6);
  }
  d.last_dry_nm = ReadNumber(r, n, key, "last_dry_nm");
  d.last_dt_s = ReadNumber(r, n, key, "last_dt_s");
  d.anchor_rad = ReadNumber(r, n, key, "anchor_rad");
  d.sliding = ReadBool(r, n, key, "sliding");
  d.motor_active = ReadBool(r, n, key, "motor_active");
  d.explicit_dry_nm = ReadNumber(r, n, key, "explicit_dry_nm");
  d.impulse_limit = ReadNumber(r, n, key, "impulse_limit");
  d.target_velocity = ReadNumber(r, n, key, "target_velocity");
  d.applied_impulse = ReadNumber(r, n, key, "applied_impulse");
  return d;
}

WorldState ReadWorld(const YamlReader& r, const YAML::Node& n) {
  const std::string key = "world";
  r.CheckKeys(
      n, key,
      {"time_s", "sub_steps", "exo_q", "exo_qd", "arm_q", "arm_qd", "drives",
       "exo_drive_warm_start", "exo_stop_warm_start", "arm_stop_warm_start", "strap_seats"});
  WorldState w;
  w.time_s = ReadNumber(r, n, key, "time_s");
  w.sub_steps = ReadCount(r, n, key, "sub_steps");
  w.exo_q = ReadList(r, n, key, "exo_q");
  w.exo_qd = ReadList(r, n, key, "exo_qd");
  w.arm_q = ReadList(r, n, key, "arm_q");
  w.arm_qd = ReadList(r, n, key, "arm_qd");
  const YAML::Node drives = r.Required(n, key, "drives", "a list of drive states");
  if (!drives.IsSequence()) r.Fail(drives, "world.drives", "expected a list of drive states");
  for (std::size_t i = 0; i < drives.size(); ++i) {
    w.drives.push_back(ReadDrive(r, drives[i], YamlReader::Item("world.drives", i)));
  }
  w.exo_drive_warm_start = ReadList(r, n, key, "exo_drive_warm_start");
  w.exo_stop_warm_start = ReadList(r, n, key, "exo_stop_warm_start");
  w.arm_stop_warm_start = ReadList(r, n, key, "arm_stop_warm_start");
  if (n["strap_seats"]) w.strap_seats = ReadList(r, n, key, "strap_seats");
  return w;
}

HumanState ReadHuman(const YamlReader& r, const YAML::Node& n) {
  r.CheckKeys(n, "human", {"effort", "motor", "task"});
  HumanState h;
  const YAML::Node e = r.Required(n, "human", "effort", "a mapping");
  r.CheckKeys(e, "human.effort", {"squared_torque", "absolute_torque", "peak_torque", "time"});
  h.effort.squared_torque = ReadNumber(r, e, "human.effort", "squared_torque");
  h.effort.absolute_torque = ReadNumber(r, e, "human.effort", "absolute_torque");
  h.effort.peak_torque = ReadNumber(r, e, "human.effort", "peak_torque");
  h.effort.time = ReadNumber(r, e, "human.effort", "time");
  const YAML::Node m = r.Required(n, "human", "motor", "a mapping");
  r.CheckKeys(m, "human.motor", {"calls", "saturated", "bad_inputs"});
  h.motor.calls = ReadCount(r, m, "human.motor", "calls");
  h.motor.saturated = ReadCount(r, m, "human.motor", "saturated");
  h.motor.bad_inputs = ReadCount(r, m, "human.motor", "bad_inputs");
  const YAML::Node t = r.Required(n, "human", "task", "a mapping");
  r.CheckKeys(t, "human.task", {"samples", "ik_failures"});
  h.task.samples = ReadCount(r, t, "human.task", "samples");
  h.task.ik_failures = ReadCount(r, t, "human.task", "ik_failures");
  return h;
}

}  // namespace

void SaveSimState(const SimState& s, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot be written");
  out << "# exohil simulator state (exo/sim/devices/sim_state.hpp); every number is exact\n"
      << "format: " << kFormat << "\n"
      << "scenario: \"" << s.scenario << "\"\n"
      << "subject: " << s.subject << "\n"
      << "seed: " << s.seed << "\n";
  if (s.trial_seed) out << "trial_seed: " << *s.trial_seed << "\n";
  if (s.unstrapped) out << "unstrapped: true\n";
  const WorldState& w = s.world;
  out << "world:\n"
      << "  time_s: " << FormatNumber(w.time_s) << "\n"
      << "  sub_steps: " << w.sub_steps << "\n"
      << "  exo_q: " << List(w.exo_q) << "\n"
      << "  exo_qd: " << List(w.exo_qd) << "\n"
      << "  arm_q: " << List(w.arm_q) << "\n"
      << "  arm_qd: " << List(w.arm_qd) << "\n"
      << "  drives:\n";
  for (const JointDriveState& d : w.drives) {
    out << "    - {command_nm: " << FormatNumber(d.command_nm)
        << ", brake_nm: " << FormatNumber(d.brake_nm)
        << ", holding_brake_nm: " << FormatNumber(d.holding_brake_nm)
        << ", last_dry_nm: " << FormatNumber(d.last_dry_nm)
        << ", last_dt_s: " << FormatNumber(d.last_dt_s)
        << ", anchor_rad: " << FormatNumber(d.anchor_rad) << ", sliding: " << Bool(d.sliding)
        << ", motor_active: " << Bool(d.motor_active)
        << ", explicit_dry_nm: " << FormatNumber(d.explicit_dry_nm)
        << ", impulse_limit: " << FormatNumber(d.impulse_limit)
        << ", target_velocity: " << FormatNumber(d.target_velocity)
        << ", applied_impulse: " << FormatNumber(d.applied_impulse) << "}\n";
  }
  out << "  exo_drive_warm_start: " << List(w.exo_drive_warm_start) << "\n"
      << "  exo_stop_warm_start: " << List(w.exo_stop_warm_start) << "\n"
      << "  arm_stop_warm_start: " << List(w.arm_stop_warm_start) << "\n";
  if (!w.strap_seats.empty()) out << "  strap_seats: " << List(w.strap_seats) << "\n";
  if (s.human) {
    const HumanState& h = *s.human;
    out << "human:\n"
        << "  effort: {squared_torque: " << FormatNumber(h.effort.squared_torque)
        << ", absolute_torque: " << FormatNumber(h.effort.absolute_torque)
        << ", peak_torque: " << FormatNumber(h.effort.peak_torque)
        << ", time: " << FormatNumber(h.effort.time) << "}\n"
        << "  motor: {calls: " << h.motor.calls << ", saturated: " << h.motor.saturated
        << ", bad_inputs: " << h.motor.bad_inputs << "}\n"
        << "  task: {samples: " << h.task.samples << ", ik_failures: " << h.task.ik_failures
        << "}\n";
  }
  out << "sensors:" << (s.sensors.empty() ? " []\n" : "\n");
  for (std::size_t i = 0; i < s.sensors.size(); ++i) {
    const FtSensorState& f = s.sensors[i];
    out << "  - name: \"" << (i < s.sensor_names.size() ? s.sensor_names[i] : "") << "\"\n"
        << "    rng: \"" << f.rng << "\"\n"
        << "    next_sample_s: " << FormatNumber(f.next_sample_s) << "\n"
        << "    wrench: " << List(f.output.wrench) << "\n"
        << "    overload_mask: " << static_cast<int>(f.output.overload_mask) << "\n"
        << "    time_s: " << FormatNumber(f.output.time_s) << "\n"
        << "    count: " << f.output.count << "\n";
  }
  out.flush();
  if (!out) throw std::runtime_error(path.string() + ": cannot be written");
}

SimState LoadSimState(const std::filesystem::path& path) {
  const YamlReader r = YamlReader::FromFile(path);
  const YAML::Node& root = r.root();
  r.CheckKeys(root, "",
              {"format", "scenario", "subject", "seed", "trial_seed", "unstrapped", "world",
               "human", "sensors"});
  const YAML::Node format = r.Required(root, "", "format", kFormat);
  if (r.String(format, "format") != kFormat) {
    r.Fail(format, "format", std::string("expected '") + kFormat + "', got " + format.Scalar());
  }
  SimState s;
  s.scenario = r.NonEmptyString(r.Required(root, "", "scenario", "a scenario name"), "scenario");
  s.subject = static_cast<int>(
      r.Integer(r.Required(root, "", "subject", "a subject id"), "subject", 1, 1'000'000));
  s.seed = ReadCount(r, root, "", "seed");
  if (root["trial_seed"]) s.trial_seed = ReadCount(r, root, "", "trial_seed");
  if (root["unstrapped"]) s.unstrapped = ReadBool(r, root, "", "unstrapped");
  s.world = ReadWorld(r, r.Required(root, "", "world", "a mapping"));
  if (const YAML::Node h = root["human"]) s.human = ReadHuman(r, h);
  const YAML::Node sensors = r.Required(root, "", "sensors", "a list of sensor states");
  if (!sensors.IsSequence()) r.Fail(sensors, "sensors", "expected a list of sensor states");
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const std::string key = YamlReader::Item("sensors", i);
    const YAML::Node& n = sensors[i];
    r.CheckKeys(n, key,
                {"name", "rng", "next_sample_s", "wrench", "overload_mask", "time_s", "count"});
    FtSensorState f;
    s.sensor_names.push_back(
        r.NonEmptyString(r.Required(n, key, "name", "the sensor's name"), key + ".name"));
    f.rng = r.NonEmptyString(r.Required(n, key, "rng", "the generator's text"), key + ".rng");
    f.next_sample_s = ReadNumber(r, n, key, "next_sample_s");
    const std::vector<double> w = r.Numbers(r.Required(n, key, "wrench", "6 numbers"),
                                            key + ".wrench", 6, "Fx Fy Fz Tx Ty Tz");
    std::copy(w.begin(), w.end(), f.output.wrench.begin());
    f.output.overload_mask = static_cast<std::uint8_t>(r.Integer(
        r.Required(n, key, "overload_mask", "a bit mask"), key + ".overload_mask", 0, 63));
    f.output.time_s = ReadNumber(r, n, key, "time_s");
    f.output.count = ReadCount(r, n, key, "count");
    s.sensors.push_back(f);
  }
  return s;
}

}  // namespace exo::sim::devices
