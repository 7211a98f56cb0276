#pragma once
// Internal to lib/tasc/scene: the JSON helpers and consistency checks shared by the scene folder
// I/O (scene_io.cpp, source = the file) and the camera readers (camera_io.cpp), and by
// write_scene on an in-memory Scene (source = kInMemory). Every failure names the file and the
// JSON pointer of the field.
#include <initializer_list>
#include <optional>
#include <string>

#include "tasc/core/json_io.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc::scene_detail {

inline constexpr const char* kInMemory =
    "<scene>";  // source name for errors in a Scene given to write_scene
inline constexpr double kRigidTol = 1e-6;

// ---- JSON parsing helpers --------------------------------------------------------------------
void check_keys(const Json& obj, std::initializer_list<const char*> allowed, const std::string& src,
                const std::string& where);
long long require_int(const Json& parent, const std::string& key, const std::string& src,
                      const std::string& where);
long long as_int(const Json& v, const std::string& src, const std::string& at);
Eigen::Matrix4d require_matrix4(const Json& v, const std::string& src, const std::string& at);
Eigen::Vector3d require_vec3(const Json& v, const std::string& src, const std::string& at);
// Validates rigidity (with the messages of pose_from_matrix) but keeps the entries exactly as
// read, so that write -> load reproduces the pose bit for bit.
Pose exact_pose(const Eigen::Matrix4d& M, const std::string& src, const std::string& at);
bool valid_file_stem(const std::string& name);

// ---- consistency checks ----------------------------------------------------------------------
void check_camera(const CameraModel& c, const std::string& src, const std::string& where);
void check_truth(const SceneTruth& t, const std::string& src);
// An image's size against the camera's; `camera_source` names where the camera came from.
void check_size(int w, int h, const CameraModel& cam, const std::string& src,
                const std::string& field, const std::string& camera_source);
const ObjectTruth* find_object(const std::optional<SceneTruth>& t, const std::string& name);
// write_scene's input: the same checks as load_scene, with source kInMemory.
void validate_in_memory(const Scene& s);

}  // namespace tasc::scene_detail
