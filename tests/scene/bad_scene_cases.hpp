#pragma once
// Malformed scene folders, each made from the committed valid fixture
// (tests/data/scenes-bad/valid, written by write_scene from make_valid_scene()) by one mutation.
// Shared by tests/scene (asserts InputError's source and field) and tests/cli (asserts
// `tasc check` exit 3, one stderr line naming the file, no output left). Needs only std and
// nlohmann-json, so both test binaries can use it.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace tasc::test {

inline std::filesystem::path bad_scene_data() {
  return std::filesystem::path(TASC_SOURCE_DIR) / "tests" / "data" / "scenes-bad";
}

struct BadSceneCase {
  std::string name;
  std::function<void(const std::filesystem::path& folder)> mutate;
  std::string file;   // expected InputError source, relative to the scene folder ("" = the folder)
  std::string field;  // expected InputError field
};

// Readable test names in gtest failure messages.
inline void PrintTo(const BadSceneCase& c, std::ostream* os) { *os << c.name; }

namespace bad_scene_detail {
namespace fs = std::filesystem;
using nlohmann::json;

inline std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
inline void write_all(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}
inline void edit_json(const fs::path& folder, const std::function<void(json&)>& f) {
  json j = json::parse(read_all(folder / "scene.json"));
  f(j);
  write_all(folder / "scene.json", j.dump(1));
}
inline void replace_with(const fs::path& folder, const std::string& file,
                         const std::string& fixture) {
  fs::copy_file(bad_scene_data() / "png" / fixture, folder / file,
                fs::copy_options::overwrite_existing);
}
// Rewrites the IHDR width and height (big-endian at bytes 16..23) without touching the data.
inline void claim_size(const fs::path& p, std::uint32_t w, std::uint32_t h) {
  std::string b = read_all(p);
  for (int k = 0; k < 4; ++k) {
    b[static_cast<std::size_t>(16 + k)] = static_cast<char>((w >> (24 - 8 * k)) & 0xff);
    b[static_cast<std::size_t>(20 + k)] = static_cast<char>((h >> (24 - 8 * k)) & 0xff);
  }
  write_all(p, b);
}
}  // namespace bad_scene_detail

inline std::vector<BadSceneCase> bad_scene_cases() {
  using namespace bad_scene_detail;
  using J = nlohmann::json;
  return {
      {"MissingRgb", [](const fs::path& f) { fs::remove(f / "rgb.png"); }, "rgb.png", ""},
      {"TruncatedDepth",
       [](const fs::path& f) {
         const std::string b = read_all(f / "depth.png");
         write_all(f / "depth.png", b.substr(0, b.size() / 2));
       },
       "depth.png", "PNG data"},
      {"RgbNotAPng", [](const fs::path& f) { write_all(f / "rgb.png", "this is not an image\n"); },
       "rgb.png", "PNG header"},
      {"RgbIsGray", [](const fs::path& f) { replace_with(f, "rgb.png", "gray8_32x24.png"); },
       "rgb.png", "pixel format"},
      {"RgbIs16Bit", [](const fs::path& f) { replace_with(f, "rgb.png", "rgb16_32x24.png"); },
       "rgb.png", "pixel format"},
      {"DepthIs8Bit", [](const fs::path& f) { replace_with(f, "depth.png", "gray8_32x24.png"); },
       "depth.png", "pixel format"},
      {"DepthSizeMismatch",
       [](const fs::path& f) { replace_with(f, "depth.png", "depth16_31x24.png"); }, "depth.png",
       "image size"},
      {"MaskSizeMismatch",
       [](const fs::path& f) { replace_with(f, "masks/mug.png", "gray8_31x24.png"); },
       "masks/mug.png", "image size"},
      {"HugeClaimedSize", [](const fs::path& f) { claim_size(f / "rgb.png", 100000, 100000); },
       "rgb.png", "image size"},
      {"KNot3x3",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["camera"]["K"] = J::array({1, 2, 3, 4}); });
       },
       "scene.json", "/camera/K"},
      {"NonPositiveFocal",
       [](const fs::path& f) { edit_json(f, [](J& j) { j["camera"]["K"][1][1] = -31.0; }); },
       "scene.json", "/camera/K"},
      {"PrincipalPointOutside",
       [](const fs::path& f) { edit_json(f, [](J& j) { j["camera"]["K"][0][2] = 40.0; }); },
       "scene.json", "/camera/K"},
      {"DepthScaleZero",
       [](const fs::path& f) { edit_json(f, [](J& j) { j["camera"]["depth_scale"] = 0; }); },
       "scene.json", "/camera/depth_scale"},
      {"CameraSizeDisagreesWithImages",
       [](const fs::path& f) { edit_json(f, [](J& j) { j["camera"]["width"] = 33; }); }, "rgb.png",
       "image size"},
      {"NonRigidObjectPose",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["ground_truth"]["objects"][0]["pose"][0][0] = 1.5; });
       },
       "scene.json", "/ground_truth/objects/0/pose"},
      {"NonRigidCameraPose",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["camera"]["world_from_cam"][3][0] = 0.2; });
       },
       "scene.json", "/camera/world_from_cam"},
      {"NonFiniteNumber",
       [](const fs::path& f) {
         // JSON has no NaN literal; an overflowing number is the way Inf gets in.
         std::string t = read_all(f / "scene.json");
         const std::string key = "\"table_height_m\": 0.75";
         t.replace(t.find(key), key.size(), "\"table_height_m\": 1e999");
         write_all(f / "scene.json", t);
       },
       "scene.json", "number"},
      {"UnknownMaskObject",
       [](const fs::path& f) { fs::copy_file(f / "masks" / "mug.png", f / "masks" / "cup.png"); },
       "masks/cup.png", "object"},
      {"UnknownLabelId",
       [](const fs::path& f) {
         fs::remove_all(f / "masks");
         replace_with(f, "labels.png", "labels_unknown_id.png");
         edit_json(f, [](J& j) { j["labels"] = {{"1", "mug"}}; });
       },
       "labels.png", "pixel (30, 20)"},
      {"DuplicateObjectName",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["ground_truth"]["objects"][1]["name"] = "mug"; });
       },
       "scene.json", "/ground_truth/objects/1/name"},
      {"RelationUnknownObject",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["ground_truth"]["relations"][0]["target"] = "bowl"; });
       },
       "scene.json", "/ground_truth/relations/0/target"},
      {"AxisIndexOutOfRange",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["ground_truth"]["relations"][0]["constraints"][1][1] = 3; });
       },
       "scene.json", "/ground_truth/relations/0/constraints/1/1"},
      {"SignNotPlusMinusOne",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["ground_truth"]["relations"][0]["constraints"][0][2] = 0; });
       },
       "scene.json", "/ground_truth/relations/0/constraints/0/2"},
      {"RequiredIndexOutOfRange",
       [](const fs::path& f) {
         edit_json(f, [](J& j) { j["ground_truth"]["required"] = {0, 4}; });
       },
       "scene.json", "/ground_truth/required/1"},
      {"MissingCameraWidth",
       [](const fs::path& f) { edit_json(f, [](J& j) { j["camera"].erase("width"); }); },
       "scene.json", "/camera/width"},
      {"MisspelledField",
       [](const fs::path& f) { edit_json(f, [](J& j) { j["camera"]["depth_scal"] = 1000; }); },
       "scene.json", "/camera/depth_scal"},
      {"JsonSyntaxError",
       [](const fs::path& f) { write_all(f / "scene.json", "{\"camera\": {\"width\": 32,,}"); },
       "scene.json", "byte 25"},
  };
}

}  // namespace tasc::test
