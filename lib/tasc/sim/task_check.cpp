#include "tasc/sim/task_check.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "tasc/core/error.hpp"

namespace tasc {
namespace {

constexpr double kExtremeBand_m = 0.002;  // vertices within this of the extreme form the "face"

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Whether `word` is one of text's whitespace-separated words (the split of `istream >> string` in
// the C locale, without building a stream: the trial loop asks this every tick).
bool has_word(const std::string& text, const std::string& word) {
  const auto space = [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
  };
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && space(text[i])) ++i;
    std::size_t j = i;
    while (j < text.size() && !space(text[j])) ++j;
    if (j > i && text.compare(i, j - i, word) == 0) return true;
    i = j;
  }
  return false;
}

// Round categories have a "radius" shape parameter: their footprint is a disc.
bool is_round(const WorldObject& o) { return o.shape.shape_params.count("radius") > 0; }

// Position of p in the target's frame within its footprint (x, y only).
bool within_footprint(const WorldObject& target, const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d p = target.world_from_object.inverse() * p_world;
  const double hx = target.shape.size_m.x() / 2.0, hy = target.shape.size_m.y() / 2.0;
  if (is_round(target)) return (p.x() / hx) * (p.x() / hx) + (p.y() / hy) * (p.y() / hy) <= 1.0;
  return std::abs(p.x()) <= hx && std::abs(p.y()) <= hy;
}

}  // namespace

TaskKind task_kind_from_action(const std::string& action) {
  const std::string a = lower(action);
  if (has_word(a, "insert") || has_word(a, "in") || has_word(a, "into")) return TaskKind::kInsert;
  if (has_word(a, "hit") || has_word(a, "hammer") || has_word(a, "strike") || has_word(a, "pound"))
    return TaskKind::kHit;
  if (has_word(a, "open")) return TaskKind::kOpen;
  if (has_word(a, "place") || has_word(a, "put") || has_word(a, "stack") || has_word(a, "on") ||
      has_word(a, "onto"))
    return TaskKind::kPlace;
  return TaskKind::kGeneric;
}

const char* to_string(TaskKind kind) {
  switch (kind) {
    case TaskKind::kPlace:
      return "place";
    case TaskKind::kInsert:
      return "insert";
    case TaskKind::kHit:
      return "hit";
    case TaskKind::kOpen:
      return "open";
    case TaskKind::kGeneric:
      return "generic";
  }
  return "generic";
}

JudgedAt judged_at(TaskKind kind) {
  switch (kind) {
    case TaskKind::kInsert:
    case TaskKind::kHit:
    case TaskKind::kOpen:
      return JudgedAt::kWhileHeld;
    case TaskKind::kPlace:
    case TaskKind::kGeneric:
      return JudgedAt::kRelease;
  }
  return JudgedAt::kRelease;
}

ObjectGeometry object_geometry(const WorldObject& object) {
  return mesh_geometry(object.shape.mesh, object.world_from_object);
}

ObjectGeometry mesh_geometry(const TriangleMesh& mesh, const Pose& world_from_object) {
  ObjectGeometry g;
  const auto& verts = mesh.vertices;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& v : verts) {
    const double z = (world_from_object * v).z();
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  Eigen::Vector3d sum_lo = Eigen::Vector3d::Zero(), sum_hi = Eigen::Vector3d::Zero();
  int n_lo = 0, n_hi = 0;
  for (const Eigen::Vector3d& v : verts) {
    const Eigen::Vector3d w = world_from_object * v;
    if (w.z() <= lo + kExtremeBand_m) sum_lo += w, ++n_lo;
    if (w.z() >= hi - kExtremeBand_m) sum_hi += w, ++n_hi;
  }
  g.bottom_z = lo;
  g.top_z = hi;
  g.lowest_world = n_lo > 0 ? Eigen::Vector3d(sum_lo / n_lo) : world_from_object.translation();
  g.top_centre_world = n_hi > 0 ? Eigen::Vector3d(sum_hi / n_hi) : world_from_object.translation();
  return g;
}

double relation_constraint_error(const RelationTruth& relation, const WorldObject& actor,
                                 const WorldObject& target) {
  double worst = 0.0;
  for (const AxisConstraint& c : relation.constraints) {
    const Eigen::Vector3d a = actor.world_from_object.linear().col(c.actor_axis);
    const Eigen::Vector3d b = c.sign * target.world_from_object.linear().col(c.target_axis);
    worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)));
  }
  return worst;
}

TaskStatus check_task(const RelationTruth& relation, const WorldObject& actor,
                      const WorldObject& target, bool actor_held, const TaskCheckOptions& options) {
  TaskStatus status;
  status.constraint_error_rad = relation_constraint_error(relation, actor, target);
  const bool aligned = status.constraint_error_rad <= options.constraint_tolerance_rad;
  const ObjectGeometry a = object_geometry(actor), t = object_geometry(target);
  const auto fail = [&](const std::string& why) {
    status.satisfied = false;
    status.detail = why;
    return status;
  };
  switch (task_kind_from_action(relation.action)) {
    case TaskKind::kPlace:
      if (actor_held) return fail("still held");
      if (!within_footprint(target, actor.world_from_object.translation()))
        return fail("not over the target");
      if (a.bottom_z < t.top_z - options.place_below_m ||
          a.bottom_z > t.top_z + options.place_above_m)
        return fail("not resting on the target");
      if (!aligned) return fail("constraints not met");
      break;
    case TaskKind::kInsert: {
      if (!aligned) return fail("constraints not met");
      // The opening's axis: the target's axis 2 through the centroid of its highest vertices
      // (the rim of a mug or cup; the frame origin is the box centre, off-axis with a handle).
      const Eigen::Vector3d up = target.world_from_object.linear().col(2);
      Eigen::Vector3d off = a.lowest_world - t.top_centre_world;
      off -= off.dot(up) * up;
      const auto radius = target.shape.shape_params.find("radius");
      const auto wall = target.shape.shape_params.find("wall");
      const double inner =
          radius != target.shape.shape_params.end()
              ? radius->second - (wall != target.shape.shape_params.end() ? wall->second : 0.0)
              : std::min(target.shape.size_m.x(), target.shape.size_m.y()) / 2.0;
      if (off.norm() > inner) return fail("tip not over the opening");
      if (a.lowest_world.z() > t.top_z) return fail("tip above the rim");
      if (a.lowest_world.z() < t.bottom_z + options.insert_floor_clearance_m)
        return fail("tip below the floor");
      break;
    }
    case TaskKind::kHit: {
      if (!actor_held) return fail("not held");
      if (!aligned) return fail("striking face not toward the target");
      const Eigen::Vector2d d = (a.lowest_world - t.top_centre_world).head<2>();
      if (d.norm() > options.hit_radius_m) return fail("not over the target's top");
      if (std::abs(a.lowest_world.z() - t.top_z) > options.hit_height_m)
        return fail("not touching the top");
      break;
    }
    case TaskKind::kOpen:
      if (!actor.joint) return fail("not articulated");
      if (!actor_held) return fail("not held");
      if (actor.joint->angle_rad < options.open_angle_rad) return fail("not turned far enough");
      break;
    case TaskKind::kGeneric:
      if (!aligned) return fail("constraints not met");
      if (!within_footprint(target, a.lowest_world)) return fail("not over the target");
      if (a.bottom_z > t.top_z + options.place_above_m) return fail("not at the target");
      break;
  }
  status.satisfied = true;
  return status;
}

TaskStatus check_tasks(const std::vector<RelationTruth>& relations, const KinematicWorld& world,
                       const TaskCheckOptions& options) {
  TaskStatus status;
  status.satisfied = !relations.empty();
  for (const RelationTruth& r : relations) {
    const int a = world.object_index(r.actor), t = world.object_index(r.target);
    if (a < 0 || t < 0)
      throw InputError("task", "actor/target",
                       "the world has no object '" + r.actor + "' or '" + r.target + "'");
    const TaskStatus one =
        check_task(r, world.objects()[static_cast<std::size_t>(a)],
                   world.objects()[static_cast<std::size_t>(t)], world.held() == a, options);
    status.constraint_error_rad = std::max(status.constraint_error_rad, one.constraint_error_rad);
    if (!one.satisfied && status.satisfied) {
      status.satisfied = false;
      status.detail = r.actor + ": " + one.detail;
    }
  }
  return status;
}

}  // namespace tasc
