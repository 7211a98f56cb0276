#pragma once
// Readers for two common camera conventions, so that a real capture loads without conversion,
// and the capture loader itself. Same validation and errors as scene_io.hpp's readers.
#include <filesystem>
#include <string>

#include "tasc/scene/scene.hpp"

namespace tasc {

// BOP scene_camera.json: {"<image id>": {"cam_K": [9 numbers, row-major], "depth_scale": mm per
// depth unit, optional "cam_R_w2c" [9], "cam_t_w2c" [3, mm]}, ...}. `image_id` picks the entry
// ("" = the lowest numeric id). width/height come from the caller (BOP keeps them elsewhere).
// Converts to CameraModel: depth_scale = 1000 / bop_depth_scale (units per metre),
// world_from_cam = inverse of (R_w2c, t_w2c / 1000) when present.
CameraModel read_bop_camera(const std::filesystem::path& scene_camera_json, int width_px,
                            int height_px, const std::string& image_id = "");

// Plain intrinsics JSON: "fx", "fy", "cx"/"cy" (or "x_offset"/"y_offset"), "width"/"height" (or
// "img_width"/"img_height"); optional "depth_scale" (units per metre, default 1000 = mm) or
// "depth_unit_m" (metres per unit); optional "world_from_cam" 4x4.
CameraModel read_plain_intrinsics(const std::filesystem::path& intrinsics_json);

// A real capture: 8-bit RGB PNG (3 channels; BGR on disk as OpenCV writes it, RGB in memory),
// 16-bit depth PNG, plain intrinsics JSON. Same validation as load_scene; no ground truth.
// Scene::id = the RGB file stem, Scene::folder = the RGB file's folder.
Scene load_capture(const std::filesystem::path& rgb_png, const std::filesystem::path& depth_png,
                   const std::filesystem::path& intrinsics_json);

}  // namespace tasc
