#include "tasc/synth/synth_camera.hpp"

#include <cmath>

#include "tasc/core/error.hpp"

namespace tasc {

CameraModel make_synth_camera(const SynthCameraOptions& options) {
  if (options.width_px < 8 || options.width_px > 8192)
    throw UsageError("--width", "expected an image width in [8, 8192] px, got " +
                                    std::to_string(options.width_px));
  if (options.height_px < 8 || options.height_px > 8192)
    throw UsageError("--height", "expected an image height in [8, 8192] px, got " +
                                     std::to_string(options.height_px));
  CameraModel cam;
  cam.width_px = options.width_px;
  cam.height_px = options.height_px;
  const double f = 615.0 / 640.0 * options.width_px;
  cam.K << f, 0.0, 0.5 * (options.width_px - 1), 0.0, f, 0.5 * (options.height_px - 1), 0.0, 0.0,
      1.0;
  cam.depth_scale = options.depth_scale;

  Eigen::Vector3d centre_world, z_cam, hint;  // hint: a world direction that points "image up"
  if (options.view == "top") {
    centre_world = options.look_at_world + options.distance_m * Eigen::Vector3d::UnitZ();
    z_cam = -Eigen::Vector3d::UnitZ();
    hint = Eigen::Vector3d::UnitX();
  } else if (options.view == "oblique") {
    const double e = options.oblique_elevation_rad;
    centre_world =
        options.look_at_world + options.distance_m * Eigen::Vector3d(std::cos(e), 0.0, std::sin(e));
    z_cam = (options.look_at_world - centre_world).normalized();
    hint = Eigen::Vector3d::UnitZ();
  } else {
    throw UsageError("--camera", "expected 'top' or 'oblique', got '" + options.view + "'");
  }
  // x right = z x up-hint, y down = z x x: a right-handed camera frame (x right, y down, z
  // forward).
  const Eigen::Vector3d x_cam = z_cam.cross(hint).normalized();
  const Eigen::Vector3d y_cam = z_cam.cross(x_cam);
  Eigen::Matrix3d R;
  R.col(0) = x_cam;
  R.col(1) = y_cam;
  R.col(2) = z_cam;
  cam.world_from_cam = make_pose(R, centre_world);
  return cam;
}

}  // namespace tasc
