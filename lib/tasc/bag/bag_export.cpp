// `bag export`: one pass over the bag collecting what the capture and the trace need (images:
// only the frame currently nearest the chosen time is kept), then the two are built and written
// through the scene and trace writers.
#include "tasc/bag/bag_export.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "tasc/bag/bag_reader.hpp"
#include "tasc/bag/ros_messages.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/trace/trace.hpp"

namespace fs = std::filesystem;

namespace tasc {
namespace {

constexpr double kNsPerS = 1e9;
constexpr int kMaxTfChain = 64;

// A message kept past its callback (the payload is copied).
struct StoredMessage {
  BagTopic topic;
  fs::path file;
  std::int64_t log_time_ns = 0;
  std::uint64_t index = 0;
  std::vector<std::uint8_t> payload;

  static StoredMessage of(const BagMessage& m) {
    return {*m.topic, *m.file, m.log_time_ns, m.index,
            std::vector<std::uint8_t>(m.data, m.data + m.size)};
  }
  MsgValue decode() const {
    BagMessage m;
    m.topic = &topic;
    m.file = &file;
    m.log_time_ns = log_time_ns;
    m.index = index;
    m.data = payload.data();
    m.size = payload.size();
    return decode_bag_message(m);
  }
  std::string field() const {
    return "topic '" + topic.name + "', message " + std::to_string(index);
  }
};

// The frame nearest a target time. The target is fixed up front (capture time) or set later (the
// colour frame chosen): until then the latest frame is kept, which is the nearest earlier one.
class NearestFrame {
 public:
  void set_target(std::int64_t t_ns) {
    target_ = t_ns;
    if (pending_) chosen_ = std::move(pending_), pending_.reset();
  }
  bool has_target() const { return target_.has_value(); }
  void offer(const BagMessage& m) {
    if (!target_) {
      pending_ = StoredMessage::of(m);
      return;
    }
    if (!chosen_ ||
        std::llabs(m.log_time_ns - *target_) < std::llabs(chosen_->log_time_ns - *target_))
      chosen_ = StoredMessage::of(m);
  }
  const std::optional<StoredMessage>& chosen() const { return chosen_; }

 private:
  std::optional<std::int64_t> target_;
  std::optional<StoredMessage> pending_, chosen_;
};

struct TimedTransform {
  std::int64_t t_ns = 0;
  std::string parent;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

// Transforms by child frame: static ones, and dynamic ones in time order.
class TfBuffer {
 public:
  void add(const TransformStampedMsg& t, bool is_static) {
    TimedTransform x{t.header.stamp_ns, t.header.frame_id, t.rotation, t.translation};
    if (is_static)
      static_[t.child_frame_id] = x;
    else
      dynamic_[t.child_frame_id].push_back(x);
  }
  void sort() {
    for (auto& [child, v] : dynamic_)
      std::stable_sort(v.begin(), v.end(), [](const TimedTransform& a, const TimedTransform& b) {
        return a.t_ns < b.t_ns;
      });
  }
  bool empty() const { return static_.empty() && dynamic_.empty(); }
  // parent_from_child composed up to `base`, using for each link the latest transform at or
  // before t (the first one when t precedes them all). Empty when the chain does not reach base.
  std::optional<TimedTransform> lookup(const std::string& base, const std::string& frame,
                                       std::int64_t t_ns) const {
    TimedTransform acc;  // frame_from_frame = identity; becomes base_from_frame
    std::string f = frame;
    for (int k = 0; k < kMaxTfChain; ++k) {
      if (f == base) return acc;
      const TimedTransform* link = find(f, t_ns);
      if (!link) return std::nullopt;
      // parent_from_frame = parent_from_f * f_from_frame
      acc.p = link->q * acc.p + link->p;
      acc.q = link->q * acc.q;
      f = link->parent;
    }
    return std::nullopt;
  }

 private:
  const TimedTransform* find(const std::string& child, std::int64_t t_ns) const {
    if (const auto s = static_.find(child); s != static_.end()) return &s->second;
    const auto d = dynamic_.find(child);
    if (d == dynamic_.end() || d->second.empty()) return nullptr;
    const auto& v = d->second;
    auto it = std::upper_bound(v.begin(), v.end(), t_ns,
                               [](std::int64_t t, const TimedTransform& x) { return t < x.t_ns; });
    return it == v.begin() ? &v.front() : &*(it - 1);
  }
  std::map<std::string, TimedTransform> static_;
  std::map<std::string, std::vector<TimedTransform>> dynamic_;
};

struct JointSample {
  std::int64_t t_ns = 0;
  Vector7d q = Vector7d::Zero();
};
struct CommandSample {
  std::int64_t t_ns = 0;
  Vector6d twist = Vector6d::Zero();  // base or tcp frame (see in_tcp_frame)
  bool in_tcp_frame = false;
};
struct ButtonPress {
  std::int64_t t_ns = 0;
  GripperCommand command = GripperCommand::kNone;
};

// TF quaternions as recorded when unit to rounding (so that a pose round-trips exactly), else
// normalised (publishers that compose in float).
constexpr double kUnitQuaternionTol = 1e-12;
Eigen::Quaterniond unit(const Eigen::Quaterniond& q) {
  return std::abs(q.norm() - 1.0) <= kUnitQuaternionTol ? q : q.normalized();
}

// A message's time: its header stamp, or the log time when the stamp is zero (not filled in).
std::int64_t message_time_ns(const RosHeader& h, std::int64_t log_time_ns) {
  return h.stamp_ns != 0 ? h.stamp_ns : log_time_ns;
}

struct Collected {
  std::int64_t bag_start_ns = 0;
  bool any_message = false;
  NearestFrame color, depth;
  std::optional<StoredMessage> camera_info;
  std::vector<JointSample> joints;
  std::vector<CommandSample> twists, joy_commands;
  std::vector<ButtonPress> presses;
  TfBuffer tf;
  std::map<std::string, BagTopic> topics;
  std::map<std::string, std::uint64_t> counts;
};

Vector7d arm_joints(const JointStateMsg& js, const TopicMap& map, const fs::path& file,
                    const std::string& field) {
  if (js.position.size() != js.name.size())
    throw InputError(file.string(), field + ", position",
                     std::to_string(js.position.size()) + " positions for " +
                         std::to_string(js.name.size()) + " names");
  Vector7d q;
  for (std::size_t j = 0; j < 7; ++j) {
    const auto it = std::find(js.name.begin(), js.name.end(), map.joint_names[j]);
    if (it == js.name.end())
      throw InputError(file.string(), field + ", name", "no joint '" + map.joint_names[j] + "'");
    q(static_cast<int>(j)) = js.position[static_cast<std::size_t>(it - js.name.begin())];
    if (!std::isfinite(q(static_cast<int>(j))))
      throw InputError(file.string(), field + ", position",
                       "joint '" + map.joint_names[j] + "' is not finite");
  }
  return q;
}

Vector6d joy_twist(const JoyMsg& joy, const JoyMapping& m) {
  Vector6d v = Vector6d::Zero();
  for (int k = 0; k < 6; ++k) {
    const int a = m.axis[static_cast<std::size_t>(k)];
    if (a < 0 || a >= static_cast<int>(joy.axes.size())) continue;
    const double scale = k < 3 ? m.linear_scale_mps : m.angular_scale_radps;
    v(k) = scale * m.sign[static_cast<std::size_t>(k)] *
           static_cast<double>(joy.axes[static_cast<std::size_t>(a)]);
  }
  return v;
}

bool pressed(const JoyMsg& joy, int button) {
  return button >= 0 && button < static_cast<int>(joy.buttons.size()) &&
         joy.buttons[static_cast<std::size_t>(button)] != 0;
}

// Stage 1: the single pass over the bag.
Collected collect(const fs::path& bag, const BagExportOptions& o) {
  const TopicMap& map = o.map;
  Collected c;
  BagReadOptions ro;
  ro.progress = o.progress;
  std::vector<bool> last_buttons(2, false);
  std::optional<std::int64_t> capture_target;
  const auto topics = read_bag(
      bag,
      [&](const BagMessage& m) {
        if (!c.any_message) {
          c.any_message = true;
          c.bag_start_ns = m.log_time_ns;
          if (o.capture_time_s) {
            capture_target = c.bag_start_ns +
                             static_cast<std::int64_t>(std::llround(*o.capture_time_s * kNsPerS));
            c.color.set_target(*capture_target);
            c.depth.set_target(*capture_target);
          }
        }
        const std::string& name = m.topic->name;
        ++c.counts[name];
        const std::string src = m.file->string();
        if (o.capture && name == map.color) {
          if (!c.color.has_target()) {  // no capture time: the first colour frame, and the depth
                                        // nearest it
            c.color.set_target(m.log_time_ns);
            c.depth.set_target(m.log_time_ns);
          }
          c.color.offer(m);
        } else if (o.capture && name == map.depth) {
          c.depth.offer(m);
        } else if (o.capture && name == map.camera_info) {
          if (!c.camera_info) c.camera_info = StoredMessage::of(m);
        } else if (name == map.joint_states && o.trace) {
          const JointStateMsg js = to_joint_state(decode_bag_message(m));
          c.joints.push_back({message_time_ns(js.header, m.log_time_ns),
                              arm_joints(js, map, *m.file, message_field(m))});
        } else if (name == map.twist && o.trace) {
          const TwistStampedMsg t = to_twist_stamped(decode_bag_message(m));
          const std::string& frame = t.header.frame_id;
          if (!frame.empty() && frame != map.base_frame && frame != map.tcp_frame)
            throw InputError(src, message_field(m) + ", header.frame_id",
                             "twist in frame '" + frame + "': expected '" + map.base_frame +
                                 "' or '" + map.tcp_frame + "'");
          Vector6d v;
          v << t.linear, t.angular;
          c.twists.push_back({message_time_ns(t.header, m.log_time_ns), v, frame == map.tcp_frame});
        } else if (name == map.joy && o.trace) {
          const JoyMsg joy = to_joy(decode_bag_message(m));
          const std::int64_t t = message_time_ns(joy.header, m.log_time_ns);
          c.joy_commands.push_back({t, joy_twist(joy, map.joy_mapping), false});
          const bool close = pressed(joy, map.joy_mapping.close_button),
                     open = pressed(joy, map.joy_mapping.open_button);
          if (close && !last_buttons[0]) c.presses.push_back({t, GripperCommand::kClose});
          if (open && !last_buttons[1]) c.presses.push_back({t, GripperCommand::kOpen});
          last_buttons = {close, open};
        } else if (name == map.tf || name == map.tf_static) {
          for (const TransformStampedMsg& t : to_tf_message(decode_bag_message(m)))
            c.tf.add(t, name == map.tf_static);
        }
      },
      ro);
  c.topics = topics;
  c.tf.sort();
  return c;
}

void require_topic(const Collected& c, const fs::path& bag, const std::string& topic,
                   const char* role) {
  const auto n = c.counts.find(topic);
  if (n == c.counts.end() || n->second == 0)
    throw InputError(bag.string(), "topic '" + topic + "'",
                     std::string("no messages (needed for the ") + role +
                         "; set it in the topic map, --topics)");
}

RgbImage decode_color(const StoredMessage& s) {
  const MsgValue v = s.decode();
  if (s.topic.type == "sensor_msgs/msg/CompressedImage")
    return to_rgb_image(to_compressed_image(v), s.file.string(), s.field());
  if (s.topic.type != "sensor_msgs/msg/Image")
    throw InputError(s.file.string(), s.field(), "type " + s.topic.type + " is not an image");
  return to_rgb_image(to_image(v), s.file.string(), s.field());
}

DepthImage decode_depth(const StoredMessage& s, const TopicMap& map) {
  const MsgValue v = s.decode();
  if (s.topic.type == "sensor_msgs/msg/CompressedImage")
    return to_depth_image(to_compressed_image(v), map.depth_scale_16u, s.file.string(), s.field());
  if (s.topic.type != "sensor_msgs/msg/Image")
    throw InputError(s.file.string(), s.field(), "type " + s.topic.type + " is not an image");
  return to_depth_image(to_image(v), map.depth_scale_16u, map.depth_scale_32f, s.file.string(),
                        s.field());
}

std::string frame_of(const StoredMessage& s) {
  const MsgValue v = s.decode();
  return v["header"]["frame_id"].s;
}

// Stage 2: the capture scene.
Scene build_capture(const Collected& c, const fs::path& bag, const TopicMap& map,
                    OrderedJson& report) {
  require_topic(c, bag, map.color, "capture's colour frame");
  require_topic(c, bag, map.depth, "capture's depth frame");
  require_topic(c, bag, map.camera_info, "capture's intrinsics");
  const StoredMessage& color = *c.color.chosen();
  const StoredMessage& depth = *c.depth.chosen();
  Scene scene;
  scene.id = "capture";
  scene.rgb = decode_color(color);
  scene.depth = decode_depth(depth, map);
  const CameraInfoMsg info = to_camera_info(c.camera_info->decode());
  const std::string info_src = c.camera_info->file.string();
  if (static_cast<int>(info.width) != scene.depth.width_px ||
      static_cast<int>(info.height) != scene.depth.height_px ||
      scene.rgb.width_px != scene.depth.width_px || scene.rgb.height_px != scene.depth.height_px)
    throw InputError(info_src, c.camera_info->field() + ", width/height",
                     "camera " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                         ", colour " + std::to_string(scene.rgb.width_px) + "x" +
                         std::to_string(scene.rgb.height_px) + ", depth " +
                         std::to_string(scene.depth.width_px) + "x" +
                         std::to_string(scene.depth.height_px) +
                         " (the depth must be aligned to the colour image)");
  scene.camera.width_px = scene.depth.width_px;
  scene.camera.height_px = scene.depth.height_px;
  scene.camera.K = info.K;
  scene.camera.depth_scale = scene.depth.depth_scale;
  const std::string cam_frame = frame_of(color);
  std::optional<TimedTransform> base_from_cam;
  if (!cam_frame.empty()) base_from_cam = c.tf.lookup(map.base_frame, cam_frame, color.log_time_ns);
  if (base_from_cam)
    scene.camera.world_from_cam = make_pose(unit(base_from_cam->q), base_from_cam->p);
  const bool distorted =
      std::any_of(info.d.begin(), info.d.end(), [](double d) { return d != 0.0; });
  if (distorted)
    spdlog::warn("bag export: {} has non-zero distortion ({}); the capture uses K only",
                 c.camera_info->field(), info.distortion_model);
  scene.generator = {{"tool", "tasc bag export"},
                     {"bag", bag.string()},
                     {"color", color.field()},
                     {"depth", depth.field()},
                     {"camera_info", c.camera_info->field()}};
  OrderedJson j;
  j["color"] = {{"topic", color.topic.name},
                {"index", color.index},
                {"t_s", (color.log_time_ns - c.bag_start_ns) / kNsPerS}};
  j["depth"] = {{"topic", depth.topic.name},
                {"index", depth.index},
                {"t_s", (depth.log_time_ns - c.bag_start_ns) / kNsPerS}};
  j["camera_info"] = {{"topic", c.camera_info->topic.name},
                      {"distortion_model", info.distortion_model},
                      {"distortion_ignored", distorted}};
  j["camera_frame"] = cam_frame;
  j["world_from_cam"] = base_from_cam ? "tf " + map.base_frame + " <- " + cam_frame
                                      : "absent (estimated from the table plane)";
  report["capture"] = j;
  return scene;
}

// The latest command at or before t and not older than the timeout (zero otherwise).
class CommandTrack {
 public:
  CommandTrack(const std::vector<CommandSample>& s, std::int64_t timeout_ns)
      : s_(s), timeout_ns_(timeout_ns) {}
  const CommandSample* at(std::int64_t t_ns) {
    while (next_ < s_.size() && s_[next_].t_ns <= t_ns) ++next_;
    if (next_ == 0) return nullptr;
    const CommandSample& c = s_[next_ - 1];
    return t_ns - c.t_ns <= timeout_ns_ ? &c : nullptr;
  }

 private:
  const std::vector<CommandSample>& s_;
  std::int64_t timeout_ns_;
  std::size_t next_ = 0;
};

struct TcpCheckRow {
  double t_s = 0.0;
  Pose fk = Pose::Identity();
  std::optional<TimedTransform> tf;
};

template <typename T>
void sort_by_time(std::vector<T>& v) {
  std::stable_sort(v.begin(), v.end(), [](const T& a, const T& b) { return a.t_ns < b.t_ns; });
}

// Stage 3: the trace (one tick per JointState, strictly increasing time).
Trace build_trace(Collected& c, const fs::path& bag, const TopicMap& map,
                  std::vector<TcpCheckRow>& check, OrderedJson& report) {
  require_topic(c, bag, map.joint_states, "trace's joint states");
  sort_by_time(c.joints);
  sort_by_time(c.twists);
  sort_by_time(c.joy_commands);
  sort_by_time(c.presses);
  CommandSource source = map.command;
  if (source == CommandSource::kAuto)
    source = c.twists.empty() ? CommandSource::kJoy : CommandSource::kTwist;
  const std::vector<CommandSample>& commands =
      source == CommandSource::kTwist ? c.twists : c.joy_commands;
  if (source == CommandSource::kTwist)
    require_topic(c, bag, map.twist, "trace's user command (twist)");
  if (source == CommandSource::kJoy && c.joy_commands.empty())
    spdlog::warn(
        "bag export: no Joy or TwistStamped commands: the trace's user command is zero throughout");
  if (map.tcp_pose == TcpSource::kTf && c.tf.empty())
    throw InputError(bag.string(), "topic '" + map.tf + "'",
                     "no transforms, and the topic map asks for tcp_pose: tf");
  CommandTrack track(commands,
                     static_cast<std::int64_t>(std::llround(map.command_timeout_s * kNsPerS)));
  const Fr3Model model = make_fr3_model();
  Fr3Data data;
  Trace trace;
  trace.source = bag.string();
  trace.has_q = true;
  const std::int64_t t0 = c.joints.front().t_ns;
  std::size_t press = 0, skipped = 0;
  double max_dp_m = 0.0, max_dangle_rad = 0.0;
  std::size_t tf_ticks = 0;
  std::optional<std::int64_t> last_ns;
  for (const JointSample& j : c.joints) {
    if (last_ns && j.t_ns <= *last_ns) {
      ++skipped;  // not after the previous tick
      continue;
    }
    last_ns = j.t_ns;
    TraceTick tick;
    tick.t_s = static_cast<double>(j.t_ns - t0) / kNsPerS;
    tick.q_rad = j.q;
    TcpCheckRow row;
    row.t_s = tick.t_s;
    row.fk = forward_kinematics(model, j.q, data);
    row.tf = c.tf.empty() ? std::nullopt : c.tf.lookup(map.base_frame, map.tcp_frame, j.t_ns);
    if (row.tf) {
      ++tf_ticks;
      const Eigen::Quaterniond q_fk(row.fk.linear());
      max_dp_m = std::max(max_dp_m, (row.fk.translation() - row.tf->p).norm());
      max_dangle_rad = std::max(max_dangle_rad, q_fk.angularDistance(unit(row.tf->q)));
    }
    if (map.tcp_pose == TcpSource::kTf) {
      if (!row.tf)
        throw InputError(bag.string(), "topic '" + map.tf + "'",
                         "no chain " + map.base_frame + " <- " + map.tcp_frame);
      tick.eef_p_world = row.tf->p;
      tick.eef_q_world = row.tf->q;
    } else {
      tick.eef_p_world = row.fk.translation();
      tick.eef_q_world = Eigen::Quaterniond(row.fk.linear());
    }
    if (const CommandSample* cmd = track.at(j.t_ns)) {
      Vector6d v = cmd->twist;
      if (cmd->in_tcp_frame) {
        const Eigen::Matrix3d R = tick.eef_q_world.normalized().toRotationMatrix();
        v.head<3>() = R * v.head<3>();
        v.tail<3>() = R * v.tail<3>();
      }
      tick.user_lin_mps = v.head<3>();
      tick.user_rot_radps = v.tail<3>();
    }
    // A button press lands on the first tick at or after it.
    while (press < c.presses.size() && c.presses[press].t_ns <= j.t_ns)
      tick.gripper = c.presses[press++].command;
    trace.ticks.push_back(std::move(tick));
    check.push_back(row);
  }
  const std::size_t dropped_presses = c.presses.size() - press;
  OrderedJson t;
  t["ticks"] = trace.ticks.size();
  t["duplicate_times_skipped"] = skipped;
  t["command_source"] = to_string(source);
  t["commands"] = commands.size();
  t["gripper_presses"] = c.presses.size();
  t["gripper_presses_after_last_tick"] = dropped_presses;
  t["tcp_pose"] = to_string(map.tcp_pose);
  t["ticks_with_tf_tcp"] = tf_ticks;
  t["tf_vs_fk_max_position_m"] = max_dp_m;
  t["tf_vs_fk_max_angle_rad"] = max_dangle_rad;
  report["trace"] = t;
  return trace;
}

std::string tcp_check_csv(const std::vector<TcpCheckRow>& rows) {
  std::string out =
      "t_s,fk_x,fk_y,fk_z,fk_qw,fk_qx,fk_qy,fk_qz,tf_x,tf_y,tf_z,tf_qw,tf_qx,tf_qy,tf_qz,dp_m,"
      "dangle_rad\n";
  for (const TcpCheckRow& r : rows) {
    const Eigen::Quaterniond q(r.fk.linear());
    const Eigen::Vector3d& p = r.fk.translation();
    out += format_double(r.t_s);
    for (double x : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()})
      out += "," + format_double(x);
    if (r.tf) {
      for (double x : {r.tf->p.x(), r.tf->p.y(), r.tf->p.z(), r.tf->q.w(), r.tf->q.x(), r.tf->q.y(),
                       r.tf->q.z()})
        out += "," + format_double(x);
      out += "," + format_double((p - r.tf->p).norm()) + "," +
             format_double(q.angularDistance(unit(r.tf->q)));
    } else {
      out += ",,,,,,,,,";
    }
    out += "\n";
  }
  return out;
}

}  // namespace

std::string export_bag(const fs::path& bag, const fs::path& out_dir, const BagExportOptions& o) {
  if (!o.capture && !o.trace) throw UsageError("--no-capture/--no-trace", "nothing to export");
  Collected c = collect(bag, o);
  if (!c.any_message) throw InputError(bag.string(), "", "the bag holds no messages");
  OrderedJson report;
  report["bag"] = bag.string();
  std::optional<Scene> scene;
  if (o.capture) scene = build_capture(c, bag, o.map, report);
  std::optional<Trace> trace;
  std::vector<TcpCheckRow> check;
  if (o.trace) trace = build_trace(c, bag, o.map, check, report);
  OrderedJson skipped = OrderedJson::array();
  for (const auto& [name, topic] : c.topics)
    if (!has_message_definition(topic.type) || topic.serialization_format != "cdr")
      skipped.push_back({{"topic", name}, {"type", topic.type}, {"messages", c.counts[name]}});
  report["skipped_topics"] = skipped;  // unknown types: listed, never decoded
  report["topic_map"] = topic_map_yaml(o.map);
  const std::string text = report.dump(2) + "\n";

  StagingFolder staging(out_dir, o.overwrite);
  if (scene) write_scene(*scene, staging.path() / "capture");
  if (trace) {
    write_trace_csv(*trace, staging.path() / "trace.csv");
    write_file_atomically(staging.path() / "tcp_check.csv", tcp_check_csv(check));
  }
  write_file_atomically(staging.path() / "export.json", text);
  staging.commit();
  return text;
}

}  // namespace tasc
