#include "tasc/scene/scene_checks.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/scene/scene_io.hpp"

namespace tasc::scene_detail {

// ---- JSON parsing helpers (every failure names the JSON pointer) ------------------------------

void check_keys(const Json& obj, std::initializer_list<const char*> allowed, const std::string& src,
                const std::string& where) {
  if (!obj.is_object()) throw InputError(src, where.empty() ? "/" : where, "expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw InputError(src, where + "/" + it.key(),
                       "unknown field (expected one of: " + list + ")");
    }
  }
}

long long require_int(const Json& parent, const std::string& key, const std::string& src,
                      const std::string& where) {
  const Json& v = require(parent, key, src, where);
  if (!v.is_number_integer()) throw InputError(src, where + "/" + key, "expected an integer");
  return v.get<long long>();
}

long long as_int(const Json& v, const std::string& src, const std::string& at) {
  if (!v.is_number_integer()) throw InputError(src, at, "expected an integer");
  return v.get<long long>();
}

Eigen::Matrix4d require_matrix4(const Json& v, const std::string& src, const std::string& at) {
  return require_matrix(v, 4, 4, src, at);
}

Pose exact_pose(const Eigen::Matrix4d& M, const std::string& src, const std::string& at) {
  (void)pose_from_matrix(M, src, at, kRigidTol);
  Pose T = Pose::Identity();
  T.linear() = M.topLeftCorner<3, 3>();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

bool valid_file_stem(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 200) return false;
  for (char c : name) {
    if (c == '/' || c == '\\' || c == '\0' || static_cast<unsigned char>(c) < 0x20) return false;
  }
  return true;
}

Eigen::Vector3d require_vec3(const Json& v, const std::string& src, const std::string& at) {
  return require_matrix(v, 1, 3, src, at).transpose();
}

// ---- Checks shared by load_scene (source = the file) and write_scene (source = "<scene>") ------

void check_camera(const CameraModel& c, const std::string& src, const std::string& where) {
  if (c.width_px <= 0 || c.width_px > kMaxImageSidePx) {
    throw InputError(src, where + "/width",
                     "expected 1.." + std::to_string(kMaxImageSidePx) + " px, got " +
                         std::to_string(c.width_px));
  }
  if (c.height_px <= 0 || c.height_px > kMaxImageSidePx) {
    throw InputError(src, where + "/height",
                     "expected 1.." + std::to_string(kMaxImageSidePx) + " px, got " +
                         std::to_string(c.height_px));
  }
  const Eigen::Matrix3d& K = c.K;
  if (!K.allFinite()) throw InputError(src, where + "/K", "non-finite entry");
  if (!(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    throw InputError(src, where + "/K",
                     "focal lengths fx = K[0][0] and fy = K[1][1] must be positive");
  }
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    throw InputError(src, where + "/K", "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
  }
  // Pixel centres are at integer (u, v), so the image spans [-0.5, width - 0.5].
  if (K(0, 2) < -0.5 || K(0, 2) > c.width_px - 0.5 || K(1, 2) < -0.5 ||
      K(1, 2) > c.height_px - 0.5) {
    throw InputError(src, where + "/K",
                     "principal point (" + format_double(K(0, 2)) + ", " + format_double(K(1, 2)) +
                         ") lies outside the " + std::to_string(c.width_px) + " x " +
                         std::to_string(c.height_px) + " image");
  }
  if (!std::isfinite(c.depth_scale) || !(c.depth_scale > 0.0)) {
    throw InputError(src, where + "/depth_scale",
                     "expected a positive number of depth units per metre");
  }
  if (c.world_from_cam && !is_rigid(c.world_from_cam->matrix(), kRigidTol)) {
    (void)pose_from_matrix(c.world_from_cam->matrix(), src, where + "/world_from_cam", kRigidTol);
    throw InputError(src, where + "/world_from_cam", "not a rigid transform");
  }
}

namespace {
bool valid_role(const std::string& r) {
  return r.empty() || r == "actor" || r == "target" || r == "both" || r == "distractor";
}

void check_hinge(const Hinge& h, const std::string& src, const std::string& at) {
  if (!h.point_object.allFinite())
    throw InputError(src, at + "/point_object", "expected 3 finite numbers (m)");
  if (!h.axis_object.allFinite() || std::abs(h.axis_object.norm() - 1.0) > kHingeAxisUnitTolerance)
    throw InputError(src, at + "/axis_object", "expected a unit vector (norm 1 within 1e-6)");
  if (!(std::isfinite(h.lower_rad) && std::isfinite(h.upper_rad) && h.lower_rad <= 0.0 &&
        0.0 <= h.upper_rad))
    throw InputError(src, at + "/range_rad",
                     "expected [lower, upper] with lower <= 0 <= upper (rad)");
}

}  // namespace

void check_truth(const SceneTruth& t, const std::string& src) {
  const std::string g = "/ground_truth";
  if (!std::isfinite(t.table_height_m))
    throw InputError(src, g + "/table_height_m", "expected a finite number");
  std::set<std::string> names;
  std::set<int> label_ids;
  for (std::size_t i = 0; i < t.objects.size(); ++i) {
    const ObjectTruth& o = t.objects[i];
    const std::string at = g + "/objects/" + std::to_string(i);
    if (!valid_file_stem(o.name)) {
      throw InputError(src, at + "/name",
                       "expected a non-empty name usable as a file name (no '/')");
    }
    if (!names.insert(o.name).second)
      throw InputError(src, at + "/name", "duplicate object name '" + o.name + "'");
    if (!is_rigid(o.world_from_object.matrix(), kRigidTol)) {
      (void)pose_from_matrix(o.world_from_object.matrix(), src, at + "/pose", kRigidTol);
      throw InputError(src, at + "/pose", "not a rigid transform");
    }
    if (!o.size_m.allFinite() || (o.size_m.array() < 0.0).any()) {
      throw InputError(src, at + "/size_m", "expected 3 finite non-negative extents (m)");
    }
    for (const auto& [k, v] : o.shape_params) {
      if (!std::isfinite(v))
        throw InputError(src, at + "/shape_params/" + k, "expected a finite number");
    }
    if (!valid_role(o.role)) {
      throw InputError(src, at + "/role",
                       "expected actor, target, both or distractor, got '" + o.role + "'");
    }
    if (o.label_id < 0 || o.label_id > 65535)
      throw InputError(src, at + "/label_id", "expected 0..65535");
    if (o.label_id != 0 && !label_ids.insert(o.label_id).second) {
      throw InputError(src, at + "/label_id", "duplicate label id " + std::to_string(o.label_id));
    }
    if (o.hinge) check_hinge(*o.hinge, src, at + "/hinge");
  }
  for (std::size_t i = 0; i < t.relations.size(); ++i) {
    const RelationTruth& r = t.relations[i];
    const std::string at = g + "/relations/" + std::to_string(i);
    if (!names.count(r.actor))
      throw InputError(src, at + "/actor", "unknown object '" + r.actor + "'");
    if (!names.count(r.target))
      throw InputError(src, at + "/target", "unknown object '" + r.target + "'");
    if (r.action.empty()) throw InputError(src, at + "/action", "expected a non-empty verb");
    for (std::size_t k = 0; k < r.constraints.size(); ++k) {
      const AxisConstraint& c = r.constraints[k];
      const std::string ck = at + "/constraints/" + std::to_string(k);
      if (c.actor_axis < 0 || c.actor_axis > 2)
        throw InputError(src, ck + "/0", "axis index must be 0, 1 or 2");
      if (c.target_axis < 0 || c.target_axis > 2)
        throw InputError(src, ck + "/1", "axis index must be 0, 1 or 2");
      if (c.sign != 1 && c.sign != -1) throw InputError(src, ck + "/2", "sign must be +1 or -1");
    }
  }
  std::set<std::size_t> seen;
  for (std::size_t k = 0; k < t.required.size(); ++k) {
    const std::string at = g + "/required/" + std::to_string(k);
    if (t.required[k] >= t.relations.size()) {
      throw InputError(src, at,
                       "relation index " + std::to_string(t.required[k]) + " out of range (" +
                           std::to_string(t.relations.size()) + " relations)");
    }
    if (!seen.insert(t.required[k]).second) throw InputError(src, at, "relation listed twice");
  }
}

const ObjectTruth* find_object(const std::optional<SceneTruth>& t, const std::string& name) {
  if (!t) return nullptr;
  for (const ObjectTruth& o : t->objects)
    if (o.name == name) return &o;
  return nullptr;
}

void check_size(int w, int h, const CameraModel& cam, const std::string& src,
                const std::string& field, const std::string& camera_source) {
  if (w != cam.width_px || h != cam.height_px) {
    throw InputError(src, field,
                     "image is " + std::to_string(w) + " x " + std::to_string(h) + " px, but " +
                         camera_source + " says " + std::to_string(cam.width_px) + " x " +
                         std::to_string(cam.height_px));
  }
}

void validate_in_memory(const Scene& s) {
  const std::string src = kInMemory;
  check_camera(s.camera, src, "/camera");
  if (s.rgb.width_px != s.camera.width_px || s.rgb.height_px != s.camera.height_px ||
      s.rgb.rgb.size() != 3u * static_cast<std::size_t>(std::max(0, s.rgb.width_px)) *
                              static_cast<std::size_t>(std::max(0, s.rgb.height_px))) {
    throw InputError(src, "rgb",
                     "image size/buffer does not match the camera's " +
                         std::to_string(s.camera.width_px) + " x " +
                         std::to_string(s.camera.height_px));
  }
  if (s.depth.width_px != s.camera.width_px || s.depth.height_px != s.camera.height_px ||
      s.depth.raw.size() != static_cast<std::size_t>(std::max(0, s.depth.width_px)) *
                                static_cast<std::size_t>(std::max(0, s.depth.height_px))) {
    throw InputError(src, "depth",
                     "image size/buffer does not match the camera's " +
                         std::to_string(s.camera.width_px) + " x " +
                         std::to_string(s.camera.height_px));
  }
  if (s.depth.depth_scale != s.camera.depth_scale) {
    throw InputError(src, "depth.depth_scale", "must equal camera.depth_scale");
  }
  if (s.truth) check_truth(*s.truth, src);
  std::set<std::string> names;
  for (const ObjectMask& m : s.masks) {
    const std::string f = "masks/" + m.object;
    if (!valid_file_stem(m.object))
      throw InputError(src, "masks", "mask object name '" + m.object + "' is not a file name");
    if (!names.insert(m.object).second) throw InputError(src, f, "two masks for one object");
    if (s.truth && !find_object(s.truth, m.object))
      throw InputError(src, f, "mask of an unknown object");
    if (m.width_px != s.camera.width_px || m.height_px != s.camera.height_px ||
        m.mask.size() != static_cast<std::size_t>(s.camera.width_px) * s.camera.height_px) {
      throw InputError(src, f, "mask size does not match the camera");
    }
    for (std::uint8_t v : m.mask)
      if (v > 1) throw InputError(src, f, "mask values must be 0 or 1");
  }
  for (const auto& [k, v] : s.generator) {
    if (k.empty()) throw InputError(src, "generator", "empty key");
    (void)v;
  }
}

}  // namespace tasc::scene_detail
