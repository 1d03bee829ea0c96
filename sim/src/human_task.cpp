#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/sim/human/task.hpp"

namespace exo::sim::human {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

struct KindName {
  TaskKind kind;
  std::string_view name;
};
constexpr std::array<KindName, 11> kKindNames = {{
    {TaskKind::kElbowFlexion, "elbow_flexion"},
    {TaskKind::kShoulderFlexion, "shoulder_flexion"},
    {TaskKind::kShoulderRotation, "shoulder_rotation"},
    {TaskKind::kShoulderAbduction, "shoulder_abduction"},
    {TaskKind::kArmLift, "arm_lift"},
    {TaskKind::kArmOutwardSwing, "arm_outward_swing"},
    {TaskKind::kSliderTrack, "slider_track"},
    {TaskKind::kTraceCircle, "trace_circle"},
    {TaskKind::kTraceSquare, "trace_square"},
    {TaskKind::kPunch, "punch"},
    {TaskKind::kFastCircle, "fast_circle"},
}};

// Joint indices of the generated arm (chain order of exo::model::GenerateArmUrdf).
constexpr int kShoulderFlexion = 2;
constexpr int kShoulderAbduction = 3;
constexpr int kShoulderRotation = 4;
constexpr int kElbowFlexion = 5;

Vector9 PostureDeg(double sh_flexion, double sh_abduction, double sh_rotation, double elbow) {
  Vector9 q = Vector9::Zero();
  q(kShoulderFlexion) = sh_flexion * kDeg;
  q(kShoulderAbduction) = sh_abduction * kDeg;
  q(kShoulderRotation) = sh_rotation * kDeg;
  q(kElbowFlexion) = elbow * kDeg;
  return q;
}

/// Minimum-jerk rest-to-rest profile sigma(tau), tau in [0, 1], and its derivatives in tau.
void MinimumJerk(double tau, double& s, double& sd, double& sdd) noexcept {
  tau = std::clamp(tau, 0.0, 1.0);
  const double t2 = tau * tau;
  const double t3 = t2 * tau;
  s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
  sd = 30.0 * t2 * (1.0 - 2.0 * tau + t2);
  sdd = 60.0 * tau - 180.0 * t2 + 120.0 * t3;
}

/// Plane basis (u, v) in the arm base frame.
void PlaneAxes(PathPlane plane, Eigen::Vector3d& u, Eigen::Vector3d& v) noexcept {
  switch (plane) {
    case PathPlane::kFrontal:
      u = -Eigen::Vector3d::UnitY();
      v = Eigen::Vector3d::UnitZ();
      return;
    case PathPlane::kSagittal:
      u = Eigen::Vector3d::UnitX();
      v = Eigen::Vector3d::UnitZ();
      return;
    case PathPlane::kHorizontal:
      u = Eigen::Vector3d::UnitX();
      v = Eigen::Vector3d::UnitY();
      return;
  }
}

/// Point of the rounded square (half side h, corner radius r, centred at 0) at arc length s
/// from the middle of the bottom side, counter-clockwise: position x, unit tangent dx/ds and
/// curvature vector d2x/ds2.
void RoundedSquare(double h, double r, double s, Eigen::Vector2d& x, Eigen::Vector2d& x1,
                   Eigen::Vector2d& x2) noexcept {
  const double l = 2.0 * (h - r);  // straight part of each side
  const double quarter = l + 0.5 * kPi * r;
  s = std::fmod(s, 4.0 * quarter);
  if (s < 0.0) s += 4.0 * quarter;
  const int k = std::min(3, static_cast<int>(s / quarter));
  const double sq = s - k * quarter;
  if (sq < 0.5 * l) {
    x = Eigen::Vector2d(sq, -h);
    x1 = Eigen::Vector2d(1.0, 0.0);
    x2.setZero();
  } else if (sq < 0.5 * l + 0.5 * kPi * r) {
    const double phi = -0.5 * kPi + (sq - 0.5 * l) / r;
    x = Eigen::Vector2d(0.5 * l + r * std::cos(phi), -0.5 * l + r * std::sin(phi));
    x1 = Eigen::Vector2d(-std::sin(phi), std::cos(phi));
    x2 = Eigen::Vector2d(-std::cos(phi), -std::sin(phi)) / r;
  } else {
    x = Eigen::Vector2d(h, -0.5 * l + (sq - 0.5 * l - 0.5 * kPi * r));
    x1 = Eigen::Vector2d(0.0, 1.0);
    x2.setZero();
  }
  const Eigen::Rotation2Dd rotation(0.5 * kPi * k);
  x = rotation * x;
  x1 = rotation * x1;
  x2 = rotation * x2;
}

std::runtime_error TaskError(std::string_view label, const std::string& what) {
  return std::runtime_error(std::string(label) + ": " + what);
}

std::string Fmt(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.4g", value);
  return buffer;
}

}  // namespace

std::string_view TaskKindName(TaskKind kind) noexcept {
  for (const KindName& k : kKindNames) {
    if (k.kind == kind) return k.name;
  }
  return "unknown";
}

std::optional<TaskKind> ParseTaskKind(std::string_view name) noexcept {
  for (const KindName& k : kKindNames) {
    if (k.name == name) return k.kind;
  }
  return std::nullopt;
}

std::string TaskKindNames() {
  std::string names;
  for (const KindName& k : kKindNames) {
    if (!names.empty()) names += ", ";
    names += k.name;
  }
  return names;
}

bool IsJointTask(TaskKind kind) noexcept {
  switch (kind) {
    case TaskKind::kElbowFlexion:
    case TaskKind::kShoulderFlexion:
    case TaskKind::kShoulderRotation:
    case TaskKind::kShoulderAbduction:
    case TaskKind::kArmLift:
    case TaskKind::kArmOutwardSwing: return true;
    default: return false;
  }
}

TaskParameters DefaultTaskParameters(TaskKind kind) {
  TaskParameters p;
  p.kind = kind;
  auto one = [&p](int joint, double center_deg, double amplitude_deg) {
    p.num_joints = 1;
    p.pendulum[0] = PendulumJoint{joint, center_deg * kDeg, amplitude_deg * kDeg};
  };
  auto two = [&p](PendulumJoint a, PendulumJoint b) {
    p.num_joints = 2;
    p.pendulum[0] = a;
    p.pendulum[1] = b;
  };
  switch (kind) {
    case TaskKind::kElbowFlexion:  // 25 .. 125 deg, upper arm hanging slightly forward
      p.posture = PostureDeg(10, 10, 0, 75);
      one(kElbowFlexion, 75, 50);
      break;
    case TaskKind::kShoulderFlexion:  // -10 .. 80 deg, elbow slightly bent
      p.posture = PostureDeg(35, 10, 0, 20);
      one(kShoulderFlexion, 35, 45);
      break;
    case TaskKind::kShoulderRotation:  // 45 ext .. 45 int, elbow at 90 deg
      p.posture = PostureDeg(10, 15, 0, 90);
      one(kShoulderRotation, 0, 45);
      break;
    case TaskKind::kShoulderAbduction:  // 10 .. 90 deg: arm hanging to horizontal, sideways
      p.posture = PostureDeg(10, 50, 0, 10);
      one(kShoulderAbduction, 50, 40);
      break;
    case TaskKind::kArmLift:  // shoulder 0 .. 70 and elbow 15 .. 85 deg together
      p.posture = PostureDeg(35, 10, 0, 50);
      two({kShoulderFlexion, 35 * kDeg, 35 * kDeg}, {kElbowFlexion, 50 * kDeg, 35 * kDeg});
      break;
    case TaskKind::kArmOutwardSwing:  // abduction 10 .. 90 with rotation 30 int .. 50 ext
      p.posture = PostureDeg(10, 50, 0, 90);
      two({kShoulderAbduction, 50 * kDeg, 40 * kDeg}, {kShoulderRotation, -10 * kDeg, -40 * kDeg});
      break;
    case TaskKind::kSliderTrack:  // a 40 cm board 35 cm in front, one lap in 20 s
      p.posture = PostureDeg(45, 20, 30, 60);
      p.center = Eigen::Vector3d(0.35, -0.20, -0.05);
      p.plane = PathPlane::kFrontal;
      p.side = 0.40;
      p.corner_radius = 0.10;
      p.laps = 1.0;
      p.ramp = 1.0;
      p.duration = 21.0;
      break;
    case TaskKind::kTraceCircle:  // 20 cm circle on a table, one trace in 15 s
    case TaskKind::kTraceSquare:  // 20 cm square on a table, one trace in 15 s
      p.posture = PostureDeg(30, 15, 30, 80);
      p.center = Eigen::Vector3d(0.30, -0.15, -0.25);
      p.plane = PathPlane::kHorizontal;
      p.side = 0.20;
      p.corner_radius = 0.10;
      p.laps = 1.0;
      p.ramp = 1.0;
      p.pause = 0.3;
      p.duration = 15.0;
      break;
    case TaskKind::kFastCircle:  // 30 cm circle in the air, 5 laps in 4 s of full speed
      p.posture = PostureDeg(45, 20, 30, 60);
      p.center = Eigen::Vector3d(0.35, -0.20, 0.0);
      p.plane = PathPlane::kFrontal;
      p.side = 0.30;
      p.corner_radius = 0.15;
      p.laps = 5.0;
      p.ramp = 0.5;
      p.duration = 4.5;
      break;
    case TaskKind::kPunch:  // guard near the chin, 33 cm straight forward in 0.2 s
      p.posture = PostureDeg(30, 15, 40, 120);
      p.center = Eigen::Vector3d(0.22, -0.16, -0.05);
      p.direction = Eigen::Vector3d::UnitX();
      p.distance = 0.33;
      p.strike = 0.2;
      p.hold = 0.1;
      p.retract = 0.4;
      p.rest = 0.5;
      p.duration = 6.0;
      break;
  }
  if (IsJointTask(kind)) {
    p.peak_speed = 1.0;
    p.duration = 5.0 * PendulumPeriod(p);  // the paper: five back-and-forth movements
  }
  return p;
}

double PendulumPeriod(const TaskParameters& p) noexcept {
  return 2.0 * kPi * std::abs(p.pendulum[0].amplitude) / p.peak_speed;
}

double ClosedPathLength(const TaskParameters& p) noexcept {
  return 4.0 * (p.side - 2.0 * p.corner_radius) + 2.0 * kPi * p.corner_radius;
}

double ClosedPathSpeed(const TaskParameters& p) noexcept {
  return p.laps * ClosedPathLength(p) / (p.duration - p.ramp);
}

Task::Task(const TaskParameters& parameters, std::shared_ptr<const Model9> model,
           std::string_view label)
    : parameters_(parameters),
      model_(std::move(model)),
      ik_(model_, model_ ? model_->FrameIndex("hand_end") : -1) {
  TaskParameters& p = parameters_;
  if (!(p.duration > 0.0)) throw TaskError(label, "duration must be > 0 s");
  const Vector9& lo = model_->lower_limit();
  const Vector9& hi = model_->upper_limit();
  for (int i = 0; i < 9; ++i) {
    if (p.posture(i) < lo(i) || p.posture(i) > hi(i)) {
      throw TaskError(label, "posture of " + model_->joint_name(i) + " (" +
                                 Fmt(p.posture(i) / kDeg) + " deg) outside the joint range");
    }
  }
  if (IsJointTask(p.kind)) {
    // Exact bounds with a rounding allowance: 0.5 .. 3.5 rad/s is the paper's range.
    if (!(p.peak_speed >= 0.5 - 1e-9 && p.peak_speed <= 3.5 + 1e-9)) {
      throw TaskError(label, "peak speed " + Fmt(p.peak_speed) +
                                 " rad/s outside 0.5 .. 3.5 rad/s (the paper's range)");
    }
    if (p.num_joints < 1 || p.num_joints > 2) throw TaskError(label, "1 or 2 moving joints");
    const double a0 = std::abs(p.pendulum[0].amplitude);
    for (int k = 0; k < p.num_joints; ++k) {
      const PendulumJoint& j = p.pendulum[static_cast<std::size_t>(k)];
      if (j.joint < 0 || j.joint >= 9) throw TaskError(label, "pendulum joint index");
      const double a = std::abs(j.amplitude);
      if (!(a > 0.0)) throw TaskError(label, "pendulum amplitude must be > 0");
      if (std::abs(a - a0) > 1e-12) {
        throw TaskError(label, "compound pendulum joints need equal amplitudes (one frequency)");
      }
      if (j.center - a < lo(j.joint) || j.center + a > hi(j.joint)) {
        throw TaskError(label, model_->joint_name(j.joint) + " swing " +
                                   Fmt((j.center - a) / kDeg) + " .. " +
                                   Fmt((j.center + a) / kDeg) + " deg outside the joint range " +
                                   Fmt(lo(j.joint) / kDeg) + " .. " + Fmt(hi(j.joint) / kDeg));
      }
    }
    return;
  }
  // Hand tasks: geometry, then the IK along the whole task.
  switch (p.kind) {
    case TaskKind::kSliderTrack:
    case TaskKind::kTraceCircle:
    case TaskKind::kFastCircle:
      if (p.kind != TaskKind::kSliderTrack) p.corner_radius = 0.5 * p.side;
      if (!(p.side > 0.0 && p.corner_radius > 0.0 && 2.0 * p.corner_radius <= p.side + 1e-12)) {
        throw TaskError(label, "need side > 0 and 0 < corner radius <= side / 2");
      }
      if (!(p.laps > 0.0 && p.ramp > 0.0 && p.duration >= 2.0 * p.ramp)) {
        throw TaskError(label, "need laps > 0, ramp > 0 and duration >= 2 ramp");
      }
      break;
    case TaskKind::kTraceSquare:
      if (!(p.side > 0.0 && p.laps >= 1.0 && p.pause >= 0.0 &&
            p.duration > (4.0 * std::round(p.laps) + 1.0) * p.pause)) {
        throw TaskError(label, "need side > 0, laps >= 1 and duration > (4 laps + 1) pause");
      }
      p.laps = std::round(p.laps);
      break;
    case TaskKind::kPunch:
      if (!(p.direction.norm() > 0.0 && p.distance > 0.0 && p.strike > 0.0 && p.hold >= 0.0 &&
            p.retract > 0.0 && p.rest >= 0.0)) {
        throw TaskError(label, "need a direction, distance > 0, strike/retract > 0");
      }
      p.direction.normalize();
      break;
    default: break;
  }
  constexpr int kChecks = 600;
  Vector9 q;
  for (int i = 0; i <= kChecks; ++i) {
    const double t = p.duration * i / kChecks;
    double residual = 0.0;
    Eigen::Vector3d target, unused_v, unused_a;
    SampleCartesian(t, target, unused_v, unused_a);
    if (!SolveAt(t, p.posture, q, residual) || residual > 1e-6) {
      throw TaskError(label, "hand target (" + Fmt(target.x()) + ", " + Fmt(target.y()) + ", " +
                                 Fmt(target.z()) + ") m at t = " + Fmt(t) +
                                 " s is not reachable (IK residual " + Fmt(residual) + " m)");
    }
    for (int j = 0; j < 9; ++j) {
      if (q(j) < lo(j) || q(j) > hi(j)) {
        throw TaskError(label, "at t = " + Fmt(t) + " s the IK needs " + model_->joint_name(j) +
                                   " = " + Fmt(q(j) / kDeg) + " deg, outside its range");
      }
    }
  }
  stats_ = TaskStats{};
}

void Task::SampleCartesian(double t, Eigen::Vector3d& p, Eigen::Vector3d& pd,
                           Eigen::Vector3d& pdd) const noexcept {
  const TaskParameters& c = parameters_;
  t = std::clamp(t, 0.0, c.duration);
  p.setZero();
  pd.setZero();
  pdd.setZero();
  if (IsJointTask(c.kind)) return;
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();
  PlaneAxes(c.plane, u, v);
  Eigen::Matrix<double, 3, 2> e;
  e << u, v;
  switch (c.kind) {
    case TaskKind::kSliderTrack:
    case TaskKind::kTraceCircle:
    case TaskKind::kFastCircle: {
      const double vc = ClosedPathSpeed(c);
      const double tr = c.ramp;
      double s = 0.0, sd = 0.0, sdd = 0.0;
      if (t < tr) {
        const double tau = t / tr;
        s = vc * tr * (tau * tau * tau - 0.5 * tau * tau * tau * tau);
        sd = vc * tau * tau * (3.0 - 2.0 * tau);
        sdd = vc / tr * 6.0 * tau * (1.0 - tau);
      } else if (t > c.duration - tr) {
        const double tau = (c.duration - t) / tr;
        s = vc * (c.duration - tr) - vc * tr * (tau * tau * tau - 0.5 * tau * tau * tau * tau);
        sd = vc * tau * tau * (3.0 - 2.0 * tau);
        sdd = -vc / tr * 6.0 * tau * (1.0 - tau);
      } else {
        s = vc * (t - 0.5 * tr);
        sd = vc;
      }
      Eigen::Vector2d x, x1, x2;
      RoundedSquare(0.5 * c.side, c.corner_radius, s, x, x1, x2);
      p = c.center + e * x;
      pd = e * (x1 * sd);
      pdd = e * (x2 * (sd * sd) + x1 * sdd);
      return;
    }
    case TaskKind::kTraceSquare: {
      const double h = 0.5 * c.side;
      const int sides = 4 * static_cast<int>(c.laps);
      const double side_time = (c.duration - (sides + 1) * c.pause) / sides;
      const double slot = c.pause + side_time;
      int k = static_cast<int>(t / slot);
      double local = t - k * slot - c.pause;  // time into side k's motion
      if (k >= sides) {
        k = sides - 1;
        local = side_time;
      }
      const Eigen::Rotation2Dd rotation(0.5 * kPi * (k % 4));
      const Eigen::Vector2d from = rotation * Eigen::Vector2d(-h, -h);
      const Eigen::Vector2d to = rotation * Eigen::Vector2d(h, -h);
      double s = 0.0, sd = 0.0, sdd = 0.0;
      if (local > 0.0) MinimumJerk(local / side_time, s, sd, sdd);
      if (local <= 0.0 || local >= side_time) sd = sdd = 0.0;
      const Eigen::Vector2d d = to - from;
      p = c.center + e * (from + s * d);
      pd = e * (d * (sd / side_time));
      pdd = e * (d * (sdd / (side_time * side_time)));
      return;
    }
    case TaskKind::kPunch: {
      const double period = c.rest + c.strike + c.hold + c.retract;
      double local = std::fmod(t, period);
      double s = 0.0, sd = 0.0, sdd = 0.0;
      if (local < c.rest) {
        s = 0.0;
      } else if ((local -= c.rest) < c.strike) {
        MinimumJerk(local / c.strike, s, sd, sdd);
        sd /= c.strike;
        sdd /= c.strike * c.strike;
      } else if ((local -= c.strike) < c.hold) {
        s = 1.0;
      } else {
        local -= c.hold;
        MinimumJerk(local / c.retract, s, sd, sdd);
        s = 1.0 - s;
        sd = -sd / c.retract;
        sdd = -sdd / (c.retract * c.retract);
      }
      p = c.center + c.direction * (c.distance * s);
      pd = c.direction * (c.distance * sd);
      pdd = c.direction * (c.distance * sdd);
      return;
    }
    default: return;
  }
}

bool Task::SolveAt(double t, const Vector9& seed, Vector9& q, double& residual) noexcept {
  Eigen::Vector3d p, pd, pdd;
  SampleCartesian(t, p, pd, pdd);
  const IkResult r = ik_.Solve(p, parameters_.posture, seed, q);
  residual = r.residual;
  return r.converged;
}

void Task::Sample(double t, TaskSample& out) noexcept {
  const TaskParameters& c = parameters_;
  ++stats_.samples;
  t = std::clamp(t, 0.0, c.duration);
  out.hand_weight = 1.0;
  if (IsJointTask(c.kind)) {
    out.has_target = false;
    out.p.setZero();
    out.pd.setZero();
    out.pdd.setZero();
    out.ik_residual = 0.0;
    out.q = c.posture;
    out.qd.setZero();
    out.qdd.setZero();
    const double w = c.peak_speed / std::abs(c.pendulum[0].amplitude);
    const double cw = std::cos(w * t);
    const double sw = std::sin(w * t);
    for (int k = 0; k < c.num_joints; ++k) {
      const PendulumJoint& j = c.pendulum[static_cast<std::size_t>(k)];
      out.q(j.joint) = j.center - j.amplitude * cw;
      out.qd(j.joint) = j.amplitude * w * sw;
      out.qdd(j.joint) = j.amplitude * w * w * cw;
    }
    return;
  }
  out.has_target = true;
  SampleCartesian(t, out.p, out.pd, out.pdd);
  constexpr double h = kDifferenceStep;
  Vector9 q_minus, q_plus;
  double r0 = 0.0, r_minus = 0.0, r_plus = 0.0;
  bool ok = SolveAt(t, c.posture, out.q, r0);
  ok = SolveAt(t - h, out.q, q_minus, r_minus) && ok;
  ok = SolveAt(t + h, out.q, q_plus, r_plus) && ok;
  if (!ok) ++stats_.ik_failures;
  out.ik_residual = std::max({r0, r_minus, r_plus});
  out.qd = (q_plus - q_minus) / (2.0 * h);
  out.qdd = (q_plus - 2.0 * out.q + q_minus) / (h * h);
}

}  // namespace exo::sim::human
