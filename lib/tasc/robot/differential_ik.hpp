#pragma once
// Differential inverse kinematics of the FR3: one damped-least-squares step from a commanded TCP
// twist to joint velocities that respect the joint speed and position limits, and a detector of
// "deadlock" (commanded motion that the arm does not follow, because of limits or a singularity;
// the TASC paper counts a deadlocked trial as failed).
//
// Twists are in the base (world) frame, [v; w]: v is the TCP point's linear velocity (m/s), w the
// angular velocity (rad/s). Joint velocities in rad/s, q in rad.
#include <string>

#include "tasc/geometry/pose.hpp"
#include "tasc/robot/fr3_model.hpp"

namespace tasc {

struct DifferentialIkOptions {
  // Adaptive damping (Nakamura & Hanafusa): lambda^2 = damping_max^2 (1 - w/w0)^2 when the
  // manipulability w = sqrt(det(J J^T)) is below w0 = manipulability_threshold, else 0; plus
  // damping_min^2 always. The FR3 at home has w ~ 0.08; w0 = 0.01 leaves ordinary poses undamped
  // (exact tracking) and damps only close to a singularity, where undamped qdot would explode.
  double manipulability_threshold = 0.01;
  double damping_max = 0.05;  // same mixed units as J (m or rad per rad)
  double damping_min = 0.0;
  // Secondary task in the null space of J: qdot_0 = posture_gain_per_s * (q_rest - q). Keeps the
  // redundant elbow near a comfortable posture without disturbing the TCP.
  double posture_gain_per_s = 0.5;
  Vector7d q_rest_rad = make_fr3_model().q_home_rad;
  // Limits. When a joint's bound would shrink the whole qdot below min_direction_scale of its
  // length, that joint is locked at its bound and the task is re-solved with the other joints
  // (at most 7 times); otherwise the whole qdot is scaled, keeping its direction. A final
  // element-wise clamp guarantees the bounds. position_margin_rad keeps q + qdot dt strictly
  // inside [q_min, q_max] despite rounding.
  double min_direction_scale = 0.2;
  double position_margin_rad = 1e-9;
  // Tracking metrics weigh rotation as rotation_scale_m * w (m/s) against v.
  double rotation_scale_m = 0.1;

  // Throws InputError("DifferentialIkOptions", field, ...) when a value is out of range.
  void validate() const;
};

struct DifferentialIkStep {
  Vector7d qdot_rad_s = Vector7d::Zero();      // command for this step
  Vector6d twist_achieved = Vector6d::Zero();  // J(q) qdot, base frame
  // <achieved, commanded> / |commanded|^2 in the weighted norm: 1 when the command is followed,
  // < 1 when limits or damping cut it, 1 for a (near-)zero command.
  double tracking_ratio = 1.0;
  // |achieved - commanded| / |commanded| (weighted); 0 for a (near-)zero command.
  double tracking_error = 0.0;
  double manipulability = 0.0;  // of J(q)
  double damping = 0.0;         // lambda used in the final solve
  double scale = 1.0;           // uniform scale applied to qdot (1 = none)
  int locked_joints = 0;        // joints held at a bound and removed from the solve
  bool limited = false;         // any speed or position bound changed the solution
};

// One step: qdot for the commanded twist at q, valid for the period dt_s (> 0): after it,
// q + qdot dt_s stays inside [q_min, q_max] and qdot inside speed_bounds(model.limits, q).
// q should be inside the limits; if it is not, joints outside are only allowed to move back
// (at their speed limit). Writes FK and the Jacobian at q into data.
DifferentialIkStep differential_ik_step(const Fr3Model& model, const Vector7d& q,
                                        const Vector6d& twist_commanded, double dt_s,
                                        const DifferentialIkOptions& options, Fr3Data& data);

struct DeadlockOptions {
  // Weighted twist norm (m/s) below which nothing is commanded (the stall timer restarts).
  double min_commanded_speed = 0.005;
  // A period counts as stalled when the tracking ratio is below this.
  double tracking_ratio_threshold = 0.5;
  // Deadlock after this long stalled without interruption.
  double duration_s = 0.5;
  double rotation_scale_m = 0.1;  // weight of w against v, as in DifferentialIkOptions

  void validate() const;  // InputError("DeadlockOptions", field, ...)
};

// Reports deadlock once commanded motion has not been followed for options.duration_s.
// Latched: stays deadlocked until reset().
class DeadlockDetector {
 public:
  explicit DeadlockDetector(const DeadlockOptions& options = {});
  // One control period of length dt_s. Returns deadlocked().
  bool update(const Vector6d& twist_commanded, const Vector6d& twist_achieved, double dt_s);
  bool deadlocked() const { return deadlocked_; }
  double stalled_for_s() const { return stalled_s_; }
  void reset();
  const DeadlockOptions& options() const { return options_; }

 private:
  DeadlockOptions options_;
  double stalled_s_ = 0.0;
  bool deadlocked_ = false;
};

// Weighted twist norm sqrt(|v|^2 + (rotation_scale_m |w|)^2) and the tracking ratio
// <a, c> / <c, c> in that norm (1 when |c| is 0).
double weighted_twist_norm(const Vector6d& twist, double rotation_scale_m);
double tracking_ratio(const Vector6d& achieved, const Vector6d& commanded, double rotation_scale_m);

}  // namespace tasc
