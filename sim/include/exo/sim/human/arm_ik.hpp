#pragma once
/// @file
/// Position inverse kinematics of the human arm (9 joints) for a hand point: damped least
/// squares in a joint-weighted metric, with the redundancy resolved by a posture term projected
/// into the task's null space. The fixed point reached is the weighted-posture-closest solution
/// (the KKT point of min (q - q_p)^T W (q - q_p) subject to FK(q) = target), so it is a smooth
/// function of the target and does not depend on the starting guess near it.
///
/// Iteration (all fixed-size Eigen, no allocation):
///   e = target - p(q);  A = J W^-1 J^T  (3 x 3, J = position rows of the frame Jacobian)
///   dq = W^-1 J^T (A + lambda^2 I)^-1 e + (I - W^-1 J^T A^-1 J) (q_p - q),
///   clipped to max_step per joint, q += dq.

#include <Eigen/Core>
#include <memory>

#include "exo/model/model.hpp"

namespace exo::sim::human {

using Model9 = exo::model::Model<9>;  ///< the human arm model
using Vector9 = Model9::JointVector;  ///< joint vector, chain order [rad] etc.

/// IK settings (constant).
struct IkSettings {
  /// Joint weights W (larger = the joint moves less): the shoulder girdle and the wrist are
  /// held near the posture, the glenohumeral joint and the elbow do the work.
  Vector9 weights = (Vector9() << 20, 20, 1, 1, 1, 1, 5, 20, 20).finished();
  double damping = 0.003;           ///< lambda [m]
  int max_iterations = 100;         ///< per solve
  double tolerance = 1e-10;         ///< position residual at convergence [m]
  double posture_tolerance = 1e-9;  ///< null-space posture step at convergence [rad]
  double max_step = 0.3;            ///< largest joint change per iteration [rad]
};

/// Result of one solve.
struct IkResult {
  bool converged = false;  ///< residual and null-space step below tolerance
  int iterations = 0;
  double residual = 0.0;  ///< |target - p(q)| [m]
};

/// IK for one frame of one arm model. Holds the model's workspace (not thread-safe).
class ArmIk {
 public:
  /// @param[in] frame  index of the hand frame in `model` (Model::FrameIndex("hand_end"))
  ArmIk(std::shared_ptr<const Model9> model, int frame, const IkSettings& settings = {});

  /// Solves FK(q) = target, starting from `seed`, with posture `posture`.
  /// @param[in,out] q  in: ignored; out: the solution (best iterate when not converged)
  IkResult Solve(const Eigen::Vector3d& target, const Vector9& posture, const Vector9& seed,
                 Vector9& q) noexcept;

  /// Hand position [m] and its 3 x 9 position Jacobian (world axes) at q.
  void HandKinematics(const Vector9& q, Eigen::Vector3d& p,
                      Eigen::Matrix<double, 3, 9>& jacobian) noexcept;

  [[nodiscard]] int frame() const noexcept { return frame_; }
  [[nodiscard]] const IkSettings& settings() const noexcept { return settings_; }

 private:
  std::shared_ptr<const Model9> model_;
  int frame_;
  IkSettings settings_;
  exo::model::Data<9> data_;
  Eigen::Matrix<double, 6, 9> jacobian6_;
};

}  // namespace exo::sim::human
