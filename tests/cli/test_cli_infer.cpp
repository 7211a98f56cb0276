// tasc infer end to end: a scripted trial (straight to the hammer, grasp, straight to the peg)
// over the oracle graph of a fixture scene; probabilities, candidate restriction per model, the
// summary against counts made here from posterior.csv, and bad input.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/test_support.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/graph/graph_io.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc::test {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  TempDir dir;
  fs::path graph, trace;
  InteractionGraph g;
  Fixture() {
    const RunResult r =
        run_tasc({"build-graph", "--scene",
                  (fs::path(TASC_SOURCE_DIR) / "tests/data/synth/hammer-peg-exact").string(),
                  "--out", (dir / "graphs").string(), "--vlm", "oracle"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    graph = dir / "graphs/hammer-peg-exact/graph.json";
    g = read_graph_json(graph);
    // The scripted user: 0.1 m/s at 20 Hz toward the hammer, close, then toward the peg block.
    Trace t;
    t.has_true_goal = true;
    Eigen::Vector3d p(0.45, 0.0, 0.35);
    double time = 0.0;
    auto go_to = [&](const std::string& goal, const Eigen::Vector3d& target) {
      while ((target - p).norm() > 0.01) {
        TraceTick k;
        k.t_s = time;
        k.eef_p_world = p;
        k.user_lin_mps = (target - p).normalized();  // unit command, as the authors record it
        k.true_goal = goal;
        t.ticks.push_back(k);
        p += 0.005 * (target - p).normalized();
        time += 0.05;
      }
    };
    go_to("hammer", g.find_node("hammer")->centre_world + Eigen::Vector3d(0, 0, 0.02));
    TraceTick close;
    close.t_s = time;
    close.eef_p_world = p;
    close.gripper = GripperCommand::kClose;
    close.true_goal = "peg_block";
    t.ticks.push_back(close);
    time += 0.05;
    go_to("peg_block", g.find_node("peg_block")->centre_world + Eigen::Vector3d(0, 0, 0.1));
    trace = dir / "trial.csv";
    write_trace_csv(t, trace);
  }
};

TEST(CliInfer, PosteriorIsADistributionOverThePhaseCandidates) {
  Fixture f;
  for (const std::string model : {"tasc", "tasc-minus", "reference"}) {
    const fs::path out = f.dir / ("infer-" + model);
    const RunResult r = run_tasc({"infer", "--graph", f.graph.string(), "--trace", f.trace.string(),
                                  "--out", out.string(), "--model", model});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const CsvTable post = read_csv_file(out / "posterior.csv");
    const Trace trace = read_trace_csv(f.trace);
    ASSERT_EQ(post.rows.size(), trace.ticks.size());
    std::size_t correct[2] = {0, 0}, counted[2] = {0, 0};
    for (const auto& row : post.rows) {
      double sum = 0.0;
      int non_zero = 0;
      for (const auto& n : f.g.nodes) {
        const double p = post.number(row, post.column("p_" + n.id));
        EXPECT_GE(p, 0.0);
        sum += p;
        non_zero += p > 0.0;
      }
      EXPECT_NEAR(sum, 1.0, 1e-9);
      const bool interaction = row.fields[post.column("phase")] == "interaction";
      if (interaction) {
        EXPECT_EQ(row.fields[post.column("grasped")], "hammer");
        EXPECT_EQ(post.number(row, post.column("p_hammer")),
                  0.0);  // the held object is never a goal
        // tasc: only the hammer's targets (peg block, plate); tasc-minus: every other object
        EXPECT_EQ(non_zero, model == "tasc-minus" ? static_cast<int>(f.g.nodes.size()) - 1 : 2)
            << model;
      }
      const int ph = interaction ? 1 : 0;
      ++counted[ph];
      correct[ph] += row.fields[post.column("argmax")] == row.fields[post.column("true_goal")];
    }
    // With the graph the choice is peg block vs plate and the motion decides it; without it
    // (tasc-minus) objects along the way may win, which is the paper's point, so no claim there.
    if (model != "tasc-minus") {
      EXPECT_EQ(post.rows.back().fields[post.column("argmax")], "peg_block") << model;
    }
    const CsvTable sum = read_csv_file(out / "summary.csv");
    ASSERT_EQ(sum.rows.size(), 2u);
    for (int ph = 0; ph < 2; ++ph) {
      const auto& row = sum.rows[static_cast<std::size_t>(ph)];
      EXPECT_EQ(row.fields[sum.column("phase")], ph ? "interaction" : "grasp");
      EXPECT_DOUBLE_EQ(sum.number(row, sum.column("accuracy")),
                       static_cast<double>(correct[ph]) / static_cast<double>(counted[ph]))
          << model;
    }
  }
}

TEST(CliInfer, BadInputIsExit3WithOneLineAndNoOutput) {
  Fixture f;
  std::string text = slurp(f.trace);
  // NaN in a command column of the third data row
  std::string bad = text;
  std::size_t line_start = 0;
  for (int k = 0; k < 3; ++k) line_start = bad.find('\n', line_start) + 1;
  const std::size_t comma = bad.find(',', line_start);
  bad.replace(comma + 1, bad.find(',', comma + 1) - comma - 1, "nan");
  spit(f.dir / "nan.csv", bad);
  spit(f.dir / "badgoal.csv", [&] {
    std::string s = text;
    const auto p = s.rfind("peg_block");
    return s.replace(p, 9, "anvil");
  }());
  std::string graph = slurp(f.graph);
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string g = graph;
    const auto p = g.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    return g.replace(p, from.size(), to);
  };
  spit(f.dir / "nofield.json", edit("\"extents_m\"", "\"extent\""));
  spit(f.dir / "unknown_node.json", edit("\"target\": \"peg_block\"", "\"target\": \"anvil\""));
  spit(f.dir / "sign0.json",
       edit("\"constraints\": [\n        [\n          1,\n          2,\n          -1",
            "\"constraints\": [[1, 2, 0"));
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--graph", f.graph.string(), "--trace", (f.dir / "nan.csv").string()}, "nan.csv"},
      {{"--graph", f.graph.string(), "--trace", (f.dir / "badgoal.csv").string()}, "anvil"},
      {{"--graph", (f.dir / "nofield.json").string(), "--trace", f.trace.string()}, "extents_m"},
      {{"--graph", (f.dir / "unknown_node.json").string(), "--trace", f.trace.string()},
       "unknown node 'anvil'"},
      {{"--graph", (f.dir / "sign0.json").string(), "--trace", f.trace.string()},
       "sign must be +1 or -1"},
      {{"--graph", (f.dir / "missing.json").string(), "--trace", f.trace.string()}, "missing.json"},
  };
  for (const auto& [args, needle] : cases) {
    std::vector<std::string> full = {"infer", "--out", (f.dir / "bad").string()};
    full.insert(full.end(), args.begin(), args.end());
    const RunResult r = run_tasc(full);
    EXPECT_EQ(r.exit_code, 3) << needle << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(f.dir / "bad"));
  }
  const RunResult r = run_tasc({"infer", "--graph", f.graph.string(), "--trace", f.trace.string(),
                                "--out", (f.dir / "bad").string(), "--model", "oracle"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(f.dir / "bad"));
}

TEST(CliInfer, ReadsTheAuthorsRecordingFormat) {
  // The authors' recording names goals by object index; a graph whose node ids are those indices.
  TempDir dir;
  InteractionGraph g;
  g.scene = "recorded";
  for (const char* id : {"2", "4", "5"}) {
    GraphNode n;
    n.id = id;
    n.name = std::string("object ") + id;
    n.centre_world = Eigen::Vector3d(0.5 + 0.05 * (id[0] - '0'), 0.0, 0.0);
    g.nodes.push_back(n);
  }
  g.edges = {{"2", "place", "5", {}, true}, {"4", "insert", "5", {{0, 2, 1}}, true}};
  write_graph_json(g, dir / "graph.json");
  const fs::path rec = fs::path(TASC_SOURCE_DIR) / "tests/data/traces/tasc_recording_small.csv";
  const RunResult r =
      run_tasc({"infer", "--graph", (dir / "graph.json").string(), "--trace", rec.string(), "--out",
                (dir / "out").string(), "--model", "reference"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable post = read_csv_file(dir / "out/posterior.csv");
  const Trace trace = import_tasc_recording(rec);
  EXPECT_EQ(post.rows.size(), trace.ticks.size());
  EXPECT_TRUE(post.has_column("p_4"));
}

}  // namespace
}  // namespace tasc::test
