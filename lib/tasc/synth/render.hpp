#pragma once
// RGB-D rendering of placed objects on a table by ray casting (CGAL AABB tree, in render.cpp).
// One ray per pixel through the pixel centre (integer u, v): direction in the camera frame
// ((u - cx) / fx, (v - cy) / fy, 1); depth = z of the first hit in the camera frame (metres).
// Shading: category colour, Lambert with one directional light plus ambient, hard shadows, a
// procedural wood texture on the table, a grey floor 0.74 m below the table top.
#include <cstdint>
#include <string>
#include <vector>

#include "tasc/scene/scene.hpp"
#include "tasc/synth/object_library.hpp"

namespace tasc {

struct SceneObject {
  std::string name;
  ObjectInstance object;
  Pose world_from_object = Pose::Identity();
};

struct RenderOptions {
  unsigned threads = 0;              // 0 = all cores; the images do not depend on it
  double table_height_m = 0.0;
  double table_x_min_m = -0.25, table_x_max_m = 1.25;  // table extent in world
  double table_y_min_m = -0.75, table_y_max_m = 0.75;
  double floor_below_table_m = 0.74;
};

struct RenderedView {
  RgbImage rgb;
  std::vector<double> depth_m;         // clean depth, row-major, 0 = no hit
  std::vector<std::uint16_t> labels;   // row-major, 0 = table/floor/nothing, i + 1 = objects[i]
};

// Throws InputError("<camera>", ...) when the camera has no world_from_cam or a bad size.
RenderedView render_view(const std::vector<SceneObject>& objects, const CameraModel& camera,
                         const RenderOptions& options);

}  // namespace tasc
