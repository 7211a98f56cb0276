#pragma once
// An object's 3-D box in the image (write_grounding_overlay draws it; declared here for its test).
#include <array>
#include <optional>
#include <utility>

#include <Eigen/Core>

#include "tasc/geometry/pose.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc::perception_detail {

// Corners nearer to the camera plane than this (or behind it) are not projected.
inline constexpr double kMinProjectedDepthM = 1e-3;

// The box's 8 corners: corner k = centre_world + sum_i s_i(k) extents_m(i) / 2 axes_world.col(i),
// s_i(k) = +1 when bit i of k is set, else -1.
using BoxCorners = std::array<std::optional<Eigen::Vector2d>, 8>;
// Each corner's pixel (u, v) through world_from_cam and the pinhole K (project_to_pixel), or
// nullopt when its camera-frame z is under kMinProjectedDepthM.
BoxCorners box_corners_px(const GroundedObject& g, const Pose& world_from_cam,
                          const CameraModel& camera);
// The box's 12 edges as corner pairs (i, j), i < j, differing in one bit.
const std::array<std::pair<int, int>, 12>& box_edges();

}  // namespace tasc::perception_detail
