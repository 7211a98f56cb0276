#include "tasc/sim/log_replay.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/differential_ik.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/sim/limit_guard.hpp"
#include "tasc/sim/replay_steps.hpp"

namespace tasc {

namespace {

std::string frame_place(const Trace& trace, std::size_t i, const std::string& column) {
  return "frame " + std::to_string(trace.frame_id(i)) + ", column '" + column + "'";
}

std::string joint_list(unsigned mask) {
  std::string s;
  for (int j = 0; j < kFr3Joints; ++j)
    if (mask & (1u << j)) s += (s.empty() ? "" : ";") + std::to_string(j + 1);
  return s;
}

// Clips a 3-vector's norm to max, keeping its direction.
Eigen::Vector3d clip_norm(const Eigen::Vector3d& v, double max) {
  const double n = v.norm();
  return n > max ? Eigen::Vector3d(v * (max / n)) : v;
}

// Admissible speed toward a bound below this fraction of the joint's top speed: at the limit.
constexpr double kStoppedSpeedFraction = 0.01;

// A joint is at a limit within margin of a bound, or where it can hardly move toward the bound any
// more (the hardware set's position-dependent limit stops a joint short of its bound, approaching
// it asymptotically).
unsigned joints_at_limit(const JointLimits& limits, const Vector7d& q, double margin_rad) {
  const SpeedBounds speed = speed_bounds(limits, q);
  unsigned mask = 0;
  for (int j = 0; j < kFr3Joints; ++j) {
    const double stopped = kStoppedSpeedFraction * limits.qdot_max_rad_s(j);
    if (q(j) <= limits.q_min_rad(j) + margin_rad || q(j) >= limits.q_max_rad(j) - margin_rad ||
        speed.upper_rad_s(j) <= stopped || speed.lower_rad_s(j) >= -stopped)
      mask |= 1u << j;
  }
  return mask;
}

// The trackers' per-frame state, advanced one logged frame at a time.
class PoseTracker {
 public:
  PoseTracker(const WorldOptions& world, const Vector7d& q_start)
      : model_(make_fr3_model(world.limits)),
        world_(world),
        deadlock_(world.deadlock),
        q_(q_start) {
    world_.validate();
    if (!within_limits(model_, q_, 1e-12))
      throw std::logic_error("run_track: start configuration outside the limits");
    tcp_ = forward_kinematics(model_, q_, data_);
  }

  // Drives the TCP to `target` over dt_s; returns whether any bound cut the motion.
  bool advance(const Pose& target, double dt_s) {
    bool limited = false;
    const int n = world_.substeps;
    const double h = dt_s / n;
    for (int s = 0; s < n; ++s) {
      Vector6d twist = pose_error(target, tcp_) / (h * (n - s));
      twist.head<3>() = clip_norm(twist.head<3>(), world_.max_linear_speed_mps);
      twist.tail<3>() = clip_norm(twist.tail<3>(), world_.max_angular_speed_radps);
      const DifferentialIkStep ik = differential_ik_step(model_, q_, twist, h, world_.ik, data_);
      const Vector7d q_next = q_ + ik.qdot_rad_s * h;
      guard_joint_command(model_.limits, q_, ik.qdot_rad_s, q_next);
      q_ = q_next;
      tcp_ = forward_kinematics(model_, q_, data_);
      limited = limited || ik.limited;
      deadlock_.update(twist, ik.twist_achieved, h);
      // An episode ends when the arm follows again; the detector latches, so restart it.
      if (deadlock_.deadlocked() && deadlock_.stalled_for_s() == 0.0) deadlock_.reset();
    }
    return limited;
  }

  const Vector7d& q() const { return q_; }
  const Pose& tcp() const { return tcp_; }
  bool deadlocked() const { return deadlock_.deadlocked(); }
  const JointLimits& limits() const { return model_.limits; }

 private:
  Fr3Model model_;
  WorldOptions world_;
  DeadlockDetector deadlock_;
  Fr3Data data_;
  Vector7d q_;
  Pose tcp_ = Pose::Identity();
};

// Summary figures from the frames: errors, segments not followed, limits, deadlocks.
void summarise(TrackResult& r) {
  double sum = 0.0;
  bool deadlocked_before = false;
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    const TrackFrame& f = r.frames[i];
    r.max_position_error_m = std::max(r.max_position_error_m, f.position_error_m);
    r.max_rotation_error_rad = std::max(r.max_rotation_error_rad, f.rotation_error_rad);
    sum += f.position_error_m;
    r.frames_limited += f.limited ? 1 : 0;
    for (int j = 0; j < kFr3Joints; ++j)
      r.frames_at_limit[static_cast<std::size_t>(j)] += (f.joints_at_limit >> j) & 1u;
    if (f.deadlocked && !deadlocked_before) {
      ++r.deadlocks;
      if (!r.first_deadlock) r.first_deadlock = i;
    }
    deadlocked_before = f.deadlocked;
    if (f.following) continue;
    if (!r.first_not_following) r.first_not_following = i;
    if (r.not_following.empty() || r.not_following.back().last + 1 != i)
      r.not_following.push_back({i, i});
    TrackSegment& s = r.not_following.back();
    s.last = i;
    s.max_position_error_m = std::max(s.max_position_error_m, f.position_error_m);
    s.max_rotation_error_rad = std::max(s.max_rotation_error_rad, f.rotation_error_rad);
    s.joints_at_limit |= f.joints_at_limit;
    s.deadlocked = s.deadlocked || f.deadlocked;
  }
  if (!r.frames.empty()) r.mean_position_error_m = sum / static_cast<double>(r.frames.size());
}

OrderedJson joints_json(unsigned mask) {
  OrderedJson j = OrderedJson::array();
  for (int k = 0; k < kFr3Joints; ++k)
    if (mask & (1u << k)) j.push_back(k + 1);
  return j;
}

}  // namespace

const char* to_string(ReplayMode mode) { return mode == ReplayMode::kTrack ? "track" : "commands"; }

ReplayMode parse_replay_mode(const std::string& text, const std::string& argument) {
  for (ReplayMode m : {ReplayMode::kCommands, ReplayMode::kTrack})
    if (text == to_string(m)) return m;
  throw UsageError(argument, "expected commands or track, got '" + text + "'");
}

const char* to_string(StartSource source) {
  return source == StartSource::kInverseKinematics ? "ik-of-first-pose" : "logged-joints";
}

InverseKinematicsOptions start_ik_options() {
  InverseKinematicsOptions o;
  o.nearest_to_seed = true;
  return o;
}

StartConfiguration start_configuration_from_pose(const Fr3Model& model, const Trace& trace,
                                                 const Vector7d& q_seed,
                                                 const std::string& pose_column,
                                                 const InverseKinematicsOptions& ik) {
  if (trace.ticks.empty()) throw InputError(trace.source, "rows", "the trace has no frames");
  const InverseKinematicsResult r =
      solve_inverse_kinematics(model, trace.ticks.front().world_from_eef(), q_seed, ik);
  if (!r.reachable) {
    throw InputError(trace.source, frame_place(trace, 0, pose_column),
                     "first pose unreachable by the FR3 within the " +
                         std::string(limit_set_name(model.limits.set)) +
                         " limits (best IK: " + format_double(r.position_error_m) + " m, " +
                         format_double(r.rotation_error_rad) + " rad from it, after " +
                         std::to_string(r.seeds_tried) + " seeds; tolerances " +
                         format_double(ik.position_tolerance_m) + " m, " +
                         format_double(ik.rotation_tolerance_rad) + " rad)");
  }
  StartConfiguration s;
  s.source = StartSource::kInverseKinematics;
  s.q_rad = r.q_rad;
  s.seed_rad = q_seed;
  s.position_error_m = r.position_error_m;
  s.rotation_error_rad = r.rotation_error_rad;
  s.solutions_found = r.solutions_found;
  return s;
}

StartConfiguration start_configuration_from_joints(const Fr3Model& model, const Trace& trace) {
  if (!trace.has_q) throw InputError(trace.source, "q1..q7", "the trace has no joint positions");
  if (trace.ticks.empty()) throw InputError(trace.source, "rows", "the trace has no ticks");
  const JointLimits& limits = model.limits;
  const Vector7d& q = trace.ticks.front().q_rad;
  for (int j = 0; j < kFr3Joints; ++j) {
    if (!(q[j] >= limits.q_min_rad[j] && q[j] <= limits.q_max_rad[j]))
      throw InputError(trace.source, "first row, column 'q" + std::to_string(j + 1) + "'",
                       "joint position " + format_double(q[j]) + " rad outside the " +
                           limit_set_name(limits.set) + " FR3 limits [" +
                           format_double(limits.q_min_rad[j]) + ", " +
                           format_double(limits.q_max_rad[j]) + "]");
  }
  StartConfiguration s;
  s.q_rad = s.seed_rad = q;
  Fr3Data data;
  const Pose& T = forward_kinematics(model, q, data);
  s.position_error_m = (T.translation() - trace.ticks.front().eef_p_world).norm();
  s.rotation_error_rad = geodesic_angle(T.linear(), trace.ticks.front().world_from_eef().linear());
  return s;
}

OpenLoopResult run_open_loop(const ReplayScene& scene, const Trace& logged, MethodId method_name,
                             const ReplayOptions& options) {
  return run_open_loop(
      scene, logged, method_name, options,
      start_configuration_from_joints(make_fr3_model(options.world.limits), logged).q_rad);
}

OpenLoopResult run_open_loop(const ReplayScene& scene, const Trace& logged, MethodId method_name,
                             const ReplayOptions& options, const Vector7d& q_start) {
  if (logged.ticks.empty()) throw InputError(logged.source, "rows", "the trace has no ticks");
  // A log is re-executed as recorded: its commands came from a person in a world with its own
  // physics, so contacts are not judged here (closed-loop trials only).
  WorldOptions world_options = options.world;
  world_options.collisions = false;
  KinematicWorld world(scene.objects, world_options);
  world.reset(q_start);
  std::unique_ptr<AssistMethod> method =
      make_assist_method(method_name, scene.context, options.method);
  method->start(world.world_from_tcp());
  OpenLoopResult r;
  r.trace.source = logged.source + " (replayed with " + std::string(to_string(method_name)) + ")";
  r.trace.has_q = r.trace.has_assist = r.trace.has_mode = true;
  r.trace.frame_ids = logged.frame_ids;
  double sum = 0.0;
  HandEvent hand;  // the world's grasp events reach the method as in closed loop
  for (const TraceTick& lt : logged.ticks) {
    const double dev = (world.world_from_tcp().translation() - lt.eef_p_world).norm();
    r.max_deviation_m = std::max(r.max_deviation_m, dev);
    r.max_rotation_deviation_rad =
        std::max(r.max_rotation_deviation_rad,
                 geodesic_angle(world.world_from_tcp().linear(), lt.world_from_eef().linear()));
    sum += dev;
    MethodInput in = method_input(world, lt.user_lin_mps, lt.user_rot_radps, lt.gripper);
    in.hand = hand;
    const MethodOutput out = method->step(in);
    r.trace.ticks.push_back(
        trace_tick(lt.t_s, lt.user_lin_mps, lt.user_rot_radps, lt.gripper, lt.events, world, out));
    hand = hand_event(scene, world.step(out.twist, lt.gripper));
  }
  r.mean_deviation_m = sum / static_cast<double>(logged.ticks.size());
  r.stats = trace_stats(r.trace);
  return r;
}

void TrackOptions::validate() const {
  const auto positive = [](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0.0))
      throw InputError("TrackOptions", field, "must be a positive number");
  };
  positive(follow_tolerance_m, "follow_tolerance_m");
  positive(follow_tolerance_rad, "follow_tolerance_rad");
  positive(at_limit_margin_rad, "at_limit_margin_rad");
}

TrackResult run_track(const Trace& logged, const Vector7d& q_start, const WorldOptions& world,
                      const TrackOptions& options) {
  options.validate();
  if (logged.ticks.empty()) throw InputError(logged.source, "rows", "the trace has no frames");
  PoseTracker tracker(world, q_start);
  TrackResult r;
  r.frames.reserve(logged.ticks.size());
  for (std::size_t i = 0; i < logged.ticks.size(); ++i) {
    const TraceTick& lt = logged.ticks[i];
    TrackFrame f;
    f.frame = logged.frame_id(i);
    f.t_s = lt.t_s;
    f.logged = lt.world_from_eef();
    if (i > 0) f.limited = tracker.advance(f.logged, lt.t_s - logged.ticks[i - 1].t_s);
    f.achieved = tracker.tcp();
    f.q_rad = tracker.q();
    f.position_error_m = (f.achieved.translation() - f.logged.translation()).norm();
    f.rotation_error_rad = geodesic_angle(f.achieved.linear(), f.logged.linear());
    f.following = f.position_error_m <= options.follow_tolerance_m &&
                  f.rotation_error_rad <= options.follow_tolerance_rad;
    f.deadlocked = tracker.deadlocked();
    f.joints_at_limit = joints_at_limit(tracker.limits(), f.q_rad, options.at_limit_margin_rad);
    r.frames.push_back(f);
    if (options.progress) options.progress(i + 1, logged.ticks.size());
  }
  summarise(r);
  return r;
}

std::string format_track_csv(const TrackResult& result) {
  std::vector<std::string> header = {"frame",
                                     "t_s",
                                     "log_x",
                                     "log_y",
                                     "log_z",
                                     "log_qw",
                                     "log_qx",
                                     "log_qy",
                                     "log_qz",
                                     "tcp_x",
                                     "tcp_y",
                                     "tcp_z",
                                     "tcp_qw",
                                     "tcp_qx",
                                     "tcp_qy",
                                     "tcp_qz",
                                     "position_error_m",
                                     "rotation_error_rad",
                                     "following",
                                     "limited",
                                     "deadlocked",
                                     "joints_at_limit"};
  for (int j = 1; j <= kFr3Joints; ++j) header.push_back("q" + std::to_string(j));
  std::ostringstream out;
  CsvWriter w(out, header);
  const auto pose = [&](const Pose& T) {
    for (int k = 0; k < 3; ++k) w.cell(T.translation()(k));
    const Eigen::Vector4d q = quaternion_to_wxyz(Eigen::Quaterniond(T.linear()));
    for (int k = 0; k < 4; ++k) w.cell(q(k));
  };
  for (const TrackFrame& f : result.frames) {
    w.cell(f.frame).cell(f.t_s);
    pose(f.logged);
    pose(f.achieved);
    w.cell(f.position_error_m)
        .cell(f.rotation_error_rad)
        .cell(f.following)
        .cell(f.limited)
        .cell(f.deadlocked);
    w.cell(joint_list(f.joints_at_limit));
    for (int j = 0; j < kFr3Joints; ++j) w.cell(f.q_rad(j));
    w.end_row();
  }
  return out.str();
}

OrderedJson track_summary_json(const TrackResult& r) {
  OrderedJson j;
  const auto frame_of = [&](const std::optional<std::size_t>& i) {
    return i ? OrderedJson(r.frames[*i].frame) : OrderedJson(nullptr);
  };
  j["frames"] = r.frames.size();
  j["feasible"] = r.feasible();
  j["max_position_error_m"] = r.max_position_error_m;
  j["mean_position_error_m"] = r.mean_position_error_m;
  j["max_rotation_error_rad"] = r.max_rotation_error_rad;
  j["first_frame_not_followed"] = frame_of(r.first_not_following);
  std::size_t not_followed = 0;
  OrderedJson segments = OrderedJson::array();
  for (const TrackSegment& s : r.not_following) {
    not_followed += s.last - s.first + 1;
    segments.push_back({{"first_frame", r.frames[s.first].frame},
                        {"last_frame", r.frames[s.last].frame},
                        {"t_start_s", r.frames[s.first].t_s},
                        {"t_end_s", r.frames[s.last].t_s},
                        {"max_position_error_m", s.max_position_error_m},
                        {"max_rotation_error_rad", s.max_rotation_error_rad},
                        {"joints_at_limit", joints_json(s.joints_at_limit)},
                        {"deadlocked", s.deadlocked}});
  }
  j["frames_not_followed"] = not_followed;
  j["not_followed"] = segments;
  j["frames_limited"] = r.frames_limited;
  j["frames_at_limit_per_joint"] = r.frames_at_limit;
  j["deadlocks"] = r.deadlocks;
  j["first_deadlock_frame"] = frame_of(r.first_deadlock);
  return j;
}

OrderedJson start_json(const StartConfiguration& s) {
  OrderedJson j;
  j["source"] = to_string(s.source);
  j["q"] = to_json_vector(s.q_rad);
  if (s.source == StartSource::kInverseKinematics) {
    j["seed_q"] = to_json_vector(s.seed_rad);
    j["solutions_found"] = s.solutions_found;
  }
  j["position_error_m"] = s.position_error_m;
  j["rotation_error_rad"] = s.rotation_error_rad;
  return j;
}

}  // namespace tasc
