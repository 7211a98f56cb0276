// `tasc check`: JSON summaries of a valid scene, capture and trace (values checked against
// independent counts), and for every malformed scene and trace: exit 3, nothing on stdout,
// exactly one stderr line naming the file, and no --ply output left behind.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>

#include "scene/bad_scene_cases.hpp"
#include "support/test_support.hpp"
#include "trace/bad_trace_cases.hpp"

namespace fs = std::filesystem;
using tasc::test::run_tasc;
using tasc::test::TempDir;

namespace {

fs::path valid_scene() { return tasc::test::bad_scene_data() / "valid"; }

// Each run of the binary costs ~0.4 s (mostly loading OpenCV's shared libraries), so by default
// the CLI runs a representative subset (one per kind of check: file, PNG structure, pixel format,
// size, intrinsics, pose, ids, axis, number, and each trace row problem); the library tests cover
// every case. TASC_CLI_ALL_CASES=1 runs them all.
const std::set<std::string> kCliSubset = {
    "MissingRgb",        "TruncatedDepth",      "RgbIsGray",         "DepthIs8Bit",
    "DepthSizeMismatch", "HugeClaimedSize",     "NonPositiveFocal",  "NonRigidObjectPose",
    "UnknownLabelId",    "AxisIndexOutOfRange", "NonFiniteNumber",   "NaNCommand",
    "TimeGoesBack",      "ExtraCell",           "NonUnitQuaternion", "RecPythonDict",
    "RecNonRigidPose"};

template <typename Case>
std::vector<Case> cli_cases(std::vector<Case> all) {
  if (std::getenv("TASC_CLI_ALL_CASES")) return all;
  std::vector<Case> out;
  for (auto& c : all)
    if (kCliSubset.count(c.name)) out.push_back(std::move(c));
  return out;
}

void expect_one_bad_input_line(const tasc::test::RunResult& r, const std::string& file) {
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(tasc::test::count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("tasc: bad input: " + file + ": ", 0), 0u) << r.err;
}

}  // namespace

TEST(CliCheck, ValidSceneSummaryAndPly) {
  TempDir out;
  const auto r =
      run_tasc({"check", "--scene", valid_scene().string(), "--ply", (out / "c.ply").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["width_px"], 32);
  EXPECT_EQ(j["height_px"], 24);
  // Independent count: the fixture's depth has a 3 x 2 hole, everything else reads 0.8..1.1 m.
  EXPECT_EQ(j["depth"]["valid_px"], 32 * 24 - 6);
  EXPECT_EQ(j["objects"].size(), 2u);
  EXPECT_EQ(j["relations"][0]["action"], "place on");
  EXPECT_EQ(j["relations"][0]["constraints"][1], nlohmann::json({0, 1, -1}));
  const std::string ply = tasc::test::slurp(out / "c.ply");
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(ply.find("element vertex 762\n"), std::string::npos);
}

TEST(CliCheck, ValidTraceSummary) {
  TempDir tmp;
  tasc::test::spit(tmp / "t.csv", tasc::test::to_csv(tasc::test::valid_trace_cells()));
  const auto r = run_tasc({"check", "--trace", (tmp / "t.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["ticks"], 3);
  EXPECT_EQ(j["inputs"], 2);
  EXPECT_NEAR(j["path_length_m"].get<double>(), 0.4 + 1.2, 1e-12);  // hand-computed EEF steps
  EXPECT_NEAR(j["duration_s"].get<double>(), 0.1, 1e-15);
}

TEST(CliCheck, RecordingFormatIsSelectedByFlag) {
  const fs::path rec = fs::path(TASC_SOURCE_DIR) / "tests/data/traces/tasc_recording_small.csv";
  const auto r = run_tasc({"check", "--trace", rec.string(), "--format", "tasc-recording"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["inputs"], 1);
  // Read as our format, the recording's columns are unknown: bad input, not a crash.
  expect_one_bad_input_line(run_tasc({"check", "--trace", rec.string()}), rec.string());
}

TEST(CliCheck, UsageErrors) {
  EXPECT_EQ(run_tasc({"check"}).exit_code, 2);
  EXPECT_EQ(run_tasc({"check", "--scene", "a", "--trace", "b"}).exit_code, 2);
  EXPECT_EQ(run_tasc({"check", "--capture-rgb", "a.png"}).exit_code, 2);
  EXPECT_EQ(run_tasc({"check", "--trace", "t.csv", "--format", "xml"}).exit_code, 2);
}

class CliBadScene : public ::testing::TestWithParam<tasc::test::BadSceneCase> {};

TEST_P(CliBadScene, ExitThreeOneLineNoPly) {
  const auto& c = GetParam();
  TempDir tmp, out;
  const fs::path folder = tmp / "scene";
  fs::copy(valid_scene(), folder, fs::copy_options::recursive);
  c.mutate(folder);
  const auto r =
      run_tasc({"check", "--scene", folder.string(), "--ply", (out / "cloud.ply").string()});
  expect_one_bad_input_line(r, c.file.empty() ? folder.string() : (folder / c.file).string());
  if (!c.field.empty()) {
    EXPECT_NE(r.err.find(": " + c.field + ": "), std::string::npos) << r.err;
  }
  EXPECT_TRUE(fs::is_empty(out.path()));  // neither the PLY nor a temporary
}

INSTANTIATE_TEST_SUITE_P(Cases, CliBadScene,
                         ::testing::ValuesIn(cli_cases(tasc::test::bad_scene_cases())),
                         [](const ::testing::TestParamInfo<tasc::test::BadSceneCase>& i) {
                           return i.param.name;
                         });

class CliBadTrace : public ::testing::TestWithParam<tasc::test::BadTraceCase> {};

TEST_P(CliBadTrace, ExitThreeOneLine) {
  const auto& c = GetParam();
  tasc::test::CellTable cells =
      c.recording ? tasc::test::valid_recording_cells() : tasc::test::valid_trace_cells();
  c.mutate(cells);
  TempDir tmp;
  const fs::path path = tmp / "trace.csv";
  tasc::test::spit(path, tasc::test::to_csv(cells));
  const auto r = run_tasc(
      {"check", "--trace", path.string(), "--format", c.recording ? "tasc-recording" : "tasc"});
  expect_one_bad_input_line(r, path.string());
  EXPECT_NE(r.err.find(": " + c.field + ": "), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(Cases, CliBadTrace,
                         ::testing::ValuesIn(cli_cases(tasc::test::bad_trace_cases())),
                         [](const ::testing::TestParamInfo<tasc::test::BadTraceCase>& i) {
                           return i.param.name;
                         });

TEST(CliCheck, CaptureWithPly) {
  const fs::path dir = fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "real-captures";
  if (!fs::exists(dir / "table_b-depth.png")) GTEST_SKIP() << "real captures not found";
  TempDir out;
  const auto r = run_tasc({"check", "--capture-rgb", (dir / "table_b-color.png").string(),
                           "--capture-depth", (dir / "table_b-depth.png").string(), "--intrinsics",
                           (dir / "camera_params.json").string(), "--ply", (out / "b.ply").string(),
                           "--max-depth", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["width_px"], 640);
  EXPECT_GT(j["depth"]["valid_px"].get<int>(), 640 * 480 / 2);
  EXPECT_LE(j["depth"]["max_m"].get<double>(), 3.0);
  EXPECT_EQ(j["ply"]["points"], j["depth"]["valid_px"]);
  EXPECT_TRUE(fs::exists(out / "b.ply"));
}
