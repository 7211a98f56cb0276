// Camera readers: BOP scene_camera.json, plain intrinsics JSON, and a real capture's RGB-D pair.
#include "tasc/scene/camera_io.hpp"

#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/scene_checks.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace tasc {

using namespace scene_detail;

CameraModel read_bop_camera(const fs::path& path, int width_px, int height_px,
                            const std::string& image_id) {
  const std::string src = path.string();
  const Json j = read_json_file(path);
  if (!j.is_object() || j.empty())
    throw InputError(src, "/", "expected an object of per-image entries");
  std::string key = image_id;
  if (key.empty()) {
    long long best = 0;
    bool any = false;
    for (auto it = j.begin(); it != j.end(); ++it) {
      const auto n = parse_int(it.key());
      if (n && (!any || *n < best)) {
        best = *n;
        key = it.key();
        any = true;
      }
    }
    if (!any) throw InputError(src, "/", "no numeric image id");
  }
  const std::string w = "/" + key;
  const Json& e = require(j, key, src, "");
  if (!e.is_object()) throw InputError(src, w, "expected an object");
  CameraModel c;
  c.width_px = width_px;
  c.height_px = height_px;
  c.K = require_matrix(require(e, "cam_K", src, w), 3, 3, src, w + "/cam_K");
  const double mm_per_unit = require_number(e, "depth_scale", src, w);
  if (!(mm_per_unit > 0.0))
    throw InputError(src, w + "/depth_scale", "expected a positive number of mm per depth unit");
  c.depth_scale = 1000.0 / mm_per_unit;
  const bool has_r = e.contains("cam_R_w2c"), has_t = e.contains("cam_t_w2c");
  if (has_r != has_t)
    throw InputError(src, w + (has_r ? "/cam_t_w2c" : "/cam_R_w2c"),
                     "cam_R_w2c and cam_t_w2c come together");
  if (has_r) {
    const Eigen::Matrix3d R = require_matrix(e["cam_R_w2c"], 3, 3, src, w + "/cam_R_w2c");
    const Eigen::Vector3d t_mm = require_matrix(e["cam_t_w2c"], 3, 1, src, w + "/cam_t_w2c");
    // BOP stores rotations rounded to a few digits: accept 1e-4 and re-orthonormalise.
    if (!is_rotation(R, 1e-4)) throw InputError(src, w + "/cam_R_w2c", "not a rotation matrix");
    const Pose cam_from_world = make_pose(project_to_so3(R), t_mm / 1000.0);
    c.world_from_cam = cam_from_world.inverse();
  }
  check_camera(c, src, w);
  return c;
}

CameraModel read_plain_intrinsics(const fs::path& path) {
  const std::string src = path.string();
  const Json j = read_json_file(path);
  if (!j.is_object()) throw InputError(src, "/", "expected an object");
  auto one_of = [&](const char* a, const char* b) -> double {
    if (j.contains(a) && j.contains(b))
      throw InputError(src, std::string("/") + b,
                       std::string("give only one of ") + a + " and " + b);
    if (j.contains(b)) return require_number(j, b, src, "");
    return require_number(j, a, src, "");
  };
  auto one_of_int = [&](const char* a, const char* b) -> int {
    if (j.contains(a) && j.contains(b))
      throw InputError(src, std::string("/") + b,
                       std::string("give only one of ") + a + " and " + b);
    const char* k = j.contains(b) ? b : a;
    const long long v = require_int(j, k, src, "");
    if (v <= 0 || v > kMaxImageSidePx) {
      throw InputError(src, std::string("/") + k,
                       "expected 1.." + std::to_string(kMaxImageSidePx) + " px");
    }
    return static_cast<int>(v);
  };
  CameraModel c;
  c.width_px = one_of_int("width", "img_width");
  c.height_px = one_of_int("height", "img_height");
  c.K = Eigen::Matrix3d::Identity();
  c.K(0, 0) = require_number(j, "fx", src, "");
  c.K(1, 1) = require_number(j, "fy", src, "");
  c.K(0, 2) = one_of("cx", "x_offset");
  c.K(1, 2) = one_of("cy", "y_offset");
  if (j.contains("depth_scale") && j.contains("depth_unit_m")) {
    throw InputError(src, "/depth_unit_m", "give only one of depth_scale and depth_unit_m");
  }
  if (j.contains("depth_scale")) c.depth_scale = require_number(j, "depth_scale", src, "");
  if (j.contains("depth_unit_m")) {
    const double unit = require_number(j, "depth_unit_m", src, "");
    if (!(unit > 0.0))
      throw InputError(src, "/depth_unit_m", "expected a positive number of metres per unit");
    c.depth_scale = 1.0 / unit;
  }
  if (j.contains("world_from_cam")) {
    c.world_from_cam = exact_pose(require_matrix4(j["world_from_cam"], src, "/world_from_cam"), src,
                                  "/world_from_cam");
  }
  try {
    check_camera(c, src, "");
  } catch (const InputError& e) {
    // check_camera names fields as in scene.json; map them back to this file's keys.
    std::string f = e.field();
    if (f == "/K") f = "/fx, /fy, /cx, /cy";
    throw InputError(src, f, e.problem());
  }
  return c;
}

Scene load_capture(const fs::path& rgb_png, const fs::path& depth_png,
                   const fs::path& intrinsics_json) {
  Scene s;
  s.camera = read_plain_intrinsics(intrinsics_json);
  s.folder = rgb_png.parent_path();
  s.id = rgb_png.stem().string();
  s.rgb = read_png_rgb(rgb_png);
  check_size(s.rgb.width_px, s.rgb.height_px, s.camera, rgb_png.string(), "image size",
             intrinsics_json.string());
  s.depth = read_png_depth(depth_png);
  check_size(s.depth.width_px, s.depth.height_px, s.camera, depth_png.string(), "image size",
             intrinsics_json.string());
  s.depth.depth_scale = s.camera.depth_scale;
  return s;
}

}  // namespace tasc
