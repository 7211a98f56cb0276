#pragma once
// Forward kinematics, geometric Jacobian and manipulability of the FR3 (see fr3_model.hpp for the
// frames). Free functions on (model, q, data); they never allocate. q is in rad and need not be
// inside the limits (kinematics is defined everywhere); q must be finite (asserted in debug).
#include "tasc/robot/fr3_model.hpp"

namespace tasc {

// Fills data.base_from_frame (joints 1..7, flange, hand, TCP, all in the base frame) and returns
// base_from_tcp.
const Pose& forward_kinematics(const Fr3Model& model, const Vector7d& q, Fr3Data& data);

// Forward kinematics plus the analytic geometric Jacobian at the TCP, in the base frame:
// [v_tcp; w] = J qdot, with v the TCP point's linear velocity (m/s) and w the angular velocity
// (rad/s). Column i is [z_i x (p_tcp - o_i); z_i] for joint axis z_i through o_i.
// Fills data (frames and data.tcp_jacobian) and returns the Jacobian.
const Jacobian6x7& compute_tcp_jacobian(const Fr3Model& model, const Vector7d& q, Fr3Data& data);

// Yoshikawa's manipulability sqrt(det(J J^T)) of a 6x7 Jacobian; 0 at a singularity
// (units mixed: m^3 rad^3 / s^6 per unit joint speed, used only as a distance-to-singularity).
double manipulability(const Jacobian6x7& J);

// Convenience: compute_tcp_jacobian then manipulability.
double manipulability(const Fr3Model& model, const Vector7d& q, Fr3Data& data);

}  // namespace tasc
