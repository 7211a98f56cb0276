#pragma once
// Cluttered placement (`tasc synth --layout clutter`, docs/synth.md "Clutter"): objects that touch,
// objects stacked on others and objects nested inside hollow ones, on a table that may be smaller
// than the view. World = FR3 base frame, z up, table top at PlacementOptions::table_height_m.
//
// Footprints here are the convex hulls of the meshes' vertices projected on the table plane
// (Boost.Geometry), so round objects touch for real, not only their bounding rectangles:
//   * touching: with probability `touching`, an object is slid along a random direction toward an
//     already placed one until their hulls are touch_gap_min_m..touch_gap_max_m apart (bisection
//     on the hull distance, which grows monotonically along the slide once they separate);
//   * every other pair of hulls stays at least min_gap_m apart (nothing interpenetrates), every
//     hull stays table_inset_m inside the table and every base origin inside the placement region
//     grown by max_overhang_m;
//   * stacked (child on parent): the child rests clearance_m above the parent's bounding-box top
//     (right for flat-topped parents: box, can, scale), yaw random, its centre within the middle
//     half of the parent's footprint;
//   * nested (child in parent, which needs a Cavity): the child is stood with the axis that the
//     library's relation (child, parent) aligns with the parent's up axis ("insert": a marker tip
//     down, a tube bottom down), else upright; offset randomly from the cavity's axis as far as it
//     fits (centred when it is wider than the opening), and lowered onto the cavity's inner
//     surface: every vertex of the child, and points every 2 mm along its edges, stay clearance_m
//     above cavity_floor_z (above the rim top outside the opening).
// A stacked or nested pair moves as one unit whose footprint is the hull of both.
#include <string>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/synth/object_library.hpp"
#include "tasc/synth/placement.hpp"
#include "tasc/synth/render.hpp"

namespace tasc {

// A child object resting on (stacked) or in (nested) a parent, by instance name.
struct ClutterPair {
  std::string child, parent;
  bool operator==(const ClutterPair& o) const { return child == o.child && parent == o.parent; }
};

struct ClutterOptions {
  double touching = 0.0;  // probability in [0, 1] that an object is placed touching another
  std::vector<ClutterPair> stacked, nested;
  double touch_gap_min_m = 0.0005, touch_gap_max_m = 0.002;  // hull gap of a touching pair
  double min_gap_m = 0.0005;                                 // closest any two hulls may come
  double table_inset_m = 0.01;  // hulls stay this far inside the table edges
  double clearance_m = 0.0005;  // a stacked/nested child's gap above its support
};

// world_from_object for each object (names[i] is objects[i]'s instance name). Throws
// UsageError("--stack"/"--nest", ...) for a pair naming an unknown object, an object in two
// pairs as child, a child that is also a parent, a nested parent without a cavity;
// InputError("placement", <category>, ...) when the objects do not fit on the table after
// options.restarts layouts.
std::vector<Pose> place_clutter(const std::vector<ObjectInstance>& objects,
                                const std::vector<std::string>& names,
                                const PlacementOptions& region, const TableOptions& table,
                                const ClutterOptions& options, Rng& rng);

}  // namespace tasc
