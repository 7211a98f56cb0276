#pragma once
// Random non-overlapping placement of objects on the table (world = FR3 base frame, z up).
//
// Each object's footprint is its bounding rectangle in the table plane (extents size_m(0) x
// size_m(1) about the object origin, turned by its yaw). A placement is accepted when every
// object origin lies in the placement region, every footprint stays within max_overhang_m of the
// region, and every footprint grown by margin_m / 2 on each side is separated from every other
// grown footprint: so footprints end up at least margin_m apart. (Requiring whole footprints
// inside the 0.45 m x 0.70 m region makes ten objects too dense for random placement.)
#include <Eigen/Core>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/synth/object_library.hpp"

namespace tasc {

// An oriented rectangle in the table plane (world x, y).
struct Footprint {
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
  Eigen::Vector2d half_extents_m = Eigen::Vector2d::Zero();
};

struct PlacementOptions {
  double x_min_m = 0.30, x_max_m = 0.75;   // region in front of the FR3 (world x, forward)
  double y_min_m = -0.35, y_max_m = 0.35;  // world y (left)
  double table_height_m = 0.0;             // table top z in world
  double margin_m = 0.02;                  // minimum gap between footprints
  double max_overhang_m = 0.10;            // how far a footprint may reach beyond the region
  int attempts_per_object = 400;           // random poses tried per object before a restart
  int restarts = 50;                       // fresh layouts tried before giving up
  std::vector<Footprint> keep_out;         // areas already taken (a cabinet and its door's swing)
};

Footprint footprint_of(const ObjectInstance& object, const Pose& world_from_object);
// True when the rectangles overlap or touch (separating-axis test).
bool footprints_overlap(const Footprint& a, const Footprint& b);

// world_from_object for each object: random yaw about world z, origin at the footprint centre,
// resting on the table (z = table_height_m + size_m(2) / 2). Larger footprints are placed first.
// Throws InputError("placement", <category>, ...) when the objects do not fit after
// options.restarts layouts of options.attempts_per_object tries per object.
std::vector<Pose> place_objects(const std::vector<ObjectInstance>& objects,
                                const PlacementOptions& options, Rng& rng);

}  // namespace tasc
