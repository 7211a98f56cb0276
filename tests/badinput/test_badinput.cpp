// The bad-input corpus (docs/reliability.md, "Bad-input corpus"): every subcommand of `tasc` fed
// malformed files and flags. Each case is made in a fresh temporary folder from a valid base (the
// committed scene fixture tests/data/scenes-bad/valid, or the small trace / graph / intrinsics
// texts below, which the Valid* tests show are accepted) by ONE defect, and asserts:
//   * the documented exit code (2 bad flag, 3 bad input, 1 output not writable; README),
//   * stderr is exactly one line, "tasc: ..." naming the file and the field (or the flag),
//   * nothing on stdout, and no output file or folder exists afterwards.
// Inputs that made a fuzz target fail are kept under tests/data/bad/fuzz/<target>/ (seeds of every
// later fuzz run) and get a case here when a subcommand reads them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/test_support.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/scene/png_io.hpp"

namespace tasc::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kSource = fs::path(TASC_SOURCE_DIR);
const fs::path kValidScene = kSource / "tests/data/scenes-bad/valid";
const fs::path kPngFixtures = kSource / "tests/data/scenes-bad/png";
const fs::path kHammerPeg = kSource / "tests/data/synth/hammer-peg-exact";
const fs::path kRecording = kSource / "tests/data/traces/tasc_recording_small.csv";

// ---- Valid bases -----------------------------------------------------------------------------

const std::string kTraceHeader =
    "t_s,u_x,u_y,u_z,w_x,w_y,w_z,gripper,events,eef_x,eef_y,eef_z,eef_qw,eef_qx,eef_qy,eef_qz\n";
// Rows 2..4 of the file (line 1 is the header).
const std::vector<std::string> kTraceRows = {
    "0,0.1,0,0,0,0,0,none,,0.4,0,0.3,1,0,0,0\n",
    "0.05,0.1,0,0,0,0,0,none,key_up,0.405,0,0.3,1,0,0,0\n",
    "0.1,0.1,0,0,0,0,0,close,,0.41,0,0.3,1,0,0,0\n",
};
std::string valid_trace() {
  std::string t = kTraceHeader;
  for (const auto& r : kTraceRows) t += r;
  return t;
}
// The trace with row `row` (0-based, of kTraceRows) replaced.
std::string trace_with_row(std::size_t row, const std::string& text) {
  std::string t = kTraceHeader;
  for (std::size_t i = 0; i < kTraceRows.size(); ++i) t += i == row ? text : kTraceRows[i];
  return t;
}

const std::string kTrialsHeader = csv_header_line(kTrialsColumns) + "\n";

json valid_graph() {
  auto node = [](const std::string& id, double x, double y, double z) {
    return json{{"id", id},
                {"name", id},
                {"centre_m", {x, y, z}},
                {"axes", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
                {"extents_m", {0.08, 0.08, 0.1}},
                {"point_count", 100}};
  };
  return json{{"format", "tasc-graph"},
              {"format_version", 1},
              {"scene", "bad-input-fixture"},
              {"nodes", {node("mug", 0.45, 0.05, 0.05), node("plate", 0.45, -0.15, 0.01)}},
              {"edges",
               {{{"actor", "mug"},
                 {"action", "put on"},
                 {"target", "plate"},
                 {"constraints", {{2, 2, 1}}},
                 {"constraints_known", true}}}}};
}

json valid_intrinsics() {
  return json{{"fx", 30.0},  {"fy", 31.0},  {"cx", 15.5},
              {"cy", 11.25}, {"width", 32}, {"height", 24}};
}

// ---- File helpers ----------------------------------------------------------------------------

void write(const fs::path& p, const std::string& text) { spit(p, text); }

fs::path copy_scene(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  fs::copy(from, to, fs::copy_options::recursive);
  return to;
}

void edit_json_file(const fs::path& p, const std::function<void(json&)>& f) {
  json j = json::parse(slurp(p));
  f(j);
  write(p, j.dump(1));
}

// Rewrites the IHDR width and height (big-endian at bytes 16..23), leaving the data as it was.
void claim_png_size(const fs::path& p, std::uint32_t w, std::uint32_t h) {
  std::string b = slurp(p);
  for (int k = 0; k < 4; ++k) {
    b[static_cast<std::size_t>(16 + k)] = static_cast<char>((w >> (24 - 8 * k)) & 0xff);
    b[static_cast<std::size_t>(20 + k)] = static_cast<char>((h >> (24 - 8 * k)) & 0xff);
  }
  write(p, b);
}

std::string nested(int depth) {
  return std::string(static_cast<std::size_t>(depth), '[') +
         std::string(static_cast<std::size_t>(depth), ']');
}

// A regular file where a folder is expected: nothing can be created below it (even as root).
fs::path unwritable(const fs::path& dir) {
  write(dir / "a-file", "not a folder\n");
  return dir / "a-file" / "out";
}

// ---- Cases -----------------------------------------------------------------------------------

struct Prepared {
  std::vector<std::string> args;
  int exit_code = 3;
  std::vector<std::string> mentions;  // each must appear in the stderr line
  std::vector<fs::path> absent;       // must not exist after the run
};

struct BadCase {
  std::string name;
  std::function<Prepared(const fs::path& dir)> prepare;
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

// `tasc check --scene` on the valid fixture after `mutate`.
BadCase scene_case(const std::string& name, std::function<void(const fs::path&)> mutate,
                   std::vector<std::string> mentions) {
  return {name, [=](const fs::path& dir) {
            const fs::path s = copy_scene(kValidScene, dir / "scene");
            mutate(s);
            const fs::path ply = dir / "cloud.ply";
            return Prepared{
                {"check", "--scene", s.string(), "--ply", ply.string()}, 3, mentions, {ply}};
          }};
}

// `tasc check --trace` on a trace text.
BadCase trace_case(const std::string& name, const std::string& text,
                   std::vector<std::string> mentions) {
  return {name, [=](const fs::path& dir) {
            write(dir / "trial.csv", text);
            return Prepared{{"check", "--trace", (dir / "trial.csv").string()}, 3, mentions, {}};
          }};
}

// `tasc check --capture-*` with the fixture's images and an intrinsics JSON text.
BadCase capture_case(const std::string& name, const std::string& intrinsics,
                     std::vector<std::string> mentions, const std::string& rgb = "rgb.png") {
  return {name, [=](const fs::path& dir) {
            write(dir / "intrinsics.json", intrinsics);
            const fs::path rgb_path =
                rgb == "rgb.png" ? kValidScene / "rgb.png" : kPngFixtures / rgb;
            const fs::path ply = dir / "cloud.ply";
            return Prepared{{"check", "--capture-rgb", rgb_path.string(), "--capture-depth",
                             (kValidScene / "depth.png").string(), "--intrinsics",
                             (dir / "intrinsics.json").string(), "--ply", ply.string()},
                            3,
                            mentions,
                            {ply}};
          }};
}

// `tasc build-graph --capture-*` (geometric grounding, no VLM) on a W x H capture whose depth PNG
// `make_depth` writes; the RGB is mid-grey.
BadCase grounding_case(const std::string& name, int w, int h,
                       std::function<void(const fs::path&, int, int)> make_depth,
                       std::vector<std::string> mentions) {
  return {name, [=](const fs::path& dir) {
            RgbImage rgb;
            rgb.width_px = w;
            rgb.height_px = h;
            rgb.rgb.assign(static_cast<std::size_t>(3 * w * h), 128);
            write_png_rgb(dir / "rgb.png", rgb);
            make_depth(dir / "depth.png", w, h);
            json k = valid_intrinsics();
            k["width"] = w;
            k["height"] = h;
            k["cx"] = 0.5 * (w - 1);
            k["cy"] = 0.5 * (h - 1);
            write(dir / "intrinsics.json", k.dump());
            const fs::path out = dir / "out";
            return Prepared{
                {"build-graph", "--capture-rgb", (dir / "rgb.png").string(), "--capture-depth",
                 (dir / "depth.png").string(), "--intrinsics", (dir / "intrinsics.json").string(),
                 "--vlm", "none", "--out", out.string()},
                3,
                mentions,
                {out}};
          }};
}

// `tasc infer` with a graph text and a trace text.
BadCase infer_case(const std::string& name, const std::string& graph, const std::string& trace,
                   std::vector<std::string> mentions, std::vector<std::string> extra = {},
                   int code = 3) {
  return {name, [=](const fs::path& dir) {
            write(dir / "graph.json", graph);
            write(dir / "trial.csv", trace);
            const fs::path out = dir / "infer";
            std::vector<std::string> args = {"infer",
                                             "--graph",
                                             (dir / "graph.json").string(),
                                             "--trace",
                                             (dir / "trial.csv").string(),
                                             "--out",
                                             out.string()};
            args.insert(args.end(), extra.begin(), extra.end());
            return Prepared{args, code, mentions, {out}};
          }};
}
BadCase graph_case(const std::string& name, const std::function<void(json&)>& mutate,
                   std::vector<std::string> mentions) {
  json g = valid_graph();
  mutate(g);
  mentions.insert(mentions.begin(), "graph.json");
  return infer_case(name, g.dump(1), valid_trace(), mentions);
}

// `tasc solve-align` with a graph text.
BadCase align_case(const std::string& name, const std::string& graph,
                   std::vector<std::string> mentions, std::vector<std::string> extra = {},
                   int code = 3) {
  return {name, [=](const fs::path& dir) {
            write(dir / "graph.json", graph);
            const fs::path out = dir / "align.csv";
            std::vector<std::string> args = {"solve-align", "--graph",
                                             (dir / "graph.json").string(), "--out", out.string()};
            args.insert(args.end(), extra.begin(), extra.end());
            return Prepared{args, code, mentions, {out}};
          }};
}

// `tasc build-graph --vlm recorded` on the hammer-peg fixture with recorded replies.
BadCase vlm_case(const std::string& name, const std::string& scene_reply,
                 const std::string& constraint_reply, std::vector<std::string> mentions) {
  return {name, [=](const fs::path& dir) {
            const fs::path s = copy_scene(kHammerPeg, dir / "hammer-peg-exact");
            write(s / "vlm/scene.txt", scene_reply);
            if (!constraint_reply.empty())
              write(s / "vlm/constraints/hammer__peg_block.txt", constraint_reply);
            const fs::path out = dir / "graphs";
            return Prepared{
                {"build-graph", "--scene", s.string(), "--out", out.string(), "--vlm", "recorded"},
                3,
                mentions,
                {out, dir / "pwned"}};
          }};
}

// `tasc replay --vlm recorded --methods tasc-minus` on a dataset of the hammer-peg fixture whose
// recorded replies lack TASC-minus's pair query for hammer -> peg block.
BadCase pair_case(const std::string& name, std::vector<std::string> mentions) {
  return {name, [=](const fs::path& dir) {
            const fs::path s = copy_scene(kHammerPeg, dir / "dataset" / "hammer-peg-exact");
            write(s / "vlm/scene.txt",
                  "<output1>\n0-hammer\n1-peg block\n</output1>\n<output2>\n0-hit-1\n</output2>\n");
            write(s / "vlm/constraints/hammer__peg_block.txt", "<output>[[1, 2, -1]]</output>\n");
            write(s / "vlm/pairs/peg_block__hammer.txt", "<output>[[2, 2, 1]]</output>\n");
            const fs::path out = dir / "study";
            return Prepared{
                {"--log-level", "warn", "replay", "--dataset", (dir / "dataset").string(), "--vlm",
                 "recorded", "--methods", "tasc-minus", "--users", "1", "--out", out.string()},
                3,
                mentions,
                {out}};
          }};
}

// Any subcommand with fixed arguments; `{out}` in an argument is replaced by <dir>/out.
BadCase flag_case(const std::string& name, std::vector<std::string> args, int code,
                  std::vector<std::string> mentions) {
  return {name, [=](const fs::path& dir) {
            Prepared p{args, code, mentions, {dir / "out"}};
            for (auto& a : p.args)
              if (a == "{out}") a = (dir / "out").string();
            return p;
          }};
}

const char* kGoodScene =
    "<output1>\n0-hammer\n1-peg block\n</output1>\n<output2>\n0-hit-1\n</output2>\n";

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> c;
  // ---- check --scene: images ----
  c.push_back(scene_case("TruncatedPng",
                         [](const fs::path& s) {
                           const std::string b = slurp(s / "rgb.png");
                           write(s / "rgb.png", b.substr(0, b.size() / 2));
                         },
                         {"rgb.png", "PNG data"}));
  c.push_back(scene_case(
      "PngCutInsideHeader",
      [](const fs::path& s) { write(s / "depth.png", slurp(s / "depth.png").substr(0, 20)); },
      {"depth.png", "PNG header"}));
  c.push_back(
      scene_case("EmptyPng", [](const fs::path& s) { write(s / "rgb.png", ""); }, {"rgb.png"}));
  c.push_back(scene_case("DepthIs8Bit",
                         [](const fs::path& s) {
                           fs::copy_file(kPngFixtures / "gray8_32x24.png", s / "depth.png",
                                         fs::copy_options::overwrite_existing);
                         },
                         {"depth.png", "pixel format"}));
  c.push_back(scene_case("RgbIs16Bit",
                         [](const fs::path& s) {
                           fs::copy_file(kPngFixtures / "rgb16_32x24.png", s / "rgb.png",
                                         fs::copy_options::overwrite_existing);
                         },
                         {"rgb.png", "pixel format"}));
  c.push_back(scene_case("RgbDepthSizeMismatch",
                         [](const fs::path& s) {
                           fs::copy_file(kPngFixtures / "depth16_31x24.png", s / "depth.png",
                                         fs::copy_options::overwrite_existing);
                         },
                         {"depth.png", "image size"}));
  c.push_back(scene_case("MaskSizeMismatch",
                         [](const fs::path& s) {
                           fs::copy_file(kPngFixtures / "gray8_31x24.png", s / "masks/mug.png",
                                         fs::copy_options::overwrite_existing);
                         },
                         {"mug.png", "image size"}));
  // 46341^2 > 2^31 pixels: must be refused from the header, before any allocation.
  c.push_back(scene_case("ClaimedTwoGigapixelImage",
                         [](const fs::path& s) { claim_png_size(s / "rgb.png", 46341, 46341); },
                         {"rgb.png", "image size"}));
  c.push_back(scene_case("ClaimedZeroWidthImage",
                         [](const fs::path& s) { claim_png_size(s / "depth.png", 0, 24); },
                         {"depth.png"}));
  c.push_back(
      scene_case("LabelIdNotInTable",
                 [](const fs::path& s) {
                   fs::remove_all(s / "masks");
                   fs::copy_file(kPngFixtures / "labels_unknown_id.png", s / "labels.png");
                   edit_json_file(s / "scene.json", [](json& j) { j["labels"] = {{"1", "mug"}}; });
                 },
                 {"labels.png", "pixel"}));
  c.push_back(
      scene_case("MaskOfUnknownObject",
                 [](const fs::path& s) { fs::copy_file(s / "masks/mug.png", s / "masks/cup.png"); },
                 {"cup.png", "object"}));
  // ---- check --scene: scene.json ----
  c.push_back(scene_case("ZeroFocalLength",
                         [](const fs::path& s) {
                           edit_json_file(s / "scene.json",
                                          [](json& j) { j["camera"]["K"][0][0] = 0.0; });
                         },
                         {"scene.json", "/camera/K"}));
  c.push_back(scene_case("NonOrthonormalCameraRotation",
                         [](const fs::path& s) {
                           edit_json_file(s / "scene.json", [](json& j) {
                             j["camera"]["world_from_cam"][0][1] = 0.5;
                           });
                         },
                         {"scene.json", "/camera/world_from_cam"}));
  c.push_back(scene_case("InfInSceneJson",
                         [](const fs::path& s) {
                           std::string t = slurp(s / "scene.json");
                           const std::string key = "\"depth_scale\": 1000.0";
                           t.replace(t.find(key), key.size(), "\"depth_scale\": 1e999");
                           write(s / "scene.json", t);
                         },
                         {"scene.json", "number"}));
  c.push_back(scene_case("DeeplyNestedSceneJson",
                         [](const fs::path& s) { write(s / "scene.json", nested(100000)); },
                         {"scene.json", "nested"}));
  c.push_back(scene_case("MisspeltSceneJsonKey",
                         [](const fs::path& s) {
                           edit_json_file(s / "scene.json",
                                          [](json& j) { j["camera"]["depth_scal"] = 1000.0; });
                         },
                         {"scene.json", "depth_scal"}));
  c.push_back(scene_case("TruthAxisIndex3",
                         [](const fs::path& s) {
                           edit_json_file(s / "scene.json", [](json& j) {
                             j["ground_truth"]["relations"][0]["constraints"][0][0] = 3;
                           });
                         },
                         {"scene.json", "/ground_truth/relations/0/constraints/0/0"}));
  c.push_back(scene_case("TruthSign0",
                         [](const fs::path& s) {
                           edit_json_file(s / "scene.json", [](json& j) {
                             j["ground_truth"]["relations"][0]["constraints"][0][2] = 0;
                           });
                         },
                         {"scene.json", "/ground_truth/relations/0/constraints/0/2"}));
  c.push_back(scene_case("SceneJsonTruncated",
                         [](const fs::path& s) {
                           const std::string t = slurp(s / "scene.json");
                           write(s / "scene.json", t.substr(0, t.size() / 2));
                         },
                         {"scene.json"}));
  c.push_back(
      {"SceneFolderMissing", [](const fs::path& dir) {
         return Prepared{
             {"check", "--scene", (dir / "no-such-scene").string()}, 3, {"no-such-scene"}, {}};
       }});
  // No depth reading inside the valid range: the point cloud is empty, so no PLY is written.
  c.push_back({"EmptyPointCloud", [](const fs::path& dir) {
                 const fs::path ply = dir / "cloud.ply";
                 return Prepared{{"check", "--scene", kValidScene.string(), "--ply", ply.string(),
                                  "--min-depth", "50", "--max-depth", "60"},
                                 3,
                                 {"depth", "no valid depth"},
                                 {ply}};
               }});
  c.push_back({"PlyFolderNotWritable", [](const fs::path& dir) {
                 const fs::path ply = unwritable(dir) / "cloud.ply";
                 return Prepared{{"check", "--scene", kValidScene.string(), "--ply", ply.string()},
                                 1,
                                 {"a-file", "cannot create"},
                                 {ply}};
               }});
  // ---- check --capture ----
  c.push_back(capture_case("IntrinsicsZeroFocal",
                           [] {
                             json j = valid_intrinsics();
                             j["fx"] = 0.0;
                             return j.dump();
                           }(),
                           {"intrinsics.json", "fx"}));
  c.push_back(capture_case("IntrinsicsFocalAsText",
                           [] {
                             json j = valid_intrinsics();
                             j["fy"] = "nan";
                             return j.dump();
                           }(),
                           {"intrinsics.json", "fy"}));
  c.push_back(capture_case("IntrinsicsMissingHeight",
                           [] {
                             json j = valid_intrinsics();
                             j.erase("height");
                             return j.dump();
                           }(),
                           {"intrinsics.json", "height"}));
  c.push_back(capture_case("IntrinsicsNotJson", "fx = 30\n", {"intrinsics.json"}));
  c.push_back(capture_case("CaptureRgbIsGray", valid_intrinsics().dump(),
                           {"gray8_32x24.png", "pixel format"}, "gray8_32x24.png"));
  // ---- build-graph --capture: depth the grounding cannot use ----
  c.push_back(grounding_case(
      "CaptureDepthAllZero", 64, 48,
      [](const fs::path& p, int w, int h) {
        write_png_gray16(p, w, h, std::vector<std::uint16_t>(static_cast<std::size_t>(w * h), 0));
      },
      {"depth", "no valid depth"}));
  // Depths uniform in 0.5..2.5 m: no plane holds 4 % of the points within 1 cm.
  c.push_back(grounding_case("CaptureDepthWithoutPlane", 320, 240,
                             [](const fs::path& p, int w, int h) {
                               Rng rng(15);
                               std::vector<std::uint16_t> d(static_cast<std::size_t>(w * h));
                               for (auto& x : d)
                                 x = static_cast<std::uint16_t>(rng.uniform_int(500, 2500));
                               write_png_gray16(p, w, h, d);
                             },
                             {"plane"}));
  c.push_back(grounding_case(
      "CaptureDepthNot16Bit", 32, 24,
      [](const fs::path& p, int, int) { fs::copy_file(kPngFixtures / "gray8_32x24.png", p); },
      {"depth.png", "pixel format"}));
  // ---- check --trace ----
  c.push_back(trace_case("TraceNaN",
                         trace_with_row(1, "0.05,nan,0,0,0,0,0,none,,0.405,0,0.3,1,0,0,0\n"),
                         {"trial.csv", "line 3", "u_x"}));
  c.push_back(trace_case("TraceInf",
                         trace_with_row(2, "0.1,0.1,0,0,0,0,0,close,,0.41,0,inf,1,0,0,0\n"),
                         {"trial.csv", "line 4", "eef_z"}));
  c.push_back(trace_case("TraceTimeGoesBackwards",
                         trace_with_row(2, "0.01,0.1,0,0,0,0,0,close,,0.41,0,0.3,1,0,0,0\n"),
                         {"trial.csv", "line 4", "t_s"}));
  c.push_back(trace_case("TraceNonUnitQuaternion",
                         trace_with_row(0, "0,0.1,0,0,0,0,0,none,,0.4,0,0.3,2,0,0,0\n"),
                         {"trial.csv", "line 2", "eef_q"}));
  c.push_back(
      trace_case("TraceShortRow", trace_with_row(1, "0.05,0.1,0,0\n"), {"trial.csv", "line 3"}));
  c.push_back(trace_case("TraceUnknownGripper",
                         trace_with_row(1, "0.05,0.1,0,0,0,0,0,squeeze,,0.405,0,0.3,1,0,0,0\n"),
                         {"trial.csv", "line 3", "gripper"}));
  c.push_back(trace_case("TraceEmptyFile", "", {"trial.csv"}));
  c.push_back(trace_case("TraceUnknownColumn", "t_s,bogus\n0,1\n", {"trial.csv", "bogus"}));
  c.push_back({"RecordingPythonTuple", [](const fs::path& dir) {
                 std::string t = slurp(kRecording);
                 const std::string cell = "\"[0.1, 0.0, -0.2, 0, 0, 0.5]\"";
                 t.replace(t.find(cell), cell.size(), "\"(0.1, 0.0, -0.2, 0, 0, 0.5)\"");
                 write(dir / "rec.csv", t);
                 return Prepared{
                     {"check", "--trace", (dir / "rec.csv").string(), "--format", "tasc-recording"},
                     3,
                     {"rec.csv", "line 3", "user_action"},
                     {}};
               }});
  c.push_back({"RecordingNonRigidPose", [](const fs::path& dir) {
                 std::string t = slurp(kRecording);
                 const std::string cell = "[[1, 0, 0, 0.5], [0, 1, 0, 0]";
                 t.replace(t.find(cell), cell.size(), "[[2, 0, 0, 0.5], [0, 1, 0, 0]");
                 write(dir / "rec.csv", t);
                 return Prepared{
                     {"check", "--trace", (dir / "rec.csv").string(), "--format", "tasc-recording"},
                     3,
                     {"rec.csv", "line 2", "eef_pose"},
                     {}};
               }});
  c.push_back(flag_case("CheckUnknownTraceFormat",
                        {"check", "--trace", kRecording.string(), "--format", "xml"}, 2,
                        {"--format"}));
  c.push_back(flag_case("CheckNoInput", {"check"}, 2, {"--scene"}));
  // ---- fk / ik ----
  c.push_back(flag_case("FkSixJoints", {"fk", "--q", "0,0,0,-1.5,0,1.5"}, 2, {"--q"}));
  c.push_back(flag_case("FkNaNJoint", {"fk", "--q", "0,nan,0,-1.5,0,1.5,0.7"}, 2, {"--q"}));
  c.push_back(flag_case("FkUnknownLimitSet",
                        {"fk", "--q", "0,0,0,-1.5,0,1.5,0.7", "--limits", "loose"}, 2,
                        {"--limits"}));
  c.push_back(flag_case("IkZeroQuaternion",
                        {"ik", "--position", "0.4,0,0.4", "--quaternion", "0,0,0,0"}, 2,
                        {"--quaternion"}));
  c.push_back(flag_case("IkInfPosition",
                        {"ik", "--position", "inf,0,0.4", "--quaternion", "0,1,0,0"}, 2,
                        {"--position"}));
  c.push_back(
      flag_case("IkZeroSeeds",
                {"ik", "--position", "0.4,0,0.4", "--quaternion", "0,1,0,0", "--max-seeds", "0"}, 2,
                {"--max-seeds"}));
  // ---- kinematics-demo ----
  c.push_back(
      {"DemoOutNotWritable", [](const fs::path& dir) {
         const fs::path out = unwritable(dir);
         return Prepared{
             {"kinematics-demo", "--out", out.string()}, 1, {"a-file", "cannot create"}, {out}};
       }});
  c.push_back(flag_case("DemoSquareTooLarge",
                        {"kinematics-demo", "--out", "{out}", "--side-m", "2"}, 2, {"--side-m"}));
  c.push_back(flag_case("DemoNegativeRate",
                        {"kinematics-demo", "--out", "{out}", "--rate-hz", "-5"}, 2,
                        {"--rate-hz"}));
  c.push_back(flag_case("DemoUnknownFlag", {"kinematics-demo", "--out", "{out}", "--speed", "3"}, 2,
                        {"--speed"}));
  // ---- synth ----
  c.push_back(flag_case("SynthUnknownTask", {"synth", "--task", "juggle", "--out", "{out}"}, 2,
                        {"juggle"}));
  c.push_back(flag_case("SynthZeroObjects", {"synth", "--n-objects", "0", "--out", "{out}"}, 2,
                        {"--n-objects"}));
  c.push_back(flag_case("SynthNegativeSeed",
                        {"synth", "--task", "marker-mug", "--seed", "-1", "--out", "{out}"}, 2,
                        {"--seed"}));
  c.push_back(flag_case("SynthUnknownObjectCategory",
                        {"synth", "--objects", "mug,unicorn", "--out", "{out}"}, 2, {"unicorn"}));
  c.push_back({"SynthOutNotWritable", [](const fs::path& dir) {
                 const fs::path out = unwritable(dir);
                 return Prepared{{"synth", "--task", "marker-mug", "--width", "64", "--height",
                                  "48", "--out", out.string()},
                                 1,
                                 {"a-file", "cannot create"},
                                 {out}};
               }});
  c.push_back({"SynthManifestDeeplyNested", [](const fs::path& dir) {
                 write(dir / "manifest.json", "{\"scenes\": " + nested(5000) + "}");
                 return Prepared{{"synth", "--manifest", (dir / "manifest.json").string(), "--out",
                                  (dir / "out").string()},
                                 3,
                                 {"manifest.json", "nested"},
                                 {dir / "out"}};
               }});
  c.push_back({"SynthManifestUnknownTask", [](const fs::path& dir) {
                 write(dir / "manifest.json",
                       R"({"name": "bad", "scenes": [{"id": "s0", "seed": 1, "task": "juggle"}]})");
                 return Prepared{{"synth", "--manifest", (dir / "manifest.json").string(), "--out",
                                  (dir / "out").string()},
                                 3,
                                 {"manifest.json", "/scenes/0"},
                                 {dir / "out"}};
               }});
  // ---- build-graph ----
  // Model text is data: a reply holding code is rejected as malformed, never run.
  c.push_back(vlm_case("VlmReplyWithCode", "```python\nimport os\nos.system('touch pwned')\n```\n",
                       "", {"scene.txt"}));
  c.push_back(
      vlm_case("VlmReplyObjectIndexUnknown",
               "<output1>\n0-hammer\n1-peg block\n</output1>\n<output2>\n0-hit-7\n</output2>\n", "",
               {"scene.txt"}));
  c.push_back(pair_case("RecordedPairReplyMissing",
                        {"vlm/pairs/hammer__peg_block.txt", "pair hammer -> peg block"}));
  c.push_back(vlm_case("VlmConstraintAxisIndex3", kGoodScene, "<output>[[3, 0, 1]]</output>\n",
                       {"hammer__peg_block.txt"}));
  c.push_back(vlm_case("VlmConstraintSign0", kGoodScene, "<output>[[2, 2, 0]]</output>\n",
                       {"hammer__peg_block.txt"}));
  // Found by fuzz_vlm_constraint_reply (tests/data/bad/fuzz/): a number far outside int range was
  // cast to an integer before its range was checked (undefined behaviour).
  c.push_back(vlm_case("VlmConstraintHugeNumber", kGoodScene, "```json\n[[2, 0, 8.8e87]]\n```\n",
                       {"hammer__peg_block.txt"}));
  c.push_back(
      flag_case("BuildGraphUnknownVlm",
                {"build-graph", "--scene", kHammerPeg.string(), "--out", "{out}", "--vlm", "gpt-9"},
                2, {"--vlm", "gpt-9"}));
  c.push_back(flag_case(
      "BuildGraphUnknownAxesMethod",
      {"build-graph", "--scene", kHammerPeg.string(), "--out", "{out}", "--axes", "magic"}, 2,
      {"magic"}));
  c.push_back(flag_case("BuildGraphTwoInputs",
                        {"build-graph", "--scene", kHammerPeg.string(), "--dataset",
                         kHammerPeg.string(), "--out", "{out}"},
                        2, {"--scene"}));
  c.push_back({"BuildGraphEmptyDataset", [](const fs::path& dir) {
                 fs::create_directories(dir / "empty");
                 return Prepared{{"build-graph", "--dataset", (dir / "empty").string(), "--out",
                                  (dir / "out").string()},
                                 3,
                                 {"empty"},
                                 {dir / "out"}};
               }});
  c.push_back({"BuildGraphOutNotWritable", [](const fs::path& dir) {
                 const fs::path out = unwritable(dir);
                 return Prepared{{"build-graph", "--scene", kHammerPeg.string(), "--out",
                                  out.string(), "--vlm", "oracle"},
                                 1,
                                 {"a-file", "cannot create"},
                                 {out}};
               }});
  // ---- infer: graph.json ----
  c.push_back(
      graph_case("GraphDuplicateNodeIds", [](json& g) { g["nodes"][1]["id"] = "mug"; }, {"mug"}));
  c.push_back(graph_case("GraphEdgeToMissingNode",
                         [](json& g) { g["edges"][0]["target"] = "bowl"; }, {"bowl"}));
  c.push_back(graph_case("GraphAxisIndex3", [](json& g) { g["edges"][0]["constraints"][0][1] = 3; },
                         {"/edges/0"}));
  c.push_back(graph_case("GraphSign0", [](json& g) { g["edges"][0]["constraints"][0][2] = 0; },
                         {"/edges/0"}));
  c.push_back(
      graph_case("GraphSelfEdge", [](json& g) { g["edges"][0]["target"] = "mug"; }, {"/edges/0"}));
  c.push_back(graph_case("GraphNonOrthonormalAxes",
                         [](json& g) {
                           g["nodes"][0]["axes"][0] = {1, 1, 0};
                         },
                         {"/nodes/0"}));
  c.push_back(graph_case("GraphNegativePointCount",
                         [](json& g) { g["nodes"][0]["point_count"] = -4; },
                         {"/nodes/0/point_count"}));
  c.push_back(graph_case("GraphTooManyNodes",
                         [](json& g) {
                           json n = g["nodes"][0];
                           g["nodes"] = json::array();
                           for (int i = 0; i < 1001; ++i) {
                             n["id"] = "n" + std::to_string(i);
                             g["nodes"].push_back(n);
                           }
                           g["edges"] = json::array();
                         },
                         {"/nodes"}));
  c.push_back(
      graph_case("GraphWrongFormat", [](json& g) { g["format"] = "tasc-scene/1"; }, {"/format"}));
  c.push_back(infer_case("GraphDeeplyNested", "{\"nodes\": " + nested(10000) + "}", valid_trace(),
                         {"graph.json", "nested"}));
  c.push_back(infer_case("GraphTruncated", valid_graph().dump(1).substr(0, 200), valid_trace(),
                         {"graph.json"}));
  c.push_back(infer_case("InferTraceTimeGoesBackwards", valid_graph().dump(),
                         trace_with_row(1, "0,0.1,0,0,0,0,0,none,,0.405,0,0.3,1,0,0,0\n"),
                         {"trial.csv", "t_s"}));
  c.push_back(
      infer_case("InferTraceHeaderOnly", valid_graph().dump(), kTraceHeader, {"trial.csv"}));
  c.push_back(infer_case("InferUnknownModel", valid_graph().dump(), valid_trace(), {"--model"},
                         {"--model", "oracle"}, 2));
  c.push_back(infer_case("InferZeroRationality", valid_graph().dump(), valid_trace(),
                         {"--rationality"}, {"--rationality", "0"}, 2));
  c.push_back({"InferOutNotWritable", [](const fs::path& dir) {
                 write(dir / "graph.json", valid_graph().dump());
                 write(dir / "trial.csv", valid_trace());
                 const fs::path out = unwritable(dir);
                 return Prepared{{"infer", "--graph", (dir / "graph.json").string(), "--trace",
                                  (dir / "trial.csv").string(), "--out", out.string()},
                                 1,
                                 {"a-file", "cannot create"},
                                 {out}};
               }});
  // ---- solve-align ----
  c.push_back(align_case("AlignUnknownSolver", valid_graph().dump(), {"--solver"},
                         {"--solver", "magic"}, 2));
  c.push_back(align_case("AlignMissingEdge", valid_graph().dump(), {"graph.json", "edges"},
                         {"--actor", "plate", "--target", "mug"}));
  c.push_back(align_case("AlignInfInGraph",
                         [] {
                           std::string t = valid_graph().dump();
                           const std::string key = "\"centre_m\":[0.45,0.05,0.05]";
                           t.replace(t.find(key), key.size(), "\"centre_m\":[0.45,1e999,0.05]");
                           return t;
                         }(),
                         {"graph.json", "number"}));
  c.push_back(align_case("AlignZeroEefQuaternion", valid_graph().dump(), {"--eef-quaternion"},
                         {"--eef-quaternion", "0,0,0,0"}, 2));
  c.push_back({"AlignOutNotWritable", [](const fs::path& dir) {
                 write(dir / "graph.json", valid_graph().dump());
                 const fs::path out = unwritable(dir) / "align.csv";
                 return Prepared{{"solve-align", "--graph", (dir / "graph.json").string(), "--out",
                                  out.string()},
                                 1,
                                 {"a-file", "cannot create"},
                                 {out}};
               }});
  // ---- resource limits (docs/formats.md, "Limits") ----
  // A sparse 257 MiB file: refused from its size, before any byte is read.
  c.push_back(
      {"TraceOverFileSizeLimit", [](const fs::path& dir) {
         write(dir / "trial.csv", kTraceHeader);
         fs::resize_file(dir / "trial.csv", (std::uintmax_t{256} << 20) + 1);
         return Prepared{
             {"check", "--trace", (dir / "trial.csv").string()}, 3, {"trial.csv", "file size"}, {}};
       }});
  // One line of 16 Mi + 1 empty cells (16 MB of commas): refused while splitting.
  c.push_back({"CsvOverCellLimit", [](const fs::path& dir) {
                 write(dir / "trial.csv", std::string((std::size_t{16} << 20) + 1, ',') + "\n");
                 return Prepared{{"check", "--trace", (dir / "trial.csv").string()},
                                 3,
                                 {"trial.csv", "line 1", "cells"},
                                 {}};
               }});
  c.push_back({"GraphOverJsonSizeLimit", [](const fs::path& dir) {
                 std::string g = valid_graph().dump();
                 g.insert(g.size() - 1,
                          ", \"pad\": \"" + std::string((std::size_t{64} << 20) + 1, 'x') + "\"");
                 write(dir / "graph.json", g);
                 write(dir / "trial.csv", valid_trace());
                 return Prepared{{"infer", "--graph", (dir / "graph.json").string(), "--trace",
                                  (dir / "trial.csv").string(), "--out", (dir / "out").string()},
                                 3,
                                 {"graph.json", "size"},
                                 {dir / "out"}};
               }});
  // ---- global ----
  c.push_back(flag_case("UnknownSubcommand", {"teleport"}, 2, {"subcommand"}));
  c.push_back(flag_case("UnknownLogLevel",
                        {"--log-level", "loud", "fk", "--q", "0,0,0,-1.5,0,1.5,0.7"}, 2, {"loud"}));
  // ---- replay (issue 6) ----
  const std::string synth_data = (kSource / "tests/data/synth").string();
  c.push_back(flag_case("ReplayShardThreeOfTwo",
                        {"replay", "--dataset", synth_data, "--out", "{out}", "--shard", "3/2"}, 2,
                        {"--shard", "3/2"}));
  c.push_back(
      flag_case("ReplayUnknownMethod",
                {"replay", "--dataset", synth_data, "--out", "{out}", "--methods", "teleop,magic"},
                2, {"--methods", "magic"}));
  c.push_back(flag_case("ReplayZeroUsers",
                        {"replay", "--dataset", synth_data, "--out", "{out}", "--users", "0"}, 2,
                        {"--users"}));
  c.push_back({"ReplayTraceIsNotATrace", [](const fs::path& dir) {
                 write(dir / "trials.csv",
                       kTrialsHeader + "marker-mug,tasc,s0,1,keyboard,1,,12,0.8,40,3,0.5,0.9\n");
                 return Prepared{{"replay", "--trace", (dir / "trials.csv").string(), "--scene",
                                  kValidScene.string(), "--out", (dir / "out").string()},
                                 3,
                                 {"trials.csv", "column"},
                                 {dir / "out"}};
               }});
  // A logged trace whose arm starts beyond the FR3 limits (joint 4 at 0 rad; the conservative
  // range is [-2.7714, -0.4226]): refused before anything is re-executed. Commands that would
  // drive the arm past a limit are not bad input: the IK stops at the bound, and the limit guard
  // checks every step (a violation would be a bug, exit 1; tests/sim).
  c.push_back({"ReplayTraceJointBeyondLimits", [](const fs::path& dir) {
                 write(
                     dir / "trial.csv",
                     "t_s,u_x,u_y,u_z,w_x,w_y,w_z,gripper,events,eef_x,eef_y,eef_z,eef_qw,eef_qx,"
                     "eef_qy,eef_qz,"
                     "q1,q2,q3,q4,q5,q6,q7\n"
                     "0,0,0,0,0,0,0,none,,0.3,0,0.5,1,0,0,0,0,-0.7854,0,0,0,1.5708,0.7854\n"
                     "0.05,0.1,0,0,0,0,0,none,,0.3,0,0.5,1,0,0,0,0,-0.7854,0,0,0,1.5708,0.7854\n");
                 return Prepared{{"replay", "--trace", (dir / "trial.csv").string(), "--scene",
                                  (kSource / "tests/data/synth/marker-mug-oblique").string(),
                                  "--method", "teleop", "--out", (dir / "out").string()},
                                 3,
                                 {"trial.csv", "q4"},
                                 {dir / "out"}};
               }});
  // ---- user profiles (issue 14) ----
  const auto profile_case = [&](const char* name, std::string text, std::string key) {
    return BadCase{name, [=](const fs::path& dir) {
                     if (!text.empty()) write(dir / "user.yaml", text);
                     return Prepared{
                         {"replay", "--dataset", synth_data, "--users", "1", "--user-profile",
                          (dir / "user.yaml").string(), "--out", (dir / "out").string()},
                         3,
                         {"user.yaml", key},
                         {dir / "out"}};
                   }};
  };
  c.push_back(profile_case("ReplayProfileUnknownKey", "model: keyboard\nthink_pause_mean: 2\n",
                           "think_pause_mean"));
  c.push_back(profile_case("ReplayProfileValueOutOfRange", "wrong_key_probability: 1.5\n",
                           "wrong_key_probability"));
  c.push_back(profile_case("ReplayProfileMissing", "", "file"));
  c.push_back(profile_case("ReplayProfileNotANumber", "hold_mean_s: long\n", "hold_mean_s"));
  c.push_back({"CalibrateTargetsNegative", [](const fs::path& dir) {
                 write(dir / "targets.csv",
                       "task,completion_time_s,path_length_m,inputs\nbanana-plate,-5,1.5,100\n");
                 return Prepared{
                     {"calibrate-user", "--dataset", (kSource / "tests/data/synth").string(),
                      "--targets", (dir / "targets.csv").string(), "--out", (dir / "out").string()},
                     3,
                     {"targets.csv", "completion_time_s"},
                     {dir / "out"}};
               }});
  // ---- replay of a pose-only log (issue 16): the authors' recording, track mode ----
  // Each: one defect in the committed recording fixture; the line names the file, the frame and
  // the column. The fixture's own first pose (z up, 1.06 m from robosuite's base) is unreachable.
  const auto recording_case = [](const std::string& name, const std::string& from,
                                 const std::string& to, std::vector<std::string> mentions) {
    return BadCase{name, [=](const fs::path& dir) {
                     std::string t = slurp(kRecording);
                     if (!from.empty()) t.replace(t.find(from), from.size(), to);
                     write(dir / "rec.csv", t);
                     return Prepared{{"replay", "--trace", (dir / "rec.csv").string(), "--format",
                                      "tasc-recording", "--replay-mode", "track", "--out",
                                      (dir / "out").string()},
                                     3,
                                     mentions,
                                     {dir / "out"}};
                   }};
  };
  c.push_back(recording_case("ReplayRecordingNonOrthonormalRotation",
                             "[[1, 0, 0, 0.5], [0, 1, 0, 0]", "[[1, 0.2, 0, 0.5], [0, 1, 0, 0]",
                             {"rec.csv", "frame 0", "eef_pose", "orthonormal"}));
  c.push_back(recording_case("ReplayRecordingNaNTime", "1,0.05,", "1,NaN,",
                             {"rec.csv", "frame 1", "time_elapsed"}));
  c.push_back(recording_case("ReplayRecordingNaNInPose", "[[0, -1, 0, 0.503]", "[[0, -1, 0, NaN]",
                             {"rec.csv", "frame 1", "eef_pose"}));
  c.push_back(recording_case("ReplayRecordingMissingColumn", "frame_id,time_elapsed,",
                             "frame_id,time,", {"rec.csv", "header", "time_elapsed"}));
  c.push_back(recording_case("ReplayRecordingTimeNotIncreasing", "2,0.1,", "2,0.05,",
                             {"rec.csv", "frame 2", "time_elapsed"}));
  c.push_back(recording_case("ReplayRecordingUnreachableFirstPose", "", "",
                             {"rec.csv", "frame 0", "eef_pose", "unreachable"}));
  c.push_back(flag_case(
      "ReplayUnknownReplayMode",
      {"replay", "--trace", kRecording.string(), "--replay-mode", "teleport", "--out", "{out}"}, 2,
      {"--replay-mode", "teleport"}));
  c.push_back(flag_case("ReplayQ0OutsideLimits",
                        {"replay", "--trace", kRecording.string(), "--replay-mode", "track", "--q0",
                         "0,0,0,0,0,1.5,0.7", "--out", "{out}"},
                        2, {"--q0"}));
  c.push_back(
      flag_case("ExportUnknownFormat",
                {"export", "--trace", kRecording.string(), "--format", "bag", "--out", "{out}"}, 2,
                {"--format", "bag"}));
  c.push_back({"ExportRecordingIsNotOurTrace", [](const fs::path& dir) {
                 return Prepared{
                     {"export", "--trace", kRecording.string(), "--out", (dir / "x.csv").string()},
                     3,
                     {"tasc_recording_small.csv", "column"},
                     {dir / "x.csv"}};
               }});
  // ---- score (issue 7) ----
  c.push_back({"ScoreUnknownCsvHeader", [](const fs::path& dir) {
                 write(dir / "x.csv", "a,b,c\n1,2,3\n");
                 return Prepared{
                     {"score", "--in", (dir / "x.csv").string(), "--out", (dir / "out").string()},
                     3,
                     {"x.csv", "header"},
                     {dir / "out"}};
               }});
  c.push_back({"ScoreTrialsInf", [](const fs::path& dir) {
                 write(dir / "trials.csv",
                       kTrialsHeader + "marker-mug,tasc,s0,1,keyboard,1,,inf,0.8,40,3,0.5,0.9\n");
                 return Prepared{{"score", "--in", (dir / "trials.csv").string(), "--out",
                                  (dir / "out").string()},
                                 3,
                                 {"trials.csv", "line 2", "completion_time_s"},
                                 {dir / "out"}};
               }});
  c.push_back({"ScoreToleranceWithoutBaseline", [](const fs::path& dir) {
                 write(dir / "trials.csv",
                       kTrialsHeader + "marker-mug,tasc,s0,1,keyboard,1,,12,0.8,40,3,0.5,0.9\n");
                 return Prepared{{"score", "--in", (dir / "trials.csv").string(), "--out",
                                  (dir / "out").string(), "--tolerances",
                                  (kSource / "configs/regression.yaml").string()},
                                 2,
                                 {"--baseline"},
                                 {dir / "out"}};
               }});
  c.push_back({"ScoreBadTolerancesYaml", [](const fs::path& dir) {
                 // Teleop and tasc trials of one cell, so that scoring itself has nothing to warn
                 // about.
                 write(dir / "trials.csv",
                       kTrialsHeader + "marker-mug,tasc,s0,1,keyboard,1,,12,0.8,40,3,0.5,0.9\n" +
                           "marker-mug,teleop,s0,1,keyboard,1,,20,1.1,90,30,0,\n");
                 write(dir / "baseline.csv", "metric,value\nx,1\n");
                 write(dir / "tolerances.yaml", "rules:\n  - metric: [unclosed\n");
                 return Prepared{
                     {"score", "--in", (dir / "trials.csv").string(), "--out",
                      (dir / "out").string(), "--baseline", (dir / "baseline.csv").string(),
                      "--tolerances", (dir / "tolerances.yaml").string()},
                     3,
                     {"tolerances.yaml", "line 3"},
                     {dir / "out"}};
               }});
  return c;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, OneLineErrorExitCodeAndNoOutput) {
  TempDir dir;
  const Prepared p = GetParam().prepare(dir.path());
  const RunResult r = run_tasc(p.args);
  if (std::getenv("TASC_BADINPUT_SHOW"))
    std::cout << "  [" << r.exit_code << "] " << r.err;  // for reviewing messages
  EXPECT_EQ(r.exit_code, p.exit_code) << r.err;
  // Exactly one line, ending in a newline, in the "tasc: <kind>: ..." form of cli/main.cpp.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(r.err.empty() || r.err.back() != '\n') << r.err;
  EXPECT_EQ(r.err.rfind("tasc: ", 0), 0u) << r.err;
  for (const std::string& m : p.mentions)
    EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  for (const fs::path& a : p.absent) EXPECT_FALSE(fs::exists(a)) << a;
  // No temporary sibling (".<name>.tmp.<pid>.<n>") of any output either.
  for (const fs::path& a : p.absent) {
    std::error_code ec;
    if (!fs::is_directory(a.parent_path(), ec)) continue;
    for (const auto& e : fs::directory_iterator(a.parent_path(), ec))
      EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return i.param.name; });

TEST(BadInputCorpus, HasAtLeastFortyDistinctCases) {
  const auto cases = bad_cases();
  EXPECT_GE(cases.size(), 40u);
  std::vector<std::string> names;
  for (const auto& c : cases) names.push_back(c.name);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(std::adjacent_find(names.begin(), names.end()), names.end());
}

// The valid bases the cases are made from are accepted: each case fails because of its defect.
TEST(BadInputBases, ValidSceneTraceGraphAndCaptureAreAccepted) {
  TempDir dir;
  RunResult r = run_tasc({"check", "--scene", kValidScene.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  write(dir / "trial.csv", valid_trace());
  r = run_tasc({"check", "--trace", (dir / "trial.csv").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  write(dir / "intrinsics.json", valid_intrinsics().dump());
  r = run_tasc({"check", "--capture-rgb", (kValidScene / "rgb.png").string(), "--capture-depth",
                (kValidScene / "depth.png").string(), "--intrinsics",
                (dir / "intrinsics.json").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  write(dir / "graph.json", valid_graph().dump(1));
  r = run_tasc({"infer", "--graph", (dir / "graph.json").string(), "--trace",
                (dir / "trial.csv").string(), "--out", (dir / "infer").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = run_tasc({"solve-align", "--graph", (dir / "graph.json").string(), "--out",
                (dir / "align.csv").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "align.csv"));
}

TEST(BadInputBases, RecordedRepliesWithoutDefectsBuildAGraph) {
  TempDir dir;
  const fs::path s = copy_scene(kHammerPeg, dir / "hammer-peg-exact");
  write(s / "vlm/scene.txt", kGoodScene);
  write(s / "vlm/constraints/hammer__peg_block.txt", "<output>[[2, 2, -1]]</output>\n");
  const RunResult r = run_tasc({"build-graph", "--scene", s.string(), "--out",
                                (dir / "graphs").string(), "--vlm", "recorded"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "graphs/hammer-peg-exact/graph.json"));
}

}  // namespace
}  // namespace tasc::test
