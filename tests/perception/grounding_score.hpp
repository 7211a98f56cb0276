#pragma once
// Scoring grounded objects against a synthetic scene's exact truth (instance masks from the
// label image, object centres from the truth poses), computed here independently of the
// perception code's own matching (match_named_objects is a Hungarian on 2-D hints; this is a
// greedy one-to-one assignment on mask IoU).
//
// IoU domain: the pixels with a depth reading. Truth masks are the clean geometry (docs/synth.md),
// so they include dropout and hole pixels that no depth-based grounding can label; those pixels
// are left out of both intersection and union. Greedy on descending IoU is exact for the pairs
// that count (IoU > 0.5): a grounded object cannot have IoU > 0.5 with two disjoint truth masks
// (each intersection would exceed half of it), nor a truth mask with two disjoint grounded
// objects, so such pairs are the same for every one-to-one assignment.
#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tasc/perception/grounding.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc::test {

struct TruthObjectScore {
  std::string name, category;
  std::size_t visible_px = 0;    // truth mask pixels (all, with or without depth)
  double visible_area_m2 = 0.0;  // fronto-parallel area of its pixels with depth
  int grounded = -1;             // index into the grounded objects, -1 = unassigned
  double iou = 0.0;              // with the assigned grounded object (0 when none)
  double centre_error_m = -1.0;  // |grounded centre - truth centre| when assigned, else -1
  Eigen::Vector3d centre_error_world = Eigen::Vector3d::Zero();  // grounded - truth, world, m
};

struct SceneGroundingScore {
  std::vector<TruthObjectScore> objects;  // in ground-truth order
  std::vector<int> truth_of_grounded;     // per grounded object: truth index or -1 (spurious)
  std::size_t spurious() const {
    return static_cast<std::size_t>(
        std::count(truth_of_grounded.begin(), truth_of_grounded.end(), -1));
  }
};

inline SceneGroundingScore score_grounding(const Scene& s,
                                           const std::vector<GroundedObject>& grounded) {
  const std::size_t n_px = s.depth.raw.size();
  // Truth label per pixel (0 = none), from the masks by object name.
  std::vector<int> label(n_px, 0);
  SceneGroundingScore out;
  for (std::size_t t = 0; t < s.truth->objects.size(); ++t) {
    const ObjectTruth& ot = s.truth->objects[t];
    TruthObjectScore o;
    o.name = ot.name;
    o.category = ot.category;
    for (const ObjectMask& m : s.masks) {
      if (m.object != ot.name) continue;
      for (std::size_t i = 0; i < n_px; ++i) {
        if (!m.mask[i]) continue;
        label[i] = static_cast<int>(t) + 1;
        ++o.visible_px;
        if (s.depth.raw[i] == 0) continue;
        const double z = s.depth.raw[i] / s.depth.depth_scale;
        o.visible_area_m2 += (z / s.camera.K(0, 0)) * (z / s.camera.K(1, 1));
      }
    }
    out.objects.push_back(o);
  }
  const std::size_t T = out.objects.size(), G = grounded.size();
  std::vector<std::size_t> truth_px(T, 0), grounded_px(G, 0);
  std::vector<std::vector<std::size_t>> inter(G, std::vector<std::size_t>(T, 0));
  for (std::size_t i = 0; i < n_px; ++i)
    if (label[i] > 0 && s.depth.raw[i] != 0) ++truth_px[static_cast<std::size_t>(label[i] - 1)];
  for (std::size_t g = 0; g < G; ++g)
    for (std::uint32_t px : grounded[g].pixels) {
      if (s.depth.raw[px] == 0) continue;
      ++grounded_px[g];
      if (label[px] > 0) ++inter[g][static_cast<std::size_t>(label[px] - 1)];
    }
  struct Pair {
    double iou;
    std::size_t g, t;
  };
  std::vector<Pair> pairs;
  for (std::size_t g = 0; g < G; ++g)
    for (std::size_t t = 0; t < T; ++t)
      if (inter[g][t] > 0)
        pairs.push_back({static_cast<double>(inter[g][t]) /
                             static_cast<double>(grounded_px[g] + truth_px[t] - inter[g][t]),
                         g, t});
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const Pair& a, const Pair& b) { return a.iou > b.iou; });
  out.truth_of_grounded.assign(G, -1);
  for (const Pair& p : pairs) {
    if (out.truth_of_grounded[p.g] >= 0 || out.objects[p.t].grounded >= 0) continue;
    out.truth_of_grounded[p.g] = static_cast<int>(p.t);
    TruthObjectScore& o = out.objects[p.t];
    o.grounded = static_cast<int>(p.g);
    o.iou = p.iou;
    o.centre_error_world =
        grounded[p.g].centre_world - s.truth->objects[p.t].world_from_object.translation();
    o.centre_error_m = o.centre_error_world.norm();
  }
  return out;
}

}  // namespace tasc::test
