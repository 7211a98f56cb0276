#pragma once
// SO(3) helpers. Rotation vectors are axis * angle (rad), angle in [0, pi]. Quaternions are
// Eigen's (storage x,y,z,w); text I/O uses w,x,y,z order, say so where it matters.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tasc {

Eigen::Matrix3d hat(const Eigen::Vector3d& w);  // skew-symmetric: hat(a) * b = a x b
Eigen::Vector3d vee(const Eigen::Matrix3d& W);  // inverse of hat (uses the antisymmetric part)

// Exponential map (Rodrigues), exact to machine precision also for tiny angles.
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& rotation_vector);
// Logarithm, robust near 0 and near pi (where the axis comes from the symmetric part).
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

// Geodesic angle between two rotations, in [0, pi] rad: |log(R_a^T R_b)|.
double geodesic_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);
double geodesic_angle(const Eigen::Quaterniond& q_a, const Eigen::Quaterniond& q_b);

// Interpolation along the geodesic: t = 0 gives a, t = 1 gives b (shortest way).
Eigen::Matrix3d slerp(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b, double t);
Eigen::Quaterniond slerp(const Eigen::Quaterniond& q_a, const Eigen::Quaterniond& q_b, double t);

// True when R^T R = I and det R = +1 within tol (max abs entry error).
bool is_rotation(const Eigen::Matrix3d& R, double tol = 1e-6);
// Nearest rotation in the Frobenius norm (SVD with the determinant correction).
Eigen::Matrix3d project_to_so3(const Eigen::Matrix3d& M);

// w,x,y,z text order <-> Eigen quaternion, normalised; sign chosen with w >= 0 on output.
Eigen::Quaterniond quaternion_from_wxyz(const Eigen::Vector4d& wxyz);
Eigen::Vector4d quaternion_to_wxyz(const Eigen::Quaterniond& q);

}  // namespace tasc
