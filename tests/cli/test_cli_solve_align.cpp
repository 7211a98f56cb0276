// tasc solve-align end to end: every constrained edge of an oracle graph gets an R* that satisfies
// its constraints on the graph's own axes (checked here with Eigen), R_eef* = R* R_eef, and
// aff_success against the scene's truth; bad graphs and flags.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "support/test_support.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/graph/graph_io.hpp"

namespace tasc::test {
namespace {

namespace fs = std::filesystem;

const fs::path kScene = fs::path(TASC_SOURCE_DIR) / "tests/data/synth/marker-mug-oblique";

TEST(CliSolveAlign, TargetsSatisfyTheConstraintsAndComposeWithTheEef) {
  TempDir dir;
  RunResult r = run_tasc({"build-graph", "--scene", kScene.string(), "--out", (dir / "g").string(),
                          "--vlm", "oracle"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path graph_path = dir / "g/marker-mug-oblique/graph.json";
  const InteractionGraph g = read_graph_json(graph_path);
  const Eigen::Quaterniond q_eef =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  r = run_tasc({"solve-align", "--graph", graph_path.string(), "--out",
                (dir / "align.csv").string(), "--scene", kScene.string(), "--eef-quaternion",
                std::to_string(q_eef.w()) + "," + std::to_string(q_eef.x()) + "," +
                    std::to_string(q_eef.y()) + "," + std::to_string(q_eef.z())});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable t = read_csv_file(dir / "align.csv");
  std::size_t constrained = 0;
  for (const auto& e : g.edges) constrained += !e.constraints.empty();
  ASSERT_EQ(t.rows.size(), constrained);
  for (const auto& row : t.rows) {
    const GraphEdge* e = g.find_edge(row.fields[t.column("actor")], row.fields[t.column("target")]);
    ASSERT_NE(e, nullptr);
    const Eigen::Quaterniond rs(
        t.number(row, t.column("rstar_qw")), t.number(row, t.column("rstar_qx")),
        t.number(row, t.column("rstar_qy")), t.number(row, t.column("rstar_qz")));
    const Eigen::Matrix3d A = g.find_node(e->actor)->axes_world,
                          B = g.find_node(e->target)->axes_world;
    for (const auto& c : e->constraints) {
      // consistent constraints (one per oracle edge here) hold exactly
      EXPECT_LT((rs * A.col(c.actor_axis) - c.sign * B.col(c.target_axis)).norm(), 1e-6)
          << e->actor;
    }
    const Eigen::Quaterniond eef_target(
        t.number(row, t.column("eef_target_qw")), t.number(row, t.column("eef_target_qx")),
        t.number(row, t.column("eef_target_qy")), t.number(row, t.column("eef_target_qz")));
    EXPECT_LT(eef_target.angularDistance(rs * q_eef.normalized()), 1e-5);
    EXPECT_NEAR(t.number(row, t.column("angle_rad")),
                rs.angularDistance(Eigen::Quaterniond::Identity()), 1e-9);
    EXPECT_EQ(row.fields[t.column("aff_success")], "1");
  }
}

TEST(CliSolveAlign, BadGraphsAndFlags) {
  TempDir dir;
  RunResult r = run_tasc({"build-graph", "--scene", kScene.string(), "--out", (dir / "g").string(),
                          "--vlm", "oracle"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path graph_path = dir / "g/marker-mug-oblique/graph.json";
  std::string text = slurp(graph_path);
  const std::string prefix = "\"constraints\": [\n        [\n          ";
  const auto p = text.find(prefix);
  ASSERT_NE(p, std::string::npos);
  std::string bad = text;
  bad.replace(p + prefix.size(), 1, "3");  // first constraint's actor axis -> 3
  spit(dir / "axis3.json", bad);
  const auto out = (dir / "align.csv").string();
  r = run_tasc({"solve-align", "--graph", (dir / "axis3.json").string(), "--out", out});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(count_lines(r.err), 1);
  EXPECT_NE(r.err.find("axis3.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/constraints/0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_tasc({"solve-align", "--graph", graph_path.string(), "--out", out, "--actor", "marker"});
  EXPECT_EQ(r.exit_code, 2);
  r = run_tasc({"solve-align", "--graph", graph_path.string(), "--out", out, "--actor", "marker",
                "--target", "anvil"});
  EXPECT_EQ(r.exit_code, 3);
  r = run_tasc(
      {"solve-align", "--graph", graph_path.string(), "--out", out, "--eef-quaternion", "0,0,0,0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace tasc::test
