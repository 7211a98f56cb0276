#include "tasc/geometry/pose.hpp"

#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"

namespace tasc {

Pose make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

Pose make_pose(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  return make_pose(q.normalized().toRotationMatrix(), p);
}

bool is_rigid(const Eigen::Matrix4d& M, double tol) {
  if (!M.allFinite()) return false;
  const Eigen::RowVector4d last(0, 0, 0, 1);
  if ((M.row(3) - last).cwiseAbs().maxCoeff() > tol) return false;
  return is_rotation(M.topLeftCorner<3, 3>(), tol);
}

Pose pose_from_matrix(const Eigen::Matrix4d& M, const std::string& source, const std::string& field,
                      double tol) {
  if (!M.allFinite()) throw InputError(source, field, "pose has a non-finite entry");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tol) {
    throw InputError(source, field, "pose's last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!is_rotation(R, tol)) {
    throw InputError(
        source, field,
        "pose's rotation is not orthonormal with determinant +1 (non-rigid transform)");
  }
  // Re-orthonormalise so that downstream products stay in SO(3) to machine precision.
  return make_pose(project_to_so3(R), M.topRightCorner<3, 1>());
}

Pose parse_pose_argument(const std::string& text, const std::string& argument) {
  const std::vector<double> v = parse_double_list(text, argument, 7);
  const Eigen::Vector4d wxyz(v[3], v[4], v[5], v[6]);
  if (!(wxyz.norm() > 1e-9))
    throw UsageError(argument, "quaternion qw,qx,qy,qz has (near) zero norm; expected a rotation");
  return make_pose(quaternion_from_wxyz(wxyz), Eigen::Vector3d(v[0], v[1], v[2]));
}

std::string format_pose_argument(const Pose& pose) {
  const Eigen::Vector4d q = quaternion_to_wxyz(Eigen::Quaterniond(pose.linear()));
  std::string s;
  for (int i = 0; i < 3; ++i) s += format_double(pose.translation()(i)) + ",";
  for (int i = 0; i < 4; ++i) s += format_double(q(i)) + (i < 3 ? "," : "");
  return s;
}

Vector6d pose_error(const Pose& target, const Pose& current) {
  Vector6d e;
  e.head<3>() = target.translation() - current.translation();
  e.tail<3>() = so3_log(target.linear() * current.linear().transpose());
  return e;
}

}  // namespace tasc
