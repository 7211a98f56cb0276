#pragma once
// Axis-overlay images (TASC paper Sec. III-D): for a candidate pair, a top view (world x-y,
// looking down) and a front view (world x-z, looking along +y) of both objects' points with their
// canonical axes drawn as arrows, axis 0 red, 1 green, 2 blue, each labelled with its number.
// They are what the constraint prompt shows the VLM and what a person checks.
#include <Eigen/Core>
#include <string>

namespace tasc {

struct OverlayObject {
  std::string name;
  Eigen::Matrix3Xd points_world;  // may be empty (then only the axes are drawn)
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes_world = Eigen::Matrix3d::Identity();  // columns = axes 0, 1, 2
  Eigen::Vector3d extents_m = Eigen::Vector3d::Constant(0.05);
};

struct AxisOverlayOptions {
  int panel_px = 480;      // each of the two panels is panel_px x panel_px
  int max_points = 20000;  // per object; evenly strided beyond that
  double margin = 0.15;    // fraction of the panel kept free around the content
};

// Both panels side by side (top | front) as an 8-bit RGB PNG, returned as the encoded bytes.
// Deterministic: the same input gives the same bytes.
std::string render_axis_overlay_png(const OverlayObject& actor, const OverlayObject& target,
                                    const AxisOverlayOptions& options = {});

}  // namespace tasc
