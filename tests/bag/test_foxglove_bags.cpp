// Bags with images and robot state written by an independent real implementation (Foxglove's
// @mcap/core + @foxglove/rosmsg2-serialization, tests/bag/write_bag.mjs): what we decode must be
// exactly what was written (images byte for byte, doubles bit for bit), for zstd and lz4 chunks.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>

#include "bag/bag_test_support.hpp"
#include "tasc/bag/bag_export.hpp"
#include "tasc/bag/bag_reader.hpp"
#include "tasc/bag/ros_messages.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/trace/trace.hpp"

namespace fs = std::filesystem;
using tasc::test::Spec;

namespace {

constexpr std::int64_t kT0 = 1700000000LL * 1000000000LL + 123456789LL;
constexpr std::int64_t kTick = 50000000;  // 20 Hz
constexpr int kTicks = 25;
const char* kScene = TASC_SOURCE_DIR "/tests/data/synth/marker-mug-oblique";
const std::vector<std::string> kJoints = {"fr3_joint1", "fr3_joint2",       "fr3_joint3",
                                          "fr3_joint4", "fr3_joint5",       "fr3_joint6",
                                          "fr3_joint7", "fr3_finger_joint1"};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// What the bag holds, kept here to compare with what comes back.
struct Content {
  tasc::Scene scene;
  std::vector<std::vector<double>> joint_positions;  // per tick, kJoints order
  std::vector<std::vector<float>> joy_axes;
  std::vector<std::vector<std::int32_t>> joy_buttons;
  std::vector<tasc::Vector6d> twists;
  std::vector<Eigen::Quaterniond> tcp_q;
  std::vector<Eigen::Vector3d> tcp_p;
  std::vector<std::uint8_t> png;
};

Content make_content(const fs::path& tmp) {
  Content c;
  c.scene = tasc::load_scene(kScene);
  std::mt19937_64 rng(20);
  std::uniform_real_distribution<double> angle(-2.0, 2.0), axis(-1.0, 1.0);
  for (int k = 0; k < kTicks; ++k) {
    std::vector<double> q;
    for (std::size_t j = 0; j < kJoints.size(); ++j) q.push_back(angle(rng));
    c.joint_positions.push_back(q);
    c.joy_axes.push_back({static_cast<float>(axis(rng)), static_cast<float>(axis(rng)), 0.0f,
                          static_cast<float>(axis(rng)), static_cast<float>(axis(rng)), -1.0f});
    c.joy_buttons.push_back(
        {k == 5 || k == 6 ? 1 : 0, k == 15 ? 1 : 0});  // close pressed (held), open
    tasc::Vector6d v;
    for (int i = 0; i < 6; ++i) v(i) = axis(rng) * 0.1;
    c.twists.push_back(v);
    c.tcp_q.push_back(Eigen::Quaterniond(
        Eigen::AngleAxisd(angle(rng), Eigen::Vector3d(axis(rng), axis(rng), 1).normalized())));
    c.tcp_p.push_back({axis(rng), axis(rng), axis(rng)});
  }
  tasc::write_png_rgb(tmp / "color.png", c.scene.rgb);
  const std::string png = tasc::test::slurp(tmp / "color.png");
  c.png.assign(png.begin(), png.end());
  return c;
}

Spec image_json(std::int64_t t, const std::string& encoding, int w, int h, std::size_t bpp,
                const std::vector<std::uint8_t>& data) {
  return Spec{{"header", tasc::test::header_json(t, "camera_color_optical_frame")},
              {"height", h},
              {"width", w},
              {"encoding", encoding},
              {"is_bigendian", 0},
              {"step", w * bpp},
              {"data", tasc::test::bytes_json(data)}};
}

Spec make_spec(const Content& c, const std::string& compression) {
  Spec spec = tasc::test::new_spec(compression, 256 * 1024);
  const tasc::Scene& s = c.scene;
  const int w = s.rgb.width_px, h = s.rgb.height_px;
  const tasc::Pose& world_from_cam = *s.camera.world_from_cam;
  tasc::test::add_message(
      spec, "/tf_static", "tf2_msgs/msg/TFMessage", kT0,
      {{"transforms",
        Spec::array({tasc::test::transform_json(kT0, "fr3_link0", "camera_color_optical_frame",
                                                Eigen::Quaterniond(world_from_cam.linear()),
                                                world_from_cam.translation())})}});
  std::vector<std::uint8_t> bgr = s.rgb.rgb, depth16(s.depth.raw.size() * 2),
                            depth32(s.depth.raw.size() * 4);
  for (std::size_t i = 0; i < bgr.size(); i += 3) std::swap(bgr[i], bgr[i + 2]);
  std::memcpy(depth16.data(), s.depth.raw.data(), depth16.size());
  for (std::size_t i = 0; i < s.depth.raw.size(); ++i) {
    const float m = static_cast<float>(s.depth.raw[i] / s.depth.depth_scale);
    std::memcpy(depth32.data() + 4 * i, &m, 4);
  }
  Spec info{
      {"header", tasc::test::header_json(kT0, "camera_color_optical_frame")},
      {"height", h},
      {"width", w},
      {"distortion_model", "plumb_bob"},
      {"d", {0.0, 0.0, 0.0, 0.0, 0.0}},
      {"k", Spec::array()},
      {"r", {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}},
      {"p", Spec::array()},
      {"binning_x", 0},
      {"binning_y", 0},
      {"roi",
       {{"x_offset", 0}, {"y_offset", 0}, {"height", 0}, {"width", 0}, {"do_rectify", false}}}};
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) info["k"].push_back(s.camera.K(r, col));
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col) info["p"].push_back(col < 3 ? s.camera.K(r, col) : 0.0);
  tasc::test::add_message(spec, "/camera/aligned_depth_to_color/camera_info",
                          "sensor_msgs/msg/CameraInfo", kT0 + 1, info);
  tasc::test::add_message(spec, "/camera/color/image_raw", "sensor_msgs/msg/Image", kT0 + 2,
                          image_json(kT0 + 2, "rgb8", w, h, 3, s.rgb.rgb));
  tasc::test::add_message(spec, "/camera/color/image_bgr", "sensor_msgs/msg/Image", kT0 + 3,
                          image_json(kT0 + 3, "bgr8", w, h, 3, bgr));
  tasc::test::add_message(
      spec, "/camera/color/image_raw/compressed", "sensor_msgs/msg/CompressedImage", kT0 + 4,
      {{"header", tasc::test::header_json(kT0 + 4, "camera_color_optical_frame")},
       {"format", "png"},
       {"data", tasc::test::bytes_json(c.png)}});
  tasc::test::add_message(spec, "/camera/aligned_depth_to_color/image_raw", "sensor_msgs/msg/Image",
                          kT0 + 5, image_json(kT0 + 5, "16UC1", w, h, 2, depth16));
  tasc::test::add_message(spec, "/camera/depth/image_float", "sensor_msgs/msg/Image", kT0 + 6,
                          image_json(kT0 + 6, "32FC1", w, h, 4, depth32));
  // A type our decoder does not know: listed and skipped.
  tasc::test::add_message(spec, "/imu", "sensor_msgs/msg/Imu", kT0 + 7,
                          {{"header", tasc::test::header_json(kT0 + 7, "imu")},
                           {"orientation", tasc::test::quat_json(Eigen::Quaterniond::Identity())},
                           {"orientation_covariance", std::vector<double>(9, 0.0)},
                           {"angular_velocity", tasc::test::vec3_json(Eigen::Vector3d::Zero())},
                           {"angular_velocity_covariance", std::vector<double>(9, 0.0)},
                           {"linear_acceleration", tasc::test::vec3_json(Eigen::Vector3d::Zero())},
                           {"linear_acceleration_covariance", std::vector<double>(9, 0.0)}});
  for (int k = 0; k < kTicks; ++k) {
    const std::int64_t t = kT0 + 1000000 + k * kTick;
    tasc::test::add_message(spec, "/servo_node/delta_twist_cmds", "geometry_msgs/msg/TwistStamped",
                            t - 10,
                            {{"header", tasc::test::header_json(t, "fr3_link0")},
                             {"twist",
                              {{"linear", tasc::test::vec3_json(c.twists[k].head<3>())},
                               {"angular", tasc::test::vec3_json(c.twists[k].tail<3>())}}}});
    Spec axes = Spec::array();
    for (float a : c.joy_axes[k]) axes.push_back(static_cast<double>(a));
    tasc::test::add_message(spec, "/joy", "sensor_msgs/msg/Joy", t - 5,
                            {{"header", tasc::test::header_json(t, "joy")},
                             {"axes", axes},
                             {"buttons", c.joy_buttons[k]}});
    tasc::test::add_message(
        spec, "/tf", "tf2_msgs/msg/TFMessage", t - 1,
        {{"transforms", Spec::array({tasc::test::transform_json(t, "fr3_link0", "fr3_hand_tcp",
                                                                c.tcp_q[k], c.tcp_p[k])})}});
    tasc::test::add_message(spec, "/joint_states", "sensor_msgs/msg/JointState", t,
                            {{"header", tasc::test::header_json(t, "")},
                             {"name", kJoints},
                             {"position", c.joint_positions[k]},
                             {"velocity", std::vector<double>(kJoints.size(), 0.0)},
                             {"effort", Spec::array()}});
  }
  return spec;
}

class FoxgloveBag : public ::testing::TestWithParam<std::string> {};

TEST_P(FoxgloveBag, DecodesExactlyWhatWasWritten) {
  REQUIRE_NODE_WRITER();
  tasc::test::TempDir tmp;
  const Content c = make_content(tmp.path());
  const fs::path bag = tmp / "recording.mcap";
  ASSERT_EQ(tasc::test::write_bag_with_node(make_spec(c, GetParam()), bag), 0);

  std::map<std::string, int> seen;
  const tasc::Scene& s = c.scene;
  tasc::read_bag(bag, [&](const tasc::BagMessage& m) {
    const std::string& topic = m.topic->name;
    const int k = seen[topic]++;
    const std::string src = bag.string(), field = tasc::message_field(m);
    if (topic == "/imu") {
      EXPECT_FALSE(tasc::has_message_definition(m.topic->type));
      return;
    }
    const tasc::MsgValue v = tasc::decode_bag_message(m);
    if (topic == "/camera/color/image_raw") {
      const tasc::ImageMsg img = tasc::to_image(v);
      EXPECT_EQ(img.data, s.rgb.rgb);
      EXPECT_EQ(img.header.stamp_ns, kT0 + 2);
      EXPECT_EQ(img.header.frame_id, "camera_color_optical_frame");
      EXPECT_EQ(tasc::to_rgb_image(img, src, field).rgb, s.rgb.rgb);
    } else if (topic == "/camera/color/image_bgr") {
      EXPECT_EQ(tasc::to_rgb_image(tasc::to_image(v), src, field).rgb, s.rgb.rgb);
    } else if (topic == "/camera/color/image_raw/compressed") {
      const tasc::CompressedImageMsg ci = tasc::to_compressed_image(v);
      EXPECT_EQ(ci.data, c.png);
      EXPECT_EQ(tasc::to_rgb_image(ci, src, field).rgb, s.rgb.rgb);
    } else if (topic == "/camera/aligned_depth_to_color/image_raw") {
      EXPECT_EQ(tasc::to_depth_image(tasc::to_image(v), 1000.0, 1000.0, src, field).raw,
                s.depth.raw);
    } else if (topic == "/camera/depth/image_float") {
      // metres as float32, back to raw units: the 16-bit values survive (float error << 0.5 unit).
      EXPECT_EQ(
          tasc::to_depth_image(tasc::to_image(v), 1000.0, s.depth.depth_scale, src, field).raw,
          s.depth.raw);
    } else if (topic == "/camera/aligned_depth_to_color/camera_info") {
      const tasc::CameraInfoMsg info = tasc::to_camera_info(v);
      EXPECT_EQ(static_cast<int>(info.width), s.camera.width_px);
      for (int i = 0; i < 9; ++i)
        EXPECT_TRUE(same_bits(info.K(i / 3, i % 3), s.camera.K(i / 3, i % 3)));
      EXPECT_EQ(info.d, std::vector<double>(5, 0.0));
      EXPECT_EQ(info.distortion_model, "plumb_bob");
    } else if (topic == "/joint_states") {
      const tasc::JointStateMsg js = tasc::to_joint_state(v);
      EXPECT_EQ(js.name, kJoints);
      ASSERT_EQ(js.position.size(), kJoints.size());
      for (std::size_t j = 0; j < kJoints.size(); ++j)
        EXPECT_TRUE(same_bits(js.position[j], c.joint_positions[k][j]));
      EXPECT_TRUE(js.effort.empty());
      EXPECT_EQ(js.header.stamp_ns, kT0 + 1000000 + k * kTick);
    } else if (topic == "/joy") {
      const tasc::JoyMsg joy = tasc::to_joy(v);
      EXPECT_EQ(joy.axes, c.joy_axes[k]);
      EXPECT_EQ(joy.buttons, c.joy_buttons[k]);
    } else if (topic == "/servo_node/delta_twist_cmds") {
      const tasc::TwistStampedMsg t = tasc::to_twist_stamped(v);
      for (int i = 0; i < 3; ++i) {
        EXPECT_TRUE(same_bits(t.linear(i), c.twists[k](i)));
        EXPECT_TRUE(same_bits(t.angular(i), c.twists[k](3 + i)));
      }
      EXPECT_EQ(t.header.frame_id, "fr3_link0");
    } else if (topic == "/tf") {
      const auto tf = tasc::to_tf_message(v);
      ASSERT_EQ(tf.size(), 1u);
      EXPECT_EQ(tf[0].child_frame_id, "fr3_hand_tcp");
      EXPECT_TRUE(tf[0].rotation.coeffs() == c.tcp_q[k].coeffs());
      EXPECT_TRUE(tf[0].translation == c.tcp_p[k]);
    }
  });
  EXPECT_EQ(seen["/joint_states"], kTicks);
  EXPECT_EQ(seen["/joy"], kTicks);
  EXPECT_EQ(seen["/tf"], kTicks);
  EXPECT_EQ(seen["/tf_static"], 1);
  EXPECT_EQ(seen["/imu"], 1);
  EXPECT_EQ(seen.size(), 12u);

  const tasc::BagInfo info = tasc::read_bag_info(bag);
  EXPECT_EQ(info.messages, 8u + 4u * kTicks);
  for (const tasc::BagTopicInfo& t : info.topics)
    EXPECT_EQ(t.decodable, t.topic.name != "/imu") << t.topic.name;
}

TEST_P(FoxgloveBag, ExportsTheCaptureAndTheTrace) {
  REQUIRE_NODE_WRITER();
  tasc::test::TempDir tmp;
  const Content c = make_content(tmp.path());
  const fs::path bag = tmp / "recording.mcap";
  ASSERT_EQ(tasc::test::write_bag_with_node(make_spec(c, GetParam()), bag), 0);
  tasc::BagExportOptions o;
  o.progress = false;
  const std::string summary = tasc::export_bag(bag, tmp / "out", o);
  EXPECT_NE(summary.find("\"/imu\""), std::string::npos) << summary;  // listed as skipped

  const tasc::Scene capture = tasc::load_scene(tmp / "out" / "capture");
  EXPECT_EQ(capture.rgb.rgb, c.scene.rgb.rgb);
  EXPECT_EQ(capture.depth.raw, c.scene.depth.raw);
  EXPECT_EQ(capture.camera.K, c.scene.camera.K);
  ASSERT_TRUE(capture.camera.world_from_cam.has_value());
  // Through a quaternion and back: equal to rounding.
  EXPECT_LT((capture.camera.world_from_cam->matrix() - c.scene.camera.world_from_cam->matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);

  const tasc::Trace trace = tasc::read_trace_csv(tmp / "out" / "trace.csv");
  ASSERT_EQ(trace.ticks.size(), static_cast<std::size_t>(kTicks));
  for (int k = 0; k < kTicks; ++k) {
    const tasc::TraceTick& t = trace.ticks[k];
    EXPECT_DOUBLE_EQ(t.t_s, k * 0.05);
    for (int j = 0; j < 7; ++j) EXPECT_TRUE(same_bits(t.q_rad(j), c.joint_positions[k][j]));
    // Command source auto = the twist topic; base frame, so the values unchanged.
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(same_bits(t.user_lin_mps(i), c.twists[k](i)));
      EXPECT_TRUE(same_bits(t.user_rot_radps(i), c.twists[k](3 + i)));
    }
    // Joy button 0 pressed on ticks 5 and 6 (held): one close at 5; button 1 on 15: open.
    const tasc::GripperCommand expected = k == 5    ? tasc::GripperCommand::kClose
                                          : k == 15 ? tasc::GripperCommand::kOpen
                                                    : tasc::GripperCommand::kNone;
    EXPECT_EQ(t.gripper, expected) << k;
  }
  // tcp_check.csv holds the TF pose as written.
  const std::string check = tasc::test::slurp(tmp / "out" / "tcp_check.csv");
  EXPECT_EQ(tasc::test::count_lines(check), kTicks + 1);

  // command: joy, through the documented default mapping (docs/formats.md, "Command mapping"):
  // vx = 0.1 axes[1], vy = 0.1 axes[0], vz = 0.1 axes[4], wx = wy = 0, wz = 0.5 axes[3].
  tasc::BagExportOptions joy = o;
  joy.capture = false;
  joy.map.command = tasc::CommandSource::kJoy;
  tasc::export_bag(bag, tmp / "out_joy", joy);
  const tasc::Trace joy_trace = tasc::read_trace_csv(tmp / "out_joy" / "trace.csv");
  for (int k = 0; k < kTicks; ++k) {
    std::vector<double> a(c.joy_axes[k].begin(), c.joy_axes[k].end());
    const tasc::TraceTick& t = joy_trace.ticks[k];
    EXPECT_EQ(t.user_lin_mps, Eigen::Vector3d(0.1 * a[1], 0.1 * a[0], 0.1 * a[4])) << k;
    EXPECT_EQ(t.user_rot_radps, Eigen::Vector3d(0.0, 0.0, 0.5 * a[3])) << k;
  }

  // tcp_pose: tf puts the TF pose into the trace, exactly.
  o.map.tcp_pose = tasc::TcpSource::kTf;
  o.capture = false;
  tasc::export_bag(bag, tmp / "out_tf", o);
  const tasc::Trace tf_trace = tasc::read_trace_csv(tmp / "out_tf" / "trace.csv");
  for (int k = 0; k < kTicks; ++k) {
    EXPECT_TRUE(tf_trace.ticks[k].eef_p_world == c.tcp_p[k]);
    EXPECT_TRUE(tf_trace.ticks[k].eef_q_world.coeffs() == c.tcp_q[k].coeffs());
  }
}

INSTANTIATE_TEST_SUITE_P(Compression, FoxgloveBag, ::testing::Values("zstd", "lz4", "none"));

}  // namespace

namespace {

TEST(MultiFileBag, FilesAreReadInMetadataOrderAsOneStream) {
  REQUIRE_NODE_WRITER();
  tasc::test::TempDir tmp;
  // Two files of 10 joint states each, listed in metadata.yaml: one stream in the listed order,
  // message indices continuing across the files.
  for (int f = 0; f < 2; ++f) {
    Spec spec = tasc::test::new_spec("zstd");
    for (int k = 0; k < 10; ++k) {
      const int i = 10 * f + k;
      const std::int64_t t = kT0 + i * kTick;
      std::vector<double> q(7, 0.01 * i);
      tasc::test::add_message(
          spec, "/joint_states", "sensor_msgs/msg/JointState", t,
          {{"header", tasc::test::header_json(t, "")},
           {"name", std::vector<std::string>(kJoints.begin(), kJoints.begin() + 7)},
           {"position", q},
           {"velocity", Spec::array()},
           {"effort", Spec::array()}});
    }
    ASSERT_EQ(tasc::test::write_bag_with_node(
                  spec, tmp / "bag" / ("part_" + std::to_string(f) + ".mcap")),
              0);
  }
  tasc::test::spit(
      tmp / "bag" / "metadata.yaml",
      "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n"
      "  relative_file_paths:\n    - part_0.mcap\n    - part_1.mcap\n"
      "  topics_with_message_count:\n    - topic_metadata:\n        name: /joint_states\n"
      "        type: sensor_msgs/msg/JointState\n        serialization_format: cdr\n      "
      "message_count: 20\n"
      "  compression_format: \"\"\n  compression_mode: \"\"\n");
  std::vector<std::uint64_t> indices;
  std::vector<double> q1;
  tasc::read_bag(tmp / "bag", [&](const tasc::BagMessage& m) {
    indices.push_back(m.index);
    q1.push_back(tasc::to_joint_state(tasc::decode_bag_message(m)).position[0]);
  });
  ASSERT_EQ(indices.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(indices[i], i);
    EXPECT_EQ(q1[i], 0.01 * static_cast<double>(i));
  }
  const tasc::BagInfo info = tasc::read_bag_info(tmp / "bag");
  EXPECT_EQ(info.files.files.size(), 2u);
  ASSERT_EQ(info.topics.size(), 1u);
  EXPECT_EQ(info.topics[0].count, 20u);
}

}  // namespace

namespace {

TEST(CaptureTime, ExportTakesTheFramesNearestTheChosenTime) {
  REQUIRE_NODE_WRITER();
  tasc::test::TempDir tmp;
  const int w = 4, h = 2;
  Spec spec = tasc::test::new_spec("lz4");
  const std::int64_t s = 1000000000LL;
  Spec info{
      {"header", tasc::test::header_json(kT0, "cam")},
      {"height", h},
      {"width", w},
      {"distortion_model", "plumb_bob"},
      {"d", Spec::array()},
      {"k", {3.0, 0.0, 2.0, 0.0, 3.0, 1.0, 0.0, 0.0, 1.0}},
      {"r", std::vector<double>(9, 0.0)},
      {"p", std::vector<double>(12, 0.0)},
      {"binning_x", 0},
      {"binning_y", 0},
      {"roi",
       {{"x_offset", 0}, {"y_offset", 0}, {"height", 0}, {"width", 0}, {"do_rectify", false}}}};
  tasc::test::add_message(spec, "/camera/aligned_depth_to_color/camera_info",
                          "sensor_msgs/msg/CameraInfo", kT0, info);
  for (int k = 0; k < 3; ++k) {
    // Frame k: every colour byte = 10 k + 1, every depth value = 1000 (k + 1) (= k + 1 metres).
    const std::vector<std::uint8_t> rgb(w * h * 3, static_cast<std::uint8_t>(10 * k + 1));
    std::vector<std::uint8_t> depth;
    for (int i = 0; i < w * h; ++i)
      depth.push_back(static_cast<std::uint8_t>((1000 * (k + 1)) & 255)),
          depth.push_back(static_cast<std::uint8_t>((1000 * (k + 1)) >> 8));
    tasc::test::add_message(spec, "/camera/color/image_raw", "sensor_msgs/msg/Image", kT0 + k * s,
                            image_json(kT0 + k * s, "rgb8", w, h, 3, rgb));
    const std::int64_t td = kT0 + k * s + s / 10;
    tasc::test::add_message(spec, "/camera/aligned_depth_to_color/image_raw",
                            "sensor_msgs/msg/Image", td, image_json(td, "16UC1", w, h, 2, depth));
  }
  ASSERT_EQ(tasc::test::write_bag_with_node(spec, tmp / "frames.mcap"), 0);
  tasc::BagExportOptions o;
  o.progress = false;
  o.trace = false;
  o.capture_time_s = 1.2;  // colour frame 1 (0.2 s away), depth frame 1 (0.1 s away)
  tasc::export_bag(tmp / "frames.mcap", tmp / "at", o);
  const tasc::Scene at = tasc::load_scene(tmp / "at" / "capture");
  EXPECT_EQ(at.rgb.rgb[0], 11);
  EXPECT_EQ(at.depth.raw[0], 2000);
  EXPECT_FALSE(at.camera.world_from_cam.has_value());  // no TF in this bag
  EXPECT_EQ(at.camera.K(0, 2), 2.0);
  o.capture_time_s = 2.5;  // past the last frames: the last ones
  tasc::export_bag(tmp / "frames.mcap", tmp / "late", o);
  EXPECT_EQ(tasc::load_scene(tmp / "late" / "capture").rgb.rgb[0], 21);
  o.capture_time_s.reset();  // the first colour frame, the depth nearest it
  tasc::export_bag(tmp / "frames.mcap", tmp / "first", o);
  const tasc::Scene first = tasc::load_scene(tmp / "first" / "capture");
  EXPECT_EQ(first.rgb.rgb[0], 1);
  EXPECT_EQ(first.depth.raw[0], 1000);
}

}  // namespace
