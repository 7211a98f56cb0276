// End to end: one of our closed-loop trials (tasc replay) and its scene, written into an MCAP bag
// by Foxglove's writer as a real rig would record them (RealSense topics, MoveIt Servo twists,
// Joy buttons for the gripper, JointState, TF), come back through `tasc bag export` as the same
// trace (within 1e-9) and a capture whose graph is the original scene's; replay --trace and infer
// run on the exported trace.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "bag/bag_test_support.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/trace/trace.hpp"

namespace fs = std::filesystem;
using tasc::test::run_tasc;
using tasc::test::Spec;

namespace {

const std::string kData = TASC_SOURCE_DIR "/tests/data/synth";
const std::string kSceneName = "marker-mug-oblique";
constexpr std::int64_t kT0 = 1765000000LL * 1000000000LL;
const std::vector<std::string> kJoints = {"fr3_joint1", "fr3_joint2", "fr3_joint3", "fr3_joint4",
                                          "fr3_joint5", "fr3_joint6", "fr3_joint7"};

std::int64_t stamp_of(double t_s) {
  return kT0 + static_cast<std::int64_t>(std::llround(t_s * 1e9));
}

Spec trial_spec(const tasc::Scene& s, const Eigen::Quaterniond& q_cam, const tasc::Trace& trace) {
  Spec spec = tasc::test::new_spec("zstd");
  const int w = s.rgb.width_px, h = s.rgb.height_px;
  const tasc::Pose& world_from_cam = *s.camera.world_from_cam;
  tasc::test::add_message(
      spec, "/tf_static", "tf2_msgs/msg/TFMessage", kT0,
      {{"transforms",
        Spec::array({tasc::test::transform_json(kT0, "fr3_link0", "camera_color_optical_frame",
                                                q_cam, world_from_cam.translation())})}});
  Spec info{
      {"header", tasc::test::header_json(kT0, "camera_color_optical_frame")},
      {"height", h},
      {"width", w},
      {"distortion_model", "plumb_bob"},
      {"d", {0.0, 0.0, 0.0, 0.0, 0.0}},
      {"k", Spec::array()},
      {"r", {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}},
      {"p", std::vector<double>(12, 0.0)},
      {"binning_x", 0},
      {"binning_y", 0},
      {"roi",
       {{"x_offset", 0}, {"y_offset", 0}, {"height", 0}, {"width", 0}, {"do_rectify", false}}}};
  for (int i = 0; i < 9; ++i) info["k"].push_back(s.camera.K(i / 3, i % 3));
  tasc::test::add_message(spec, "/camera/aligned_depth_to_color/camera_info",
                          "sensor_msgs/msg/CameraInfo", kT0, info);
  std::vector<std::uint8_t> depth(s.depth.raw.size() * 2);
  std::memcpy(depth.data(), s.depth.raw.data(), depth.size());
  auto image = [&](const std::string& enc, std::size_t bpp, const std::vector<std::uint8_t>& data) {
    return Spec{{"header", tasc::test::header_json(kT0, "camera_color_optical_frame")},
                {"height", h},
                {"width", w},
                {"encoding", enc},
                {"is_bigendian", 0},
                {"step", w * bpp},
                {"data", tasc::test::bytes_json(data)}};
  };
  tasc::test::add_message(spec, "/camera/color/image_raw", "sensor_msgs/msg/Image", kT0,
                          image("rgb8", 3, s.rgb.rgb));
  tasc::test::add_message(spec, "/camera/aligned_depth_to_color/image_raw", "sensor_msgs/msg/Image",
                          kT0, image("16UC1", 2, depth));
  for (const tasc::TraceTick& t : trace.ticks) {
    const std::int64_t ns = stamp_of(t.t_s);
    tasc::test::add_message(spec, "/servo_node/delta_twist_cmds", "geometry_msgs/msg/TwistStamped",
                            ns,
                            {{"header", tasc::test::header_json(ns, "fr3_link0")},
                             {"twist",
                              {{"linear", tasc::test::vec3_json(t.user_lin_mps)},
                               {"angular", tasc::test::vec3_json(t.user_rot_radps)}}}});
    const int close = t.gripper == tasc::GripperCommand::kClose,
              open = t.gripper == tasc::GripperCommand::kOpen;
    tasc::test::add_message(spec, "/joy", "sensor_msgs/msg/Joy", ns,
                            {{"header", tasc::test::header_json(ns, "joy")},
                             {"axes", std::vector<double>(6, 0.0)},
                             {"buttons", {close, open}}});
    tasc::test::add_message(
        spec, "/tf", "tf2_msgs/msg/TFMessage", ns,
        {{"transforms", Spec::array({tasc::test::transform_json(ns, "fr3_link0", "fr3_hand_tcp",
                                                                t.eef_q_world, t.eef_p_world)})}});
    std::vector<double> q(t.q_rad.data(), t.q_rad.data() + 7);
    tasc::test::add_message(spec, "/joint_states", "sensor_msgs/msg/JointState", ns,
                            {{"header", tasc::test::header_json(ns, "")},
                             {"name", kJoints},
                             {"position", q},
                             {"velocity", Spec::array()},
                             {"effort", Spec::array()}});
  }
  return spec;
}

fs::path only_file(const fs::path& dir) {
  fs::path f;
  for (const auto& e : fs::directory_iterator(dir)) f = e.path();
  return f;
}

}  // namespace

TEST(BagEndToEnd, ClosedLoopTrialComesBackThroughBagExport) {
  REQUIRE_NODE_WRITER();
  tasc::test::TempDir tmp;
  const auto study =
      run_tasc({"replay", "--dataset", kData, "--users", "1", "--methods", "tasc", "--tasks",
                "marker-mug", "--traces", "--out", (tmp / "study").string()});
  ASSERT_EQ(study.exit_code, 0) << study.err;
  const fs::path trace_file = only_file(tmp / "study" / "traces");
  const tasc::Trace original = tasc::read_trace_csv(trace_file);
  // A bag holds the camera pose as a TF quaternion: the original scene's pose is stated that way
  // (make_pose of the quaternion written), so that the two graphs can be compared byte for byte.
  tasc::Scene scene = tasc::load_scene(kData + "/" + kSceneName);
  const Eigen::Quaterniond q_cam(scene.camera.world_from_cam->linear());
  scene.camera.world_from_cam = tasc::make_pose(q_cam, scene.camera.world_from_cam->translation());
  tasc::write_scene(scene, tmp / "original" / kSceneName);
  ASSERT_GT(original.ticks.size(), 10u);
  ASSERT_DOUBLE_EQ(original.ticks.front().t_s, 0.0);

  const fs::path bag = tmp / "trial.mcap";
  ASSERT_EQ(tasc::test::write_bag_with_node(trial_spec(scene, q_cam, original), bag), 0);
  // Our synthetic depth is 1/10 mm (scene.json depth_scale); a RealSense publishes mm (the
  // default).
  tasc::test::spit(tmp / "topics.yaml",
                   "depth_scale_16u: " + std::to_string(scene.camera.depth_scale) + "\n");
  const auto ex = run_tasc({"bag", "export", bag.string(), "--out", (tmp / "export").string(),
                            "--topics", (tmp / "topics.yaml").string()});
  ASSERT_EQ(ex.exit_code, 0) << ex.err;

  // The trace: what a bag carries (time, command, gripper, q, TCP pose) equals the original.
  const tasc::Trace back = tasc::read_trace_csv(tmp / "export" / "trace.csv");
  ASSERT_EQ(back.ticks.size(), original.ticks.size());
  double d_t = 0, d_lin = 0, d_rot = 0, d_q = 0, d_p = 0, d_quat = 0;
  int grips = 0;
  for (std::size_t k = 0; k < back.ticks.size(); ++k) {
    const tasc::TraceTick &a = original.ticks[k], &b = back.ticks[k];
    d_t = std::max(d_t, std::abs(a.t_s - b.t_s));
    d_lin = std::max(d_lin, (a.user_lin_mps - b.user_lin_mps).cwiseAbs().maxCoeff());
    d_rot = std::max(d_rot, (a.user_rot_radps - b.user_rot_radps).cwiseAbs().maxCoeff());
    d_q = std::max(d_q, (a.q_rad - b.q_rad).cwiseAbs().maxCoeff());
    d_p = std::max(d_p, (a.eef_p_world - b.eef_p_world).cwiseAbs().maxCoeff());
    // q and -q are one orientation: near w = 0 the sign of a matrix-to-quaternion conversion
    // flips with the last bit of FK, so the trace's TCP (FK of the exported q) is compared up to
    // sign.
    d_quat = std::max(
        d_quat, std::min((a.eef_q_world.coeffs() - b.eef_q_world.coeffs()).cwiseAbs().maxCoeff(),
                         (a.eef_q_world.coeffs() + b.eef_q_world.coeffs()).cwiseAbs().maxCoeff()));
    EXPECT_EQ(a.gripper, b.gripper) << "tick " << k;
    grips += a.gripper != tasc::GripperCommand::kNone;
  }
  EXPECT_LE(d_t, 1e-9);
  EXPECT_LE(d_lin, 1e-9);
  EXPECT_LE(d_rot, 1e-9);
  EXPECT_LE(d_q, 1e-9);
  EXPECT_LE(d_p, 1e-9);
  EXPECT_LE(d_quat, 1e-9);
  EXPECT_GT(grips, 0);  // the trial grasps: the Joy mapping is exercised
  // TF (as recorded) and FK (of the recorded joints) agree: the trial's TCP is FK of its q.
  EXPECT_NE(ex.out.find("\"tf_vs_fk_max_position_m\""), std::string::npos) << ex.out;

  // replay --trace and infer run on the exported trace.
  const auto graph = run_tasc({"build-graph", "--scene", (tmp / "original" / kSceneName).string(),
                               "--vlm", "oracle", "--out", (tmp / "graph_original").string()});
  ASSERT_EQ(graph.exit_code, 0) << graph.err;
  const auto rep =
      run_tasc({"replay", "--trace", (tmp / "export" / "trace.csv").string(), "--scene",
                kData + "/" + kSceneName, "--method", "tasc", "--out", (tmp / "open").string()});
  EXPECT_EQ(rep.exit_code, 0) << rep.err;
  const auto inf = run_tasc(
      {"infer", "--graph", (tmp / "graph_original" / kSceneName / "graph.json").string(), "--trace",
       (tmp / "export" / "trace.csv").string(), "--out", (tmp / "infer").string()});
  EXPECT_EQ(inf.exit_code, 0) << inf.err;
  EXPECT_TRUE(fs::exists(tmp / "infer" / "posterior.csv"));

  // The capture: with the original's ground truth and masks added (a bag carries neither), the
  // oracle graph is the original scene's.
  tasc::Scene capture = tasc::load_scene(tmp / "export" / "capture");
  EXPECT_EQ(capture.rgb.rgb, scene.rgb.rgb);
  EXPECT_EQ(capture.depth.raw, scene.depth.raw);
  capture.id = scene.id;
  capture.truth = scene.truth;
  capture.masks = scene.masks;
  capture.generator = scene.generator;
  tasc::write_scene(capture, tmp / "capture_with_truth" / kSceneName);
  const auto graph2 =
      run_tasc({"build-graph", "--scene", (tmp / "capture_with_truth" / kSceneName).string(),
                "--vlm", "oracle", "--out", (tmp / "graph_capture").string()});
  ASSERT_EQ(graph2.exit_code, 0) << graph2.err;
  EXPECT_EQ(tasc::test::slurp(tmp / "graph_capture" / kSceneName / "graph.json"),
            tasc::test::slurp(tmp / "graph_original" / kSceneName / "graph.json"));
  EXPECT_EQ(tasc::test::slurp(tmp / "graph_capture" / "relations.csv"),
            tasc::test::slurp(tmp / "graph_original" / "relations.csv"));
}
