// `tasc kinematics-demo`: from the home configuration, drive the FR3 TCP once around a horizontal
// square with differential IK and write the per-step trace. Twist commands are issued at
// --rate-hz (like a teleoperation input); the arm integrates them at --internal-rate-hz (the real
// robot's 1 kHz interface). Outputs: DIR/trajectory.csv and DIR/run.json (both atomic).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/version.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/differential_ik.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

namespace tasc::cli {

namespace {

struct DemoArgs {
  std::string out;
  std::string limits = limit_set_name(kDefaultLimitSet);
  double rate_hz = 20.0;
  double internal_rate_hz = 1000.0;
  double side_m = 0.15;
  double speed_m_s = 0.05;
  double gain_per_s = 2.0;  // feedback on the position/orientation error, added to feed-forward
  double settle_s = 1.0;    // extra time at the end to settle on the start corner
};

void require_positive(double v, const char* flag) {
  if (!std::isfinite(v) || v <= 0.0) throw UsageError(flag, "expected a finite number > 0");
}

// Reference point on the square at time t (m) and its velocity (m/s); corners c[0..4], c[4] = c[0].
void square_reference(const std::vector<Eigen::Vector3d>& c, double speed, double t,
                      Eigen::Vector3d& p, Eigen::Vector3d& v) {
  double s = speed * t;
  for (std::size_t i = 0; i + 1 < c.size(); ++i) {
    const Eigen::Vector3d edge = c[i + 1] - c[i];
    const double len = edge.norm();
    if (s <= len) {
      p = c[i] + edge * (s / len);
      v = edge * (speed / len);
      return;
    }
    s -= len;
  }
  p = c.back();
  v.setZero();
}

// The flags checked (UsageError naming the flag); returns the IK substeps per command period.
int checked_substeps(const DemoArgs& a) {
  if (a.out.empty()) throw UsageError("--out", "expected a folder");
  require_positive(a.rate_hz, "--rate-hz");
  require_positive(a.internal_rate_hz, "--internal-rate-hz");
  require_positive(a.side_m, "--side-m");
  require_positive(a.speed_m_s, "--speed-m-s");
  require_positive(a.gain_per_s, "--gain-per-s");
  if (!std::isfinite(a.settle_s) || a.settle_s < 0.0)
    throw UsageError("--settle-s", "expected >= 0");
  if (a.side_m > 0.5)
    throw UsageError("--side-m", "expected at most 0.5 m (the FR3 reach is ~0.85 m)");
  const int substeps = static_cast<int>(std::lround(a.internal_rate_hz / a.rate_hz));
  if (substeps < 1) throw UsageError("--internal-rate-hz", "must be at least --rate-hz");
  return substeps;
}

// What the run measured (run.json "results").
struct DemoResults {
  long rows = 0;
  double duration_s = 0.0, max_error_m = 0.0, min_manipulability = 0.0;
  long limited_steps = 0;
  bool deadlock = false, final_within_limits = false;
};

// run.json: the tool, the options, the controller's and the deadlock detector's settings, and
// the results.
OrderedJson demo_run_json(const DemoArgs& a, const Fr3Model& model, int substeps,
                          const DifferentialIkOptions& dls, const DeadlockOptions& dopt,
                          const DemoResults& r) {
  OrderedJson run;
  run["tool"] = {{"name", "tasc"}, {"version", version()}, {"git_revision", git_revision()}};
  run["command"] = "kinematics-demo";
  run["limit_set"] = limit_set_name(model.limits.set);
  run["options"] = {{"rate_hz", a.rate_hz},     {"internal_rate_hz", a.internal_rate_hz},
                    {"substeps", substeps},     {"side_m", a.side_m},
                    {"speed_m_s", a.speed_m_s}, {"gain_per_s", a.gain_per_s},
                    {"settle_s", a.settle_s}};
  run["differential_ik"] = {{"manipulability_threshold", dls.manipulability_threshold},
                            {"damping_max", dls.damping_max},
                            {"damping_min", dls.damping_min},
                            {"posture_gain_per_s", dls.posture_gain_per_s},
                            {"q_rest_rad", to_json_vector(dls.q_rest_rad)},
                            {"min_direction_scale", dls.min_direction_scale},
                            {"position_margin_rad", dls.position_margin_rad},
                            {"rotation_scale_m", dls.rotation_scale_m}};
  run["deadlock"] = {{"min_commanded_speed", dopt.min_commanded_speed},
                     {"tracking_ratio_threshold", dopt.tracking_ratio_threshold},
                     {"duration_s", dopt.duration_s},
                     {"rotation_scale_m", dopt.rotation_scale_m}};
  run["results"] = {{"rows", r.rows},
                    {"duration_s", r.duration_s},
                    {"max_reference_error_m", r.max_error_m},
                    {"min_manipulability", r.min_manipulability},
                    {"limited_steps", r.limited_steps},
                    {"deadlock", r.deadlock},
                    {"final_within_limits", r.final_within_limits}};
  run["outputs"] = {"trajectory.csv"};
  return run;
}

void run_demo(const DemoArgs& a) {
  const int substeps = checked_substeps(a);
  const double dt_cmd = 1.0 / a.rate_hz, dt = dt_cmd / substeps;

  const Fr3Model model = make_fr3_model(parse_limit_set(a.limits, "--limits"));
  const DifferentialIkOptions dls;
  const DeadlockOptions dopt;
  DeadlockDetector detector(dopt);
  Fr3Data data;
  Vector7d q = model.q_home_rad;
  const Pose start = forward_kinematics(model, q, data);
  const Eigen::Vector3d p0 = start.translation();
  const Eigen::Matrix3d R0 = start.linear();
  // Horizontal square (base z constant), first edge straight away from the base (+x).
  const std::vector<Eigen::Vector3d> corners = {p0, p0 + Eigen::Vector3d(a.side_m, 0, 0),
                                                p0 + Eigen::Vector3d(a.side_m, a.side_m, 0),
                                                p0 + Eigen::Vector3d(0, a.side_m, 0), p0};
  const double duration_s = 4.0 * a.side_m / a.speed_m_s + a.settle_s;
  const long commands = std::lround(std::ceil(duration_s * a.rate_hz));
  // The output is opened first: a folder that cannot be created fails before any progress line,
  // so the error is the only line on stderr.
  const std::filesystem::path dir(a.out);
  AtomicFileWriter file(dir / "trajectory.csv");
  spdlog::info(
      "kinematics-demo: {} limits, square {} m at {} m/s, {} commands at {} Hz, {} substeps",
      limit_set_name(model.limits.set), a.side_m, a.speed_m_s, commands, a.rate_hz, substeps);
  CsvWriter csv(file.stream(),
                {"t_s", "q1_rad", "q2_rad", "q3_rad", "q4_rad", "q5_rad", "q6_rad", "q7_rad",
                 "tcp_x_m", "tcp_y_m", "tcp_z_m", "quat_w", "quat_x", "quat_y", "quat_z",
                 "manipulability", "reference_error_m", "deadlock"});
  double max_error_m = 0.0, min_manipulability = 1e300;
  long limited_steps = 0;
  Eigen::Vector4d previous_quat = Eigen::Vector4d::Zero();
  for (long k = 0; k <= commands; ++k) {
    const double t = static_cast<double>(k) * dt_cmd;
    const Pose& T = forward_kinematics(model, q, data);
    Eigen::Vector3d p_ref, v_ff;
    square_reference(corners, a.speed_m_s, t, p_ref, v_ff);
    const double error_m = (p_ref - T.translation()).norm();
    const double w = manipulability(model, q, data);
    max_error_m = std::max(max_error_m, error_m);
    min_manipulability = std::min(min_manipulability, w);
    // q and -q are the same rotation; keep the sign continuous along the trace (w >= 0 first).
    Eigen::Vector4d quat = quaternion_to_wxyz(Eigen::Quaterniond(T.linear()));
    if (k > 0 && quat.dot(previous_quat) < 0.0) quat = -quat;
    previous_quat = quat;
    csv.cell(t);
    for (int i = 0; i < kFr3Joints; ++i) csv.cell(q(i));
    const Eigen::Vector3d p = T.translation();
    csv.cell(p.x()).cell(p.y()).cell(p.z());
    for (int i = 0; i < 4; ++i) csv.cell(quat(i));
    csv.cell(w).cell(error_m).cell(detector.deadlocked());
    csv.end_row();
    if (k == commands) break;

    // The command for the next period: feed-forward along the square plus feedback.
    Vector6d twist;
    twist.head<3>() = v_ff + a.gain_per_s * (p_ref - T.translation());
    twist.tail<3>() = a.gain_per_s * so3_log(R0 * T.linear().transpose());
    for (int s = 0; s < substeps; ++s) {
      const DifferentialIkStep step = differential_ik_step(model, q, twist, dt, dls, data);
      if (step.limited) ++limited_steps;
      q += step.qdot_rad_s * dt;
      detector.update(twist, step.twist_achieved, dt);
    }
    if (k % static_cast<long>(std::max(1.0, a.rate_hz)) == 0) {
      spdlog::info("t = {:.2f} s, reference error {:.4f} m, manipulability {:.4f}", t, error_m, w);
    }
  }
  file.commit();

  const DemoResults results{commands + 1,
                            static_cast<double>(commands) * dt_cmd,
                            max_error_m,
                            min_manipulability,
                            limited_steps,
                            detector.deadlocked(),
                            within_limits(model, q)};
  write_json_file(dir / "run.json", demo_run_json(a, model, substeps, dls, dopt, results));
  spdlog::info("kinematics-demo: wrote {} rows to {}, max reference error {:.4f} m, deadlock {}",
               commands + 1, (dir / "trajectory.csv").string(), max_error_m, detector.deadlocked());
}

}  // namespace

void add_kinematics_demo_command(CLI::App& sub) {
  auto a = std::make_shared<DemoArgs>();
  sub.add_option("--out", a->out, "output folder (created if needed)")->required();
  sub.add_option("--limits", a->limits, "joint-limit set: hardware or conservative")
      ->capture_default_str();
  sub.add_option("--rate-hz", a->rate_hz, "twist command rate (Hz)")->capture_default_str();
  sub.add_option("--internal-rate-hz", a->internal_rate_hz, "integration rate (Hz)")
      ->capture_default_str();
  sub.add_option("--side-m", a->side_m, "side of the square (m)")->capture_default_str();
  sub.add_option("--speed-m-s", a->speed_m_s, "TCP speed along the square (m/s)")
      ->capture_default_str();
  sub.add_option("--gain-per-s", a->gain_per_s, "feedback gain on the pose error (1/s)")
      ->capture_default_str();
  sub.add_option("--settle-s", a->settle_s, "extra time after the square (s)")
      ->capture_default_str();
  sub.callback([a] { run_demo(*a); });
}

}  // namespace tasc::cli
