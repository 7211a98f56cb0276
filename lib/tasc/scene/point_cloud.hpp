#pragma once
// Depth image -> 3-D points, with the camera model exactly as given.
//
// Convention (docs/formats.md, "Point clouds"): pixel centres are at integer (u, v), u to the right
// (column), v down (row), (0, 0) the centre of the top-left pixel. A pixel with depth z (metres,
// along the optical axis) back-projects to the camera-frame point
//     y = (v - cy) z / fy,   x = (u - cx - s y / z) z / fx   (s = K[0][1], usually 0)
// i.e. p_cam = z K^-1 [u, v, 1]^T; with s = 0 that is x = (u - cx) z / fx.
// Camera frame: x right, y down, z forward, metres. World frame: p_world = world_from_cam * p_cam.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tasc/geometry/pose.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct PointCloud {
  // One column per point, metres, in the frame named by `frame` ("cam" or "world").
  Eigen::Matrix3Xd points;
  // Pixel of each point as v * width + u (organized: column i is pixel i).
  std::vector<std::uint32_t> pixel_index;
  // R,G,B of each point (same columns as `points`), or empty when no colour was asked for.
  Eigen::Matrix<std::uint8_t, 3, Eigen::Dynamic> rgb;
  // Organized clouds have width_px * height_px columns, invalid pixels as NaN points.
  bool organized = false;
  int width_px = 0, height_px = 0;  // image size the cloud came from
  std::string frame = "cam";

  std::size_t size() const { return static_cast<std::size_t>(points.cols()); }
  bool has_rgb() const { return rgb.cols() > 0; }
};

enum class CloudFrame { kCamera, kWorld };

struct DepthToCloudOptions {
  // A pixel is invalid (dropped, or NaN when organized) when its raw value is 0, or its depth z
  // lies below min_depth_m or beyond max_depth_m (z along the optical axis, not the ray length).
  double min_depth_m = 0.0;   // exclusive of readings < min_depth_m
  double max_depth_m = 10.0;  // readings > max_depth_m are dropped
  bool organized = false;     // keep the image grid (width * height points, NaN = invalid)
  bool with_rgb = true;       // attach colours when an RGB image of the same size is given
  CloudFrame frame = CloudFrame::kCamera;
};

// The camera-frame point of pixel (u, v) at depth z_m (metres); exact use of K as above.
Eigen::Vector3d back_project(const CameraModel& camera, double u_px, double v_px, double z_m);
// The pixel (u, v) of a camera-frame point (z > 0): [u, v] = (K p / p.z).head(2).
Eigen::Vector2d project_to_pixel(const CameraModel& camera, const Eigen::Vector3d& p_cam);

// Back-projects every pixel of `depth` (metres = raw / depth.depth_scale). `rgb` may be null.
// Throws InputError("<depth>", ...) when the image sizes disagree with the camera, options are
// inconsistent (min > max, NaN), or the world frame is asked for without camera.world_from_cam.
PointCloud depth_to_cloud(const DepthImage& depth, const CameraModel& camera, const RgbImage* rgb,
                          const DepthToCloudOptions& options = {});
// The scene's own depth, camera and colours.
PointCloud depth_to_cloud(const Scene& scene, const DepthToCloudOptions& options = {});

// Applies b_from_a to every point (NaN points stay NaN); `frame` becomes new_frame.
PointCloud transform_cloud(const PointCloud& cloud, const Pose& b_from_a,
                           const std::string& new_frame);

// Number of valid depth pixels and their depth range (metres) under the same rules.
struct DepthStats {
  std::size_t valid_px = 0;
  double min_depth_m = 0.0, max_depth_m = 0.0;  // 0 when no pixel is valid
};
DepthStats depth_stats(const DepthImage& depth, const DepthToCloudOptions& options = {});

// Binary little-endian PLY (x, y, z as float32 metres; red, green, blue as uint8 when present),
// written through a temporary sibling and renamed into place. Organized clouds are written the
// way PCL stores them: valid points as vertices plus a `range_grid` element with one entry per
// pixel (its vertex index, or none) and obj_info num_cols/num_rows. OutputError on failure.
void write_ply(const PointCloud& cloud, const std::filesystem::path& path);

}  // namespace tasc
