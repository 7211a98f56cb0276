#pragma once
// The scene: one RGB-D view with its camera and, optionally, ground truth, masks and recorded
// VLM replies. On disk it is a folder (docs/formats.md):
//   scene.json            camera (+ optional ground truth)
//   rgb.png               8-bit RGB
//   depth.png             16-bit, raw units; metres = raw / depth_scale; 0 = no reading
//   masks/<object>.png    optional, 8-bit, non-zero = object   (or)
//   labels.png            optional, 16-bit ids, with the id table in scene.json "labels"
//   vlm/                  optional recorded VLM replies
// Frames: `world_from_cam` maps camera-frame points (x right, y down, z forward, metres) to world
// (z up, table top at the height the scene states). Units: SI, pixels `_px`.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tasc/geometry/pose.hpp"

namespace tasc {

struct CameraModel {
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // pinhole intrinsics, pixels
  double depth_scale = 1000.0;                      // raw depth units per metre (1000 = mm)
  std::optional<Pose> world_from_cam;               // absent: estimate from the table plane
};

struct RgbImage {
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> rgb;  // row-major, R,G,B per pixel
};

struct DepthImage {
  int width_px = 0, height_px = 0;
  std::vector<std::uint16_t> raw;  // row-major; 0 = no reading
  double depth_scale = 1000.0;     // raw units per metre
  double depth_m(int u, int v) const {
    return raw[static_cast<std::size_t>(v) * width_px + u] / depth_scale;
  }
};

struct ObjectMask {
  std::string object;  // object name (ground-truth name or file stem)
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> mask;  // row-major, 1 = object
};

// Axis constraint of a relation (TASC convention): axis `actor_axis` of the grasped (actor)
// object aligned (sign +1) or anti-aligned (sign -1) with axis `target_axis` of the target.
struct AxisConstraint {
  int actor_axis = 0;   // 0..2
  int target_axis = 0;  // 0..2
  int sign = 1;         // +1 or -1
};

// A revolute joint of an articulated object (the cabinet's hinged drawer front), in the object's
// frame: the object turns about the line through point_object along axis_object (a unit vector)
// by an angle in [lower_rad, upper_rad] from its pose in the scene (0 = as modelled: closed).
// scene.json: "hinge": {"point_object": [x, y, z], "axis_object": [x, y, z], "range_rad": [lo,
// hi]}.
struct Hinge {
  Eigen::Vector3d point_object = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_object = Eigen::Vector3d::UnitZ();
  double lower_rad = 0.0, upper_rad = 0.0;
};
// The hinge's axis must be a unit vector within this (scene.json is checked against it).
inline constexpr double kHingeAxisUnitTolerance = 1e-6;

struct ObjectTruth {
  std::string name;                                  // unique in the scene, e.g. "mug" or "can_2"
  std::string category;                              // object-library category, e.g. "mug"
  Pose world_from_object = Pose::Identity();         // object frame = canonical axes at the centre
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  // extents along canonical axes 0,1,2
  std::map<std::string, double> shape_params;        // parametric-mesh parameters, metres
  std::string role;                                  // "actor", "target", "both" or "distractor"
  int label_id = 0;                                  // id in labels.png (0 = none)
  std::optional<Hinge> hinge;                        // articulated objects only
  // Canonical axes in world coordinates (columns 0,1,2): right-handed, axis 2 up.
  Eigen::Matrix3d axes_world() const { return world_from_object.linear(); }
};

struct RelationTruth {
  std::string actor, action, target;
  std::vector<AxisConstraint> constraints;
};

struct SceneTruth {
  double table_height_m = 0.0;  // table top z in world
  std::vector<ObjectTruth> objects;
  std::vector<RelationTruth> relations;
  std::vector<std::size_t> required;  // indices into relations: the scene's required task(s)
  std::string task;                   // e.g. "banana-plate", or "" for clutter scenes
};

struct Scene {
  std::filesystem::path folder;
  std::string id;  // folder name unless scene.json says otherwise
  CameraModel camera;
  RgbImage rgb;
  DepthImage depth;
  std::vector<ObjectMask> masks;  // empty when the scene has none; sorted by object name
  std::optional<SceneTruth> truth;
  std::map<std::string, std::string> generator;  // provenance: tool version, seed, arguments
};

}  // namespace tasc
