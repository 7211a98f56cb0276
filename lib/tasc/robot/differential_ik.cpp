#include "tasc/robot/differential_ik.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <utility>

#include "tasc/core/error.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

namespace tasc {

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

void require_positive(double v, const char* source, const char* field, bool allow_zero = false) {
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0)) {
    throw InputError(source, field,
                     allow_zero ? "expected a finite number >= 0" : "expected a finite number > 0");
  }
}

Vector6d weigh(const Vector6d& t, double rotation_scale_m) {
  Vector6d w = t;
  w.tail<3>() *= rotation_scale_m;
  return w;
}

}  // namespace

void DifferentialIkOptions::validate() const {
  const char* s = "DifferentialIkOptions";
  require_positive(manipulability_threshold, s, "manipulability_threshold", true);
  require_positive(damping_max, s, "damping_max", true);
  require_positive(damping_min, s, "damping_min", true);
  require_positive(posture_gain_per_s, s, "posture_gain_per_s", true);
  require_positive(position_margin_rad, s, "position_margin_rad", true);
  require_positive(rotation_scale_m, s, "rotation_scale_m");
  if (!(min_direction_scale >= 0.0 && min_direction_scale <= 1.0)) {
    throw InputError(s, "min_direction_scale", "expected a number in [0, 1]");
  }
  if (!q_rest_rad.allFinite()) throw InputError(s, "q_rest_rad", "expected finite joint angles");
}

void DeadlockOptions::validate() const {
  const char* s = "DeadlockOptions";
  require_positive(min_commanded_speed, s, "min_commanded_speed", true);
  require_positive(tracking_ratio_threshold, s, "tracking_ratio_threshold", true);
  require_positive(duration_s, s, "duration_s");
  require_positive(rotation_scale_m, s, "rotation_scale_m");
}

double weighted_twist_norm(const Vector6d& twist, double rotation_scale_m) {
  return weigh(twist, rotation_scale_m).norm();
}

double tracking_ratio(const Vector6d& achieved, const Vector6d& commanded,
                      double rotation_scale_m) {
  const Vector6d c = weigh(commanded, rotation_scale_m);
  const double cc = c.squaredNorm();
  if (cc < 1e-24) return 1.0;
  return weigh(achieved, rotation_scale_m).dot(c) / cc;
}

namespace {

// The joint-velocity box of one step: the speed limits intersected with "q + qdot dt stays inside
// the position range (less the margin)".
struct VelocityBox {
  Vector7d lo, hi;
};

VelocityBox velocity_box(const JointLimits& lim, const Vector7d& q, double dt_s,
                         double position_margin_rad) {
  const SpeedBounds speed = speed_bounds(lim, q);
  VelocityBox b;
  for (int i = 0; i < kFr3Joints; ++i) {
    const double room_up = lim.q_max_rad(i) - position_margin_rad - q(i);
    const double room_down = lim.q_min_rad(i) + position_margin_rad - q(i);
    // Inside the range the position bound never excludes 0; outside it demands motion back in.
    const double pos_hi =
        (q(i) <= lim.q_max_rad(i)) ? std::max(0.0, room_up) / dt_s : room_up / dt_s;
    const double pos_lo =
        (q(i) >= lim.q_min_rad(i)) ? std::min(0.0, room_down) / dt_s : room_down / dt_s;
    b.lo(i) = std::max(speed.lower_rad_s(i), pos_lo);
    b.hi(i) = std::min(speed.upper_rad_s(i), pos_hi);
    // Outside the range: move back at the speed limit rather than exceed it.
    if (b.lo(i) > b.hi(i)) {
      if (q(i) > lim.q_max_rad(i))
        b.hi(i) = b.lo(i) = speed.lower_rad_s(i) < 0.0 ? speed.lower_rad_s(i) : 0.0;
      else
        b.hi(i) = b.lo(i) = speed.upper_rad_s(i) > 0.0 ? speed.upper_rad_s(i) : 0.0;
    }
  }
  return b;
}

using JointMask = Eigen::Matrix<bool, 7, 1>;

// One damped least-squares solve with the locked joints' columns removed: the task velocity for
// `v` plus the posture term `z_full` projected into the null space. Sets the step's damping and,
// on the first pass, its manipulability.
Vector7d damped_solve(const Jacobian6x7& J, const JointMask& locked, const Vector6d& v,
                      const Vector7d& z_full, const DifferentialIkOptions& options, bool first_pass,
                      DifferentialIkStep& step) {
  Jacobian6x7 Jw = J;
  Vector7d z = z_full;
  for (int i = 0; i < kFr3Joints; ++i) {
    if (locked(i)) {
      Jw.col(i).setZero();
      z(i) = 0.0;
    }
  }
  // One Cholesky of Jw Jw^T gives both the manipulability (product of the factor's diagonal)
  // and, when no damping is needed, the solver; damping needs a second factorisation.
  const Matrix6d JJt = Jw * Jw.transpose();
  Eigen::LLT<Matrix6d> llt(JJt);
  const double w = llt.info() == Eigen::Success ? llt.matrixLLT().diagonal().prod() : 0.0;
  if (first_pass) step.manipulability = w;
  const double w0 = options.manipulability_threshold;
  double lambda2 = options.damping_min * options.damping_min;
  if (w < w0) {
    const double f = 1.0 - w / w0;
    lambda2 += options.damping_max * options.damping_max * f * f;
  }
  step.damping = std::sqrt(lambda2);
  if (lambda2 > 0.0) {
    Matrix6d A = JJt;
    A.diagonal().array() += lambda2;
    llt.compute(A);
  }
  // Damped pseudo-inverse J# = Jw^T A^-1; posture term projected with (I - J# Jw).
  const Vector7d qdot_task = Jw.transpose() * llt.solve(v);
  const Vector7d qdot_null = z - Jw.transpose() * llt.solve(Jw * z);
  return qdot_task + qdot_null;
}

// The largest uniform scale s in (0, 1] keeping every free joint of qdot inside the box, and the
// joint that sets it (-1 when qdot fits as it is).
std::pair<double, int> largest_feasible_scale(const Vector7d& qdot, const VelocityBox& box,
                                              const JointMask& locked) {
  double s = 1.0;
  int critical = -1;
  for (int i = 0; i < kFr3Joints; ++i) {
    if (locked(i)) continue;
    double si = 1.0;
    if (qdot(i) > box.hi(i))
      si = box.hi(i) / qdot(i);
    else if (qdot(i) < box.lo(i))
      si = box.lo(i) / qdot(i);
    if (si < s) {
      s = si;
      critical = i;
    }
  }
  return {s, critical};
}

// What the step achieved, measured against what was commanded.
void measure_tracking(const Jacobian6x7& J, const Vector6d& twist_commanded,
                      double rotation_scale_m, DifferentialIkStep& step) {
  step.twist_achieved = J * step.qdot_rad_s;
  step.tracking_ratio = tracking_ratio(step.twist_achieved, twist_commanded, rotation_scale_m);
  const double cn = weighted_twist_norm(twist_commanded, rotation_scale_m);
  step.tracking_error =
      cn < 1e-12
          ? 0.0
          : weighted_twist_norm(step.twist_achieved - twist_commanded, rotation_scale_m) / cn;
}

}  // namespace

// Passes: solve with the free joints; if one joint alone would nearly stop the arm (scale below
// min_direction_scale), hold it at its bound and solve again with the others; otherwise scale the
// direction into the box. At most one pass per joint, then the box is enforced joint by joint.
DifferentialIkStep differential_ik_step(const Fr3Model& model, const Vector7d& q,
                                        const Vector6d& twist_commanded, double dt_s,
                                        const DifferentialIkOptions& options, Fr3Data& data) {
  const Jacobian6x7& J = compute_tcp_jacobian(model, q, data);
  DifferentialIkStep step;
  const VelocityBox box = velocity_box(model.limits, q, dt_s, options.position_margin_rad);

  const Vector7d z_full = options.posture_gain_per_s * (options.q_rest_rad - q);
  JointMask locked = JointMask::Constant(false);
  Vector7d qdot_locked = Vector7d::Zero();
  Vector6d v_remaining = twist_commanded;
  Vector7d qdot = Vector7d::Zero();
  bool done = false;
  for (int pass = 0; pass <= kFr3Joints && !done; ++pass) {
    qdot = damped_solve(J, locked, v_remaining, z_full, options, pass == 0, step);
    for (int i = 0; i < kFr3Joints; ++i)
      if (locked(i)) qdot(i) = qdot_locked(i);
    if (!qdot.allFinite()) {  // degenerate solve (all joints locked, exact singularity)
      qdot.setZero();         // stand still
      break;
    }
    const auto [s, critical] = largest_feasible_scale(qdot, box, locked);
    if (critical < 0) {
      done = true;
    } else if (s >= options.min_direction_scale || pass == kFr3Joints) {
      qdot *= s;  // direction kept; locked joints (within bounds, bounds contain 0) stay valid
      step.scale = s;
      step.limited = true;
      done = true;
    } else {
      qdot_locked(critical) = std::clamp(qdot(critical), box.lo(critical), box.hi(critical));
      v_remaining -= J.col(critical) * qdot_locked(critical);
      locked(critical) = true;
      ++step.locked_joints;
      step.limited = true;
    }
  }
  // Guarantee (also after the degenerate cases above).
  for (int i = 0; i < kFr3Joints; ++i) {
    const double c = std::clamp(qdot(i), box.lo(i), box.hi(i));
    if (c != qdot(i)) step.limited = true;
    qdot(i) = c;
  }
  step.qdot_rad_s = qdot;
  measure_tracking(J, twist_commanded, options.rotation_scale_m, step);
  return step;
}

DeadlockDetector::DeadlockDetector(const DeadlockOptions& options) : options_(options) {
  options_.validate();
}

bool DeadlockDetector::update(const Vector6d& twist_commanded, const Vector6d& twist_achieved,
                              double dt_s) {
  const double commanded = weighted_twist_norm(twist_commanded, options_.rotation_scale_m);
  const bool stalled = commanded >= options_.min_commanded_speed &&
                       tracking_ratio(twist_achieved, twist_commanded, options_.rotation_scale_m) <
                           options_.tracking_ratio_threshold;
  stalled_s_ = stalled ? stalled_s_ + dt_s : 0.0;
  // Tolerance so that e.g. 500 periods of 1 ms count as 0.5 s despite rounding.
  if (stalled_s_ >= options_.duration_s - 1e-9) deadlocked_ = true;
  return deadlocked_;
}

void DeadlockDetector::reset() {
  stalled_s_ = 0.0;
  deadlocked_ = false;
}

}  // namespace tasc
