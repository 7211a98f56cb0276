#pragma once
// RGB-D rendering of placed objects on a table by ray casting (CGAL AABB tree, in render.cpp).
// One ray per pixel through the pixel centre (integer u, v): direction in the camera frame
// ((u - cx) / fx, (v - cy) / fy, 1); depth = z of the first hit in the camera frame (metres).
// Shading: category colour, Lambert with one directional light plus ambient, hard shadows, a
// procedural wood texture on the table (optionally a slab with visible sides), a floor below the
// table top (plain grey, or a textured carpet).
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

// The floor's look: a uniform grey (the default) or a carpet (speckled fibres and blotches: the
// texture that real captures of low tables show below the table).
enum class FloorLook { plain, carpet };
std::string to_string(FloorLook look);
// Throws UsageError(field, ...) for anything but "plain" / "carpet".
FloorLook floor_look_from_string(const std::string& text, const std::string& field);

// The table (a wooden box whose top is at RenderOptions::table_height_m) and the floor below it.
// The defaults are the table that fills the view of every camera of the original datasets.
struct TableOptions {
  double x_min_m = -0.25, x_max_m = 1.25;  // table extent in world
  double y_min_m = -0.75, y_max_m = 0.75;
  double thickness_m = 0.0;           // 0 = only the top plane; > 0: the slab's sides are seen
  double floor_below_table_m = 0.74;  // floor plane this far below the table top
  FloorLook floor = FloorLook::plain;
  bool operator==(const TableOptions& o) const {
    return x_min_m == o.x_min_m && x_max_m == o.x_max_m && y_min_m == o.y_min_m &&
           y_max_m == o.y_max_m && thickness_m == o.thickness_m &&
           floor_below_table_m == o.floor_below_table_m && floor == o.floor;
  }
};

struct RenderOptions {
  unsigned threads = 0;  // 0 = all cores; the images do not depend on it
  double table_height_m = 0.0;
  TableOptions table;
};

struct RenderedView {
  RgbImage rgb;
  std::vector<double> depth_m;        // clean depth, row-major, 0 = no hit
  std::vector<std::uint16_t> labels;  // row-major, 0 = table/floor/nothing, i + 1 = objects[i]
};

// Throws InputError("<camera>", ...) when the camera has no world_from_cam or a bad size.
RenderedView render_view(const std::vector<SceneObject>& objects, const CameraModel& camera,
                         const RenderOptions& options);

}  // namespace tasc
