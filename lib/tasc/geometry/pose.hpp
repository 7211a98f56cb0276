#pragma once
// Rigid transforms. Naming: `a_from_b` maps points in frame b to frame a, so
// a_from_c = a_from_b * b_from_c; points are suffixed with their frame (p_world).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace tasc {

using Pose = Eigen::Isometry3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

Pose make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p);
Pose make_pose(const Eigen::Quaterniond& q, const Eigen::Vector3d& p);

// True when the 4x4 matrix is a rigid transform: rotation block in SO(3) within tol, last row
// exactly (0 0 0 1) within tol, all entries finite.
bool is_rigid(const Eigen::Matrix4d& M, double tol = 1e-6);
// Validating conversion; throws InputError(source, field, ...) saying which property failed.
Pose pose_from_matrix(const Eigen::Matrix4d& M, const std::string& source, const std::string& field,
                      double tol = 1e-6);

// A pose given on the command line as "x,y,z,qw,qx,qy,qz" (metres; quaternion w first, normalised
// here). UsageError(argument, ...) for a wrong count, a non-number or a (near) zero quaternion.
Pose parse_pose_argument(const std::string& text, const std::string& argument);
// The same pose as text, for outputs and messages (shortest round-trip numbers, w >= 0).
std::string format_pose_argument(const Pose& pose);

// Error twist that takes `current` to `target`, both expressed in the same (world) frame:
// [p_target - p_current; log(R_target R_current^T)] (rotation error in the world frame).
Vector6d pose_error(const Pose& target, const Pose& current);

}  // namespace tasc
