#pragma once
// Bag -> our files: a capture scene folder (colour + depth nearest a chosen time, intrinsics from
// CameraInfo, world_from_cam from TF when the chain base -> camera frame is in the bag) and a trial
// trace (one tick per JointState; user command from TwistStamped or Joy through the stated
// mapping; gripper from Joy button presses; q1..q7; TCP pose from FK of the joint states and from
// TF, both kept in tcp_check.csv with their disagreement). Mapping and defaults in
// docs/formats.md, "ROS 2 bags". Frames: the trace's world is the robot base frame (base_frame).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tasc {

enum class CommandSource { kAuto, kTwist, kJoy };
const char* to_string(CommandSource s);
CommandSource parse_command_source(const std::string& text, const std::string& source,
                                   const std::string& field);

enum class TcpSource { kFk, kTf };
const char* to_string(TcpSource s);
TcpSource parse_tcp_source(const std::string& text, const std::string& source,
                           const std::string& field);

// Joy -> twist: component k = scale * sign[k] * axes[axis[k]] (axis -1: always 0), linear in m/s
// then angular in rad/s, in base_frame. Gripper: a press (0 -> 1) of close_button / open_button.
struct JoyMapping {
  std::array<int, 6> axis = {1, 0, 4, -1, -1, 3};  // vx, vy, vz, wx, wy, wz
  std::array<double, 6> sign = {1, 1, 1, 1, 1, 1};
  double linear_scale_mps = 0.1;
  double angular_scale_radps = 0.5;
  int close_button = 0;
  int open_button = 1;
};

struct TopicMap {
  std::string color = "/camera/color/image_raw";  // Image (rgb8/bgr8) or CompressedImage
  std::string depth =
      "/camera/aligned_depth_to_color/image_raw";  // Image (16UC1/32FC1) or CompressedImage (PNG)
  std::string camera_info = "/camera/aligned_depth_to_color/camera_info";
  std::string joint_states = "/joint_states";
  std::string joy = "/joy";
  std::string twist = "/servo_node/delta_twist_cmds";  // MoveIt Servo's TwistStamped input
  std::string tf = "/tf";
  std::string tf_static = "/tf_static";
  std::string base_frame = "fr3_link0";
  std::string tcp_frame = "fr3_hand_tcp";
  std::vector<std::string> joint_names = {"fr3_joint1", "fr3_joint2", "fr3_joint3", "fr3_joint4",
                                          "fr3_joint5", "fr3_joint6", "fr3_joint7"};
  CommandSource command =
      CommandSource::kAuto;             // auto: twist when its topic has messages, else joy
  TcpSource tcp_pose = TcpSource::kFk;  // which TCP pose goes into the trace
  double command_timeout_s = 0.2;       // an older command than this at a tick counts as none
  double depth_scale_16u = 1000.0;      // raw units per metre of 16UC1 depth (RealSense: mm)
  double depth_scale_32f = 1000.0;      // 32FC1 metres are written as round(m * this)
  JoyMapping joy_mapping;
};

// YAML with the keys of TopicMap (joy: {axis, sign, linear_scale_mps, ...}); absent keys keep the
// defaults. InputError(file, key, ...) on unknown keys and bad values.
TopicMap read_topic_map(const std::filesystem::path& yaml);
std::string topic_map_yaml(const TopicMap& map);  // the effective map, for export.json

struct BagExportOptions {
  TopicMap map;
  std::optional<double>
      capture_time_s;  // seconds after the bag's first message; empty = first frames
  bool capture = true, trace = true;
  bool overwrite = false;
  bool progress = true;
};

// Writes DIR/capture/ (scene folder), DIR/trace.csv, DIR/tcp_check.csv and DIR/export.json, all
// at once (staging folder). Returns export.json's text. InputError naming file, topic and message
// index for bad messages; InputError(bag, topic, ...) when a needed topic is absent or empty.
std::string export_bag(const std::filesystem::path& bag, const std::filesystem::path& out_dir,
                       const BagExportOptions& options);

}  // namespace tasc
