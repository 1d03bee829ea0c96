#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/human_arm.hpp"
#include "exo/model/urdf_loader.hpp"
#include "exo/sim/devices/sim_session.hpp"

namespace exo::sim::devices {
namespace {

btVector3 ToBt(const Eigen::Vector3d& v, double scale) {
  return {v.x() * scale, v.y() * scale, v.z() * scale};
}

void Apply(const std::optional<human::StrapSettings>& s, StrapParams& p) {
  if (!s) return;
  constexpr double kDeg = std::numbers::pi / 180.0;
  if (s->offset_mm) p.offset_position = ToBt(*s->offset_mm, 1e-3);
  if (s->offset_deg) p.offset_rotation = ToBt(*s->offset_deg, kDeg);
  if (s->stiffness_n_per_mm) p.stiffness_linear = ToBt(*s->stiffness_n_per_mm, 1e3);
  if (s->stiffness_nm_per_rad) p.stiffness_angular = ToBt(*s->stiffness_nm_per_rad, 1.0);
  if (s->damping_ns_per_m) p.damping_linear = ToBt(*s->damping_ns_per_m, 1.0);
  if (s->damping_nms_per_rad) p.damping_angular = ToBt(*s->damping_nms_per_rad, 1.0);
}

/// The trial's drawn donning on top of the scenario's: offsets added, gains times tightness.
void Apply(const CuffDonning& d, StrapParams& p) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (int a = 0; a < 3; ++a) {
    const auto i = static_cast<std::size_t>(a);
    p.offset_position[a] += d.offset_mm[i] * 1e-3;
    p.offset_rotation[a] += d.offset_deg[i] * kDeg;
  }
  p.stiffness_linear *= d.tightness;
  p.stiffness_angular *= d.tightness;
  p.damping_linear *= d.tightness;
  p.damping_angular *= d.tightness;
}

/// No load at all: zero gains give exactly zero strap wrench whatever the displacement.
void Unstrap(StrapParams& p) {
  p.stiffness_linear.setZero();
  p.stiffness_angular.setZero();
  p.damping_linear.setZero();
  p.damping_angular.setZero();
}

std::string SessionLabel(const std::optional<std::uint64_t>& trial_seed, bool unstrapped) {
  std::string s;
  if (trial_seed) s += "trial_seed " + std::to_string(*trial_seed);
  if (unstrapped) s += std::string(s.empty() ? "" : ", ") + "unstrapped";
  return s.empty() ? "nominal" : s;
}

}  // namespace

SceneParams SceneFor(const human::Scenario& scenario, const WorldParams& world,
                     const TrialDraw* trial, bool unstrapped) {
  SceneParams p;
  p.world = world;
  for (StrapParams& s : p.straps) {
    if (s.name == "UA") Apply(scenario.straps.ua, s);
    if (s.name == "FA") Apply(scenario.straps.fa, s);
    if (s.name == "HA") Apply(scenario.straps.ha, s);
    if (trial != nullptr) {
      for (const CuffDonning& d : trial->cuffs) {
        if (d.name == s.name) Apply(d, s);
      }
    }
    if (unstrapped) Unstrap(s);
  }
  return p;
}

SimSession::SimSession(const SimConfig& config, const SessionOptions& options,
                       const ChannelOpener& open)
    : config_(config) {
  map_ = hil::LoadBusMap(config.bus_map);
  const std::vector<human::Scenario> scenarios =
      human::LoadScenarioDirectory(config.scenarios.string());
  if (options.scenario.empty()) throw std::runtime_error("no scenario given (--scenario NAME)");
  scenario_ = human::FindScenario(scenarios, options.scenario);
  subject_ = options.subject != 0 ? options.subject : scenario_.subject;
  seed_ = options.seed.value_or(config.seed);
  unstrapped_ = options.unstrapped;
  if (options.trial_seed) trial_ = DrawTrial(config.trial, *options.trial_seed);

  exo_urdf_ = model::LoadConfiguredExoskeleton(config.exoskeleton.string());
  std::shared_ptr<const human::Model9> arm_model;
  if (config.human) {
    const model::SubjectsFile subjects = model::LoadSubjects(config.subjects.string());
    const model::Subject* found = nullptr;
    try {
      found = &model::FindSubject(subjects, subject_);
    } catch (const std::runtime_error& e) {
      // Who asked for it: the command line or the scenario's file.
      throw std::runtime_error(
          std::string(e.what()) + ", asked for by " +
          (options.subject != 0 ? std::string("--subject") : scenario_.source + ": subject"));
    }
    const model::Subject& subject = *found;
    arm_urdf_ = model::LoadUrdfString(model::GenerateArmUrdf(subject, subjects.settings),
                                      "arm of subject " + std::to_string(subject_));
    arm_model = std::make_shared<const human::Model9>(
        human::Model9::FromUrdf(*arm_urdf_, "arm of subject " + std::to_string(subject_)));
  }

  WorldParams wp;
  wp.sub_step_s = config.SubStep();
  wp.friction = config.friction;
  wp.joint_limits = config.joint_limits;
  wp.solver_iterations = config.solver_iterations;
  SceneParams scene = SceneFor(scenario_, wp, trial_ ? &*trial_ : nullptr, unstrapped_);
  scene.engagement = config.strap_engagement;  // the donning phase (docs/simulator.md)
  world_ = std::make_unique<SimWorld>(*exo_urdf_, arm_urdf_.get(), scene);

  if (config.human) {
    human::Task task(scenario_.task, arm_model, scenario_.source + ": " + scenario_.name);
    human::MotorParameters motor = human::DefaultMotorParameters(*arm_model);
    motor.feedforward_scale = config.feedforward_scale;
    motor.hand_stiffness.setConstant(config.hand_stiffness);
    motor.hand_damping.setConstant(config.hand_damping);
    motor.stiffness *= config.joint_impedance_scale;  // co-contraction (a stiff wearer)
    motor.damping *= config.joint_impedance_scale;
    if (trial_) motor.noise = trial_->motor_noise;
    human_ = std::make_unique<HumanArmDriver>(*world_, arm_model, std::move(task), motor,
                                              HumanTimeline{config.hold_s, config.lead_in_s});
    world_->SetArmTorqueSource(human_.get());
  }

  std::vector<std::unique_ptr<hil::CanChannel>> channels;
  for (const hil::BusEntry& b : map_.buses) channels.push_back(open(b));

  SimBusParams bp;
  bp.cycle_period_ns = config.cycle_period_ns;
  bp.drive.slave.sdo_timeout_ns = config.sdo_timeout_ms * 1'000'000;
  bp.sensor.noise_std = config.sensor_noise_std;
  bp.sensor.bias = config.sensor_bias;
  bp.sensor.rate_hz = config.sensor_rate_hz;
  bp.sensor.seed = seed_;
  bp.i2t = config.i2t;
  bp.holding_brakes = config.holding_brakes;
  bp.master_loss_periods = config.master_loss_periods;
  bp.hardware_drives = config.hardware_drives;
  bus_ = std::make_unique<SimBus>(map_, config.bus_map.parent_path(), *world_, std::move(channels),
                                  bp);
  std::vector<FaultSpec> faults = config.faults;
  faults.insert(faults.end(), options.faults.begin(), options.faults.end());
  if (options.error_frames) bus_->SetErrorFrameEmitter(options.error_frames);
  bus_->SetFaults(faults);

  if (!options.truth_path.empty()) {
    std::vector<std::string> header{
        "config " + config.source.string(),
        "scenario " + scenario_.name + " (" + scenario_.source + ")",
        "subject " + std::to_string(subject_),
        "seed " + std::to_string(seed_),
        "cycle_period_s " + std::to_string(static_cast<double>(config.cycle_period_ns) * 1e-9),
        "sub_step_s " + std::to_string(wp.sub_step_s),
        "human hold_s " + std::to_string(config.hold_s) + " lead_in_s " +
            std::to_string(config.lead_in_s),
        "straps attach_s " + std::to_string(config.strap_engagement.attach_s) + " engage_s " +
            std::to_string(config.strap_engagement.engage_s)};
    if (trial_) {
      header.push_back("trial_seed " + std::to_string(trial_->seed));
      for (const CuffDonning& c : trial_->cuffs) header.push_back("trial " + DescribeCuff(c));
      header.push_back("trial " + DescribeMotorNoise(config.trial));
    }
    if (unstrapped_) header.emplace_back("unstrapped");
    truth_ = std::make_unique<GroundTruthWriter>(options.truth_path, *world_, *bus_, human_.get(),
                                                 header);
    bus_->SetObserver(truth_.get());
  }
}

SimSession::~SimSession() {
  if (bus_) bus_->SetObserver(nullptr);
  if (world_) world_->SetArmTorqueSource(nullptr);
}

SimState SimSession::State() const {
  SimState s;
  s.scenario = scenario_.name;
  s.subject = subject_;
  s.seed = seed_;
  if (trial_) s.trial_seed = trial_->seed;
  s.unstrapped = unstrapped_;
  s.world = world_->State();
  if (human_) s.human = human_->State();
  for (std::size_t i = 0; i < bus_->num_sensors(); ++i) {
    s.sensor_names.push_back(bus_->sensor(i).entry().name);
    s.sensors.push_back(bus_->sensor(i).model().State());
  }
  return s;
}

void SimSession::SetState(const SimState& s) {
  const auto refuse = [](const std::string& what) {
    throw std::runtime_error("saved state: " + what);
  };
  if (s.scenario != scenario_.name) {
    refuse("saved from scenario '" + s.scenario + "', this run is '" + scenario_.name + "'");
  }
  if (s.subject != subject_) {
    refuse("saved with subject " + std::to_string(s.subject) + ", this run has " +
           std::to_string(subject_));
  }
  if (s.seed != seed_) {
    refuse("saved with seed " + std::to_string(s.seed) + ", this run has " + std::to_string(seed_));
  }
  const std::optional<std::uint64_t> trial_seed =
      trial_ ? std::optional<std::uint64_t>(trial_->seed) : std::nullopt;
  if (s.trial_seed != trial_seed || s.unstrapped != unstrapped_) {
    refuse("saved with " + SessionLabel(s.trial_seed, s.unstrapped) + ", this run has " +
           SessionLabel(trial_seed, unstrapped_));
  }
  if (s.human.has_value() != (human_ != nullptr)) {
    refuse(human_ ? "has no person, this run simulates one" : "has a person, this run none");
  }
  if (s.sensors.size() != bus_->num_sensors() || s.sensor_names.size() != s.sensors.size()) {
    refuse(std::to_string(s.sensors.size()) + " sensors, the bus map has " +
           std::to_string(bus_->num_sensors()));
  }
  for (std::size_t i = 0; i < s.sensors.size(); ++i) {
    if (s.sensor_names[i] != bus_->sensor(i).entry().name) {
      refuse("sensor " + std::to_string(i) + " is '" + s.sensor_names[i] + "', the bus map's is '" +
             bus_->sensor(i).entry().name + "'");
    }
  }
  for (std::size_t i = 0; i < s.sensors.size(); ++i) {
    FtSensorModel probe = bus_->sensor(i).model();  // a bad generator text throws here, first
    probe.SetState(s.sensors[i]);
  }
  world_->SetState(s.world);  // checks its sizes before it changes anything
  if (human_) human_->SetState(*s.human);
  for (std::size_t i = 0; i < s.sensors.size(); ++i) bus_->sensor(i).model().SetState(s.sensors[i]);
}

void SimSession::Flush() noexcept {
  if (truth_) truth_->Flush();
}

}  // namespace exo::sim::devices
