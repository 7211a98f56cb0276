#pragma once
// A small valid scene (32 x 24 px) built in memory, from which the tests derive broken variants.
#include <cmath>
#include <cstdint>

#include "tasc/geometry/so3.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc::test {

inline Scene make_valid_scene() {
  Scene s;
  s.id = "fixture";
  CameraModel& c = s.camera;
  c.width_px = 32;
  c.height_px = 24;
  c.K << 30.0, 0.0, 15.5, 0.0, 31.0, 11.25, 0.0, 0.0, 1.0;
  c.depth_scale = 1000.0;
  Pose world_from_cam = Pose::Identity();
  world_from_cam.linear() = so3_exp(Eigen::Vector3d(2.9, 0.3, -0.2));
  world_from_cam.translation() = Eigen::Vector3d(0.4, -0.1, 1.6);
  c.world_from_cam = world_from_cam;

  s.rgb.width_px = s.depth.width_px = 32;
  s.rgb.height_px = s.depth.height_px = 24;
  s.depth.depth_scale = 1000.0;
  for (int v = 0; v < 24; ++v) {
    for (int u = 0; u < 32; ++u) {
      s.rgb.rgb.push_back(static_cast<std::uint8_t>(8 * u));
      s.rgb.rgb.push_back(static_cast<std::uint8_t>(10 * v));
      s.rgb.rgb.push_back(static_cast<std::uint8_t>((u * v) % 256));
      // Depth 0.8..1.1 m with a hole in the corner.
      s.depth.raw.push_back(u < 3 && v < 2 ? 0 : static_cast<std::uint16_t>(800 + 7 * u + 3 * v));
    }
  }

  SceneTruth t;
  t.table_height_m = 0.75;
  t.task = "mug-plate";
  ObjectTruth mug;
  mug.name = "mug";
  mug.category = "mug";
  mug.world_from_object.linear() = so3_exp(Eigen::Vector3d(0, 0, 0.7));
  mug.world_from_object.translation() = Eigen::Vector3d(0.1, 0.2, 0.80);
  mug.size_m = Eigen::Vector3d(0.09, 0.08, 0.1);
  mug.shape_params = {{"radius", 0.04}, {"height", 0.1}};
  mug.role = "actor";
  mug.label_id = 1;
  ObjectTruth plate;
  plate.name = "plate";
  plate.category = "plate";
  plate.world_from_object.translation() = Eigen::Vector3d(-0.2, 0.1, 0.76);
  plate.size_m = Eigen::Vector3d(0.2, 0.2, 0.02);
  plate.shape_params = {{"radius", 0.1}};
  plate.role = "target";
  plate.label_id = 2;
  t.objects = {mug, plate};
  RelationTruth r;
  r.actor = "mug";
  r.action = "place on";
  r.target = "plate";
  r.constraints = {AxisConstraint{2, 2, 1}, AxisConstraint{0, 1, -1}};
  t.relations = {r};
  t.required = {0};
  s.truth = t;

  for (const char* name : {"mug", "plate"}) {
    ObjectMask m;
    m.object = name;
    m.width_px = 32;
    m.height_px = 24;
    m.mask.assign(32 * 24, 0);
    for (int v = 5; v < 12; ++v)
      for (int u = 0; u < 8; ++u)
        m.mask[static_cast<std::size_t>(v) * 32 + u + (name[0] == 'm' ? 4 : 20)] = 1;
    s.masks.push_back(m);
  }
  s.generator = {{"tool", "test"}, {"seed", "7"}};
  return s;
}

}  // namespace tasc::test
