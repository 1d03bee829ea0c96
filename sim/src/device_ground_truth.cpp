#include <cerrno>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "exo/model/kinematics.hpp"
#include "exo/sim/devices/ground_truth.hpp"

namespace exo::sim::devices {
namespace {

constexpr std::size_t kLineBytes = std::size_t{64} * 1024;
constexpr const char* kAxes[6] = {"fx", "fy", "fz", "tx", "ty", "tz"};

}  // namespace

std::vector<std::string> GroundTruthColumns(const SimWorld& world, const SimBus& bus,
                                            const HumanArmDriver* human) {
  std::vector<std::string> c = {"sync", "cycles_since_sync", "t_s", "task_t_s"};
  const UrdfMultiBody& exo = world.exo();
  for (const char* group : {"exo_q_", "exo_qd_", "exo_tau_", "exo_fric_"}) {
    for (int j = 0; j < exo.num_joints(); ++j) c.push_back(group + exo.joint_name(j));
  }
  if (human != nullptr) {
    for (const char* group : {"arm_q_", "arm_qd_", "arm_tau_", "ref_q_", "ref_qd_"}) {
      for (int i = 0; i < 9; ++i) c.push_back(group + human->model().joint_name(i));
    }
    for (const char* a : {"ref_p_x", "ref_p_y", "ref_p_z"}) c.emplace_back(a);
    for (int s = 0; s < world.num_straps(); ++s) {
      const std::string p = "strap_" + world.strap(s).params().name + "_";
      for (const char* a : kAxes) c.push_back(p + a);
      for (const char* a : {"dx", "dy", "dz"}) c.push_back(p + a);
    }
  }
  for (std::size_t i = 0; i < bus.num_sensors(); ++i) {
    const std::string p = "ft_" + bus.sensor(i).entry().name + "_";
    for (const char* a : kAxes) c.push_back(p + a);
  }
  if (human != nullptr) {
    for (const char* a : {"effort_sq", "hand_p_x", "hand_p_y", "hand_p_z", "act_bb", "act_ad"}) {
      c.emplace_back(a);
    }
  }
  return c;
}

GroundTruthWriter::GroundTruthWriter(const std::filesystem::path& path, const SimWorld& world,
                                     const SimBus& bus, HumanArmDriver* human,
                                     const std::vector<std::string>& header)
    : path_(path),
      world_(&world),
      bus_(&bus),
      human_(human),
      stream_buffer_(1 << 20),
      line_(kLineBytes) {
  if (human != nullptr) {
    const human::Model9& arm = human->model();
    hand_frame_ = arm.FrameIndex("hand_end");  // throws naming it when the arm has none
    elbow_flexion_ = arm.JointIndex("elbow_flexion");
    shoulder_flexion_ = arm.JointIndex("shoulder_flexion");
    const auto e = static_cast<Eigen::Index>(elbow_flexion_);
    const auto s = static_cast<Eigen::Index>(shoulder_flexion_);
    activation_.emplace(human::ScaledFlexorGroups(arm.effort_limit()(e), arm.effort_limit()(s)));
  }
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error(path.string() + ": cannot open the ground-truth file for writing: " +
                             std::generic_category().message(errno));
  }
  std::setvbuf(file_, stream_buffer_.data(), _IOFBF, stream_buffer_.size());
  std::fprintf(file_, "# exo-sim ground truth, format 2 (columns: docs/simulator.md)\n");
  for (const std::string& h : header) std::fprintf(file_, "# %s\n", h.c_str());
  const std::vector<std::string> cols = GroundTruthColumns(world, bus, human);
  columns_ = cols.size();
  for (std::size_t i = 0; i < cols.size(); ++i) {
    std::fprintf(file_, "%s%s", i == 0 ? "" : ",", cols[i].c_str());
  }
  std::fputc('\n', file_);
  if (std::ferror(file_) != 0) ++write_errors_;
}

GroundTruthWriter::~GroundTruthWriter() {
  if (file_ != nullptr) {
    Flush();
    std::fclose(file_);
  }
}

void GroundTruthWriter::Put(double v) noexcept {
  if (used_ + 32 >= line_.size()) return;  // cannot happen with kLineBytes; never overflow
  if (!first_) line_[used_++] = ',';
  first_ = false;
  const int n = std::isnan(v) ? std::snprintf(line_.data() + used_, 32, "nan")
                              : std::snprintf(line_.data() + used_, 32, "%.9g", v);
  if (n > 0) used_ += static_cast<std::size_t>(n);
}

void GroundTruthWriter::PutInt(std::uint64_t v) noexcept {
  if (used_ + 32 >= line_.size()) return;
  if (!first_) line_[used_++] = ',';
  first_ = false;
  const int n = std::snprintf(line_.data() + used_, 32, "%llu", static_cast<unsigned long long>(v));
  if (n > 0) used_ += static_cast<std::size_t>(n);
}

void GroundTruthWriter::OnCycle(const CycleInfo& info) noexcept {
  used_ = 0;
  first_ = true;
  const SimWorld& w = *world_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PutInt(info.sync_count);
  PutInt(info.cycles_since_sync);
  Put(info.time_s);
  Put(human_ != nullptr ? human_->TaskTime(info.time_s) : nan);
  const int nj = w.exo().num_joints();
  for (int j = 0; j < nj; ++j) Put(w.drive(j).position_rad());
  for (int j = 0; j < nj; ++j) Put(w.drive(j).velocity_rad_s());
  for (int j = 0; j < nj; ++j) Put(w.drive(j).command_nm());
  for (int j = 0; j < nj; ++j) Put(w.drive(j).dry_friction_nm());
  human::Vector9 q = human::Vector9::Zero();
  human::Vector9 qd = human::Vector9::Zero();
  if (human_ != nullptr) {
    human_->ReadArm(w, q, qd);
    human_->ReferenceAt(info.time_s, ref_);
    for (int i = 0; i < 9; ++i) Put(q(i));
    for (int i = 0; i < 9; ++i) Put(qd(i));
    const auto tau = w.arm_torques();
    for (int i = 0; i < 9; ++i) {
      const auto j = static_cast<std::size_t>(human_->ArmJoint(i));
      Put(j < tau.size() ? tau[j] : nan);
    }
    for (int i = 0; i < 9; ++i) Put(ref_.q(i));
    for (int i = 0; i < 9; ++i) Put(ref_.qd(i));
    for (int a = 0; a < 3; ++a) Put(ref_.has_target ? ref_.p(a) : nan);
    for (int s = 0; s < w.num_straps(); ++s) {
      const StrapState& st = w.strap(s).state();
      for (int a = 0; a < 3; ++a) Put(st.force[a]);
      for (int a = 0; a < 3; ++a) Put(st.torque[a]);
      for (int a = 0; a < 3; ++a) Put(st.displacement[a]);
    }
  }
  for (std::size_t i = 0; i < bus_->num_sensors(); ++i) {
    for (const double v : bus_->sensor(i).true_wrench()) Put(v);
  }
  if (human_ != nullptr) {
    Put(human_->effort().squared_torque);
    exo::model::ForwardKinematics(human_->model(), arm_data_, q);
    Eigen::Isometry3d hand;
    if (exo::model::FramePlacement(human_->model(), arm_data_, hand_frame_, hand) ==
        exo::model::ModelStatus::kOk) {
      for (int a = 0; a < 3; ++a) Put(hand.translation()(a));
    } else {
      for (int a = 0; a < 3; ++a) Put(nan);
    }
    const auto tau = w.arm_torques();
    const auto applied = [&](int model_joint) {
      const auto j = static_cast<std::size_t>(human_->ArmJoint(model_joint));
      return j < tau.size() ? tau[j] : nan;
    };
    const human::MuscleActivation act =
        activation_->Compute(applied(elbow_flexion_), applied(shoulder_flexion_));
    Put(act.biceps_pct);
    Put(act.anterior_deltoid_pct);
  }
  line_[used_++] = '\n';
  if (std::fwrite(line_.data(), 1, used_, file_) != used_) ++write_errors_;
  ++rows_;
}

void GroundTruthWriter::Flush() noexcept {
  if (file_ != nullptr && std::fflush(file_) != 0) ++write_errors_;
}

}  // namespace exo::sim::devices
