// End-to-end tests of `tasc fk`, `tasc ik` and `tasc kinematics-demo`: outputs parsed and compared
// with the robot library (a separate code path from the CLI's JSON formatting) and with fr3.md.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "support/test_support.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

using tasc::Vector7d;
using tasc::test::run_tasc;

namespace {

std::string join(const Vector7d& q) {
  std::string s;
  for (int i = 0; i < 7; ++i) s += (i ? "," : "") + tasc::format_double(q(i));
  return s;
}

Eigen::Vector3d vec3(const tasc::Json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

}  // namespace

TEST(CliRobot, FkMatchesLibrary) {
  tasc::Rng rng(3);
  for (tasc::LimitSet set : {tasc::LimitSet::kHardware, tasc::LimitSet::kConservative}) {
    const tasc::Fr3Model model = tasc::make_fr3_model(set);
    for (int k = 0; k < 4; ++k) {
      Vector7d q = model.q_home_rad;
      if (k > 0)
        for (int i = 0; i < 7; ++i)
          q(i) = rng.uniform(model.limits.q_min_rad(i), model.limits.q_max_rad(i));
      if (k == 3) q(3) = -0.2;  // in the hardware range only
      const auto r = run_tasc({"fk", "--q=" + join(q), "--limits", tasc::limit_set_name(set)});
      ASSERT_EQ(r.exit_code, 0) << r.err;
      const tasc::Json j = tasc::parse_json(r.out, "stdout");
      tasc::Fr3Data data;
      const tasc::Pose& T = tasc::forward_kinematics(model, q, data);
      EXPECT_LT((vec3(j.at("position_m")) - T.translation()).norm(), 1e-12);
      Eigen::Matrix3d R;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) R(a, b) = j.at("rotation").at(a).at(b).get<double>();
      EXPECT_LT((R - T.linear()).cwiseAbs().maxCoeff(), 1e-12);
      const auto& qj = j.at("quaternion_wxyz");
      const Eigen::Quaterniond quat(qj.at(0).get<double>(), qj.at(1).get<double>(),
                                    qj.at(2).get<double>(), qj.at(3).get<double>());
      EXPECT_NEAR(quat.norm(), 1.0, 1e-12);
      EXPECT_LT((quat.toRotationMatrix() - T.linear()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_EQ(j.at("within_limits").get<bool>(), tasc::within_limits(model, q));
      EXPECT_EQ(j.at("limit_set").get<std::string>(), tasc::limit_set_name(set));
    }
  }
  // fr3.md's check value through the CLI, default limit set recorded.
  const auto r = run_tasc(
      {"fk", "--q",
       "0,-0.7853981633974483,0,-2.356194490192345,0,1.5707963267948966,0.7853981633974483"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tasc::Json j = tasc::parse_json(r.out, "stdout");
  EXPECT_LT((vec3(j.at("position_m")) - Eigen::Vector3d(0.30689, 0.0, 0.48688)).norm(), 1e-5);
  EXPECT_EQ(j.at("limit_set").get<std::string>(), "conservative");
  EXPECT_TRUE(j.at("within_limits").get<bool>());
}

TEST(CliRobot, FkBadQIsUsageErrorNamingTheFlag) {
  for (const std::string& bad :
       {std::string("1,2"), std::string("a,b,c,d,e,f,g"), std::string("0,0,0,-1,0,1,nan")}) {
    const auto r = run_tasc({"fk", "--q", bad});
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_EQ(r.out, "") << bad;
    EXPECT_EQ(tasc::test::count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("--q"), std::string::npos) << r.err;
  }
  const auto r = run_tasc({"fk", "--q", "0,0,0,-1,0,1,0", "--limits", "loose"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--limits"), std::string::npos) << r.err;
}

TEST(CliRobot, IkUnreachableIsExitZeroWithReachableFalse) {
  const auto r =
      run_tasc({"ik", "--position", "2.3,0,0.5", "--quaternion", "0,1,0,0", "--max-seeds", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tasc::Json j = tasc::parse_json(r.out, "stdout");
  EXPECT_FALSE(j.at("reachable").get<bool>());
  ASSERT_EQ(j.at("q").size(), 7u);
  EXPECT_GT(j.at("position_error_m").get<double>(), 1.0);
  EXPECT_EQ(j.at("seeds_tried").get<int>(), 4);
  EXPECT_EQ(j.at("limit_set").get<std::string>(), "conservative");
}

TEST(CliRobot, IkSolutionReproducesTargetThroughLibraryFk) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kHardware);
  Vector7d q_true;
  q_true << 0.4, -0.3, 0.2, -1.9, 0.3, 1.8, -0.5;
  tasc::Fr3Data data;
  const tasc::Pose T = tasc::forward_kinematics(model, q_true, data);
  const Eigen::Vector4d wxyz = tasc::quaternion_to_wxyz(Eigen::Quaterniond(T.linear()));
  const Eigen::Vector3d p = T.translation();
  const auto r = run_tasc({"ik", "--limits", "hardware", "--position",
                           tasc::format_double(p.x()) + "," + tasc::format_double(p.y()) + "," +
                               tasc::format_double(p.z()),
                           "--quaternion",
                           tasc::format_double(wxyz(0)) + "," + tasc::format_double(wxyz(1)) + "," +
                               tasc::format_double(wxyz(2)) + "," + tasc::format_double(wxyz(3))});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tasc::Json j = tasc::parse_json(r.out, "stdout");
  ASSERT_TRUE(j.at("reachable").get<bool>());
  Vector7d q;
  for (int i = 0; i < 7; ++i) q(i) = j.at("q").at(i).get<double>();
  EXPECT_TRUE(tasc::within_limits(model, q));
  const tasc::Pose& S = tasc::forward_kinematics(model, q, data);
  EXPECT_LT((S.translation() - p).norm(), 1e-5);
  EXPECT_LT(tasc::geodesic_angle(S.linear(), T.linear()), 1e-4);
}

TEST(CliRobot, IkBadQuaternionIsUsageError) {
  auto r = run_tasc({"ik", "--position", "0.3,0,0.5", "--quaternion", "0,0,0,0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--quaternion"), std::string::npos) << r.err;
  r = run_tasc({"ik", "--position", "0.3,0,0.5", "--quaternion", "1,0,0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, "");
}

TEST(CliRobot, KinematicsDemoWritesTraceWithinLimits) {
  for (const std::string set : {"conservative", "hardware"}) {
    tasc::test::TempDir tmp;
    const auto dir = tmp / "demo";
    const auto r = run_tasc({"kinematics-demo", "--out", dir.string(), "--limits", set});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, "");  // data goes to files, logs to stderr
    const tasc::CsvTable csv = tasc::read_csv_file(dir / "trajectory.csv");
    // 4 sides of 0.15 m at 0.05 m/s + 1 s settling, at 20 Hz, plus the initial row.
    EXPECT_EQ(csv.rows.size(), 261u);
    // Limits typed from fr3.md, not read from the library.
    const double cons_min[7] = {-2.3476, -1.5454, -2.4937, -2.7714, -2.5100, 0.7773, -2.7045};
    const double cons_max[7] = {2.3476, 1.5454, 2.4937, -0.4226, 2.5100, 4.2841, 2.7045};
    const double hw_min[7] = {-2.9007, -1.8361, -2.9007, -3.0770, -2.8763, 0.4398, -3.0508};
    const double hw_max[7] = {2.9007, 1.8361, 2.9007, -0.1169, 2.8763, 4.6216, 3.0508};
    const double* qmin = set == "hardware" ? hw_min : cons_min;
    const double* qmax = set == "hardware" ? hw_max : cons_max;
    const tasc::Fr3Model model = tasc::make_fr3_model(tasc::parse_limit_set(set));
    tasc::Fr3Data data;
    double t_prev = -1.0, x_min = 1e9, x_max = -1e9;
    const double z0 = 0.48688;
    for (const auto& row : csv.rows) {
      const double t = csv.number(row, csv.column("t_s"));
      EXPECT_GT(t, t_prev);
      t_prev = t;
      Vector7d q;
      for (int i = 0; i < 7; ++i) {
        q(i) = csv.number(row, csv.column("q" + std::to_string(i + 1) + "_rad"));
        EXPECT_GE(q(i), qmin[i]);
        EXPECT_LE(q(i), qmax[i]);
      }
      // The logged TCP is the FK of the logged q, and stays on the horizontal plane.
      const tasc::Pose& T = tasc::forward_kinematics(model, q, data);
      const Eigen::Vector3d p(csv.number(row, csv.column("tcp_x_m")),
                              csv.number(row, csv.column("tcp_y_m")),
                              csv.number(row, csv.column("tcp_z_m")));
      EXPECT_LT((T.translation() - p).norm(), 1e-12);
      EXPECT_NEAR(p.z(), z0, 1e-3);
      x_min = std::min(x_min, p.x());
      x_max = std::max(x_max, p.x());
      EXPECT_EQ(csv.number(row, csv.column("deadlock")), 0.0);
    }
    EXPECT_NEAR(x_max - x_min, 0.15, 2e-3);  // the square was actually driven
    const tasc::Json run = tasc::read_json_file(dir / "run.json");
    EXPECT_EQ(run.at("limit_set").get<std::string>(), set);
    EXPECT_FALSE(run.at("tool").at("version").get<std::string>().empty());
    EXPECT_EQ(run.at("options").at("rate_hz").get<double>(), 20.0);
  }
}

TEST(CliRobot, KinematicsDemoRejectsBadRate) {
  tasc::test::TempDir tmp;
  const auto r = run_tasc({"kinematics-demo", "--out", (tmp / "d").string(), "--rate-hz", "-1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(tmp / "d" / "trajectory.csv"));
}
