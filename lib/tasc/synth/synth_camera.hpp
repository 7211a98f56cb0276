#pragma once
// Calibrated pinhole cameras for generated scenes (world = FR3 base frame, z up, table top at
// z = 0 by default). Intrinsics: square pixels, fx = fy = 615 px at 640 px width (scaled with the
// width; about 55 degrees horizontal field of view, RealSense-like), principal point at the image
// centre ((W - 1) / 2, (H - 1) / 2), pixel centres at integer (u, v).
#include <Eigen/Core>
#include <string>

#include "tasc/core/math_constants.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct SynthCameraOptions {
  std::string view = "top";  // "top" or "oblique"
  int width_px = 640, height_px = 480;
  Eigen::Vector3d look_at_world{0.525, 0.0, 0.0};  // table centre of the placement region
  double distance_m = 1.0;                         // camera centre to look_at point
  double oblique_elevation_rad = kPi / 4.0;        // 45 degrees above the table
  double depth_scale = 10000.0;                    // raw depth units per metre (0.1 mm)
};

// `top`: the camera is distance_m straight above look_at, optical axis = -z, image up = world +x
// (the robot base is at the bottom edge of the image). `oblique`: the camera is in front of the
// table, opposite the robot (at +x from look_at), elevation above the table plane, looking at
// look_at; image right = world +y. Throws UsageError("--camera" / "--width"/"--height") on an
// unknown view or a size outside [8, 8192] px.
CameraModel make_synth_camera(const SynthCameraOptions& options);

}  // namespace tasc
