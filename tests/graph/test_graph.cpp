#include <gtest/gtest.h>

#include <filesystem>

#include "support/authors_graph.hpp"
#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/graph/graph.hpp"
#include "tasc/graph/graph_io.hpp"

using tasc::CandidateRule;
using tasc::InteractionGraph;

namespace {
// The authors' cached simulation graph (tasc.md) plus an isolated apple, in a row along x.
InteractionGraph authors_graph() {
  std::vector<std::pair<std::string, Eigen::Vector3d>> nodes;
  double x = 0.3;
  for (const char* id : {"plate", "block", "banana", "hammer", "mug", "marker", "apple"}) {
    nodes.emplace_back(id, Eigen::Vector3d(x, 0.1, 0.02));
    x += 0.05;
  }
  InteractionGraph g = tasc::test::authors_graph_with(nodes, Eigen::Vector3d(0.1, 0.05, 0.03), 100);
  g.scene = "sim";
  return g;
}

std::vector<std::string> ids(std::initializer_list<const char*> l) { return {l.begin(), l.end()}; }

void expect_bad_graph(const std::string& text, const std::string& field_part) {
  try {
    tasc::graph_from_json_text(text, "g.json");
    FAIL() << "accepted";
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.source(), "g.json");
    EXPECT_NE(e.field().find(field_part), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Graph, CandidateSetsPerPhaseAndRule) {
  const auto g = authors_graph();
  EXPECT_EQ(g.grasp_candidates(CandidateRule::kGraph), ids({"banana", "hammer", "mug", "marker"}));
  // The authors keep isolated nodes and drop only leaves (out-degree 0, in-degree > 0).
  EXPECT_EQ(g.grasp_candidates(CandidateRule::kReference),
            ids({"banana", "hammer", "mug", "marker", "apple"}));
  EXPECT_EQ(g.grasp_candidates(CandidateRule::kAllObjects).size(), 7u);
  EXPECT_EQ(g.interaction_candidates("hammer", CandidateRule::kGraph), ids({"plate", "block"}));
  EXPECT_EQ(g.interaction_candidates("mug", CandidateRule::kGraph), ids({"plate"}));
  EXPECT_TRUE(g.interaction_candidates("plate", CandidateRule::kGraph).empty());
  EXPECT_EQ(g.interaction_candidates("mug", CandidateRule::kAllObjects),
            ids({"plate", "block", "banana", "hammer", "marker", "apple"}));
  EXPECT_EQ(g.out_degree("hammer"), 2u);
  EXPECT_EQ(g.in_degree("plate"), 3u);
}

TEST(Graph, RelationReductionRatioMatchesPaper) {
  EXPECT_NEAR(tasc::relation_reduction_ratio(10, 10), 1.0 - 10.0 / 90.0, 1e-15);
  EXPECT_NEAR(tasc::relation_reduction_ratio(10, 10), 0.889, 5e-4);  // 88.9 % in the paper
  EXPECT_DOUBLE_EQ(tasc::relation_reduction_ratio(3, 6), 0.0);
  EXPECT_DOUBLE_EQ(tasc::relation_reduction_ratio(1, 0), 1.0);
}

TEST(Graph, NodeIds) {
  EXPECT_EQ(tasc::node_id_from_name("Wood Block (with peg)"), "wood_block_with_peg");
  EXPECT_EQ(tasc::node_id_from_name("  "), "object");
}

TEST(GraphIo, JsonRoundTripAndDot) {
  auto g = authors_graph();
  g.provenance["vlm"] = "oracle";
  g.nodes[2].axes_world = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::string text = tasc::graph_to_json_text(g);
  const auto back = tasc::graph_from_json_text(text, "mem");
  ASSERT_EQ(back.nodes.size(), g.nodes.size());
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    EXPECT_EQ(back.nodes[i].id, g.nodes[i].id);
    EXPECT_EQ(back.nodes[i].centre_world, g.nodes[i].centre_world);  // shortest round-trip numbers
    EXPECT_EQ(back.nodes[i].axes_world, g.nodes[i].axes_world);
  }
  ASSERT_EQ(back.edges.size(), 5u);
  EXPECT_EQ(back.edges[0].constraints[0].sign, -1);
  EXPECT_EQ(back.provenance.at("vlm"), "oracle");
  EXPECT_EQ(tasc::graph_to_json_text(back), text);
  // axes are written as [axis0, axis1, axis2]
  const auto j = tasc::Json::parse(text);
  EXPECT_NEAR(j["nodes"][2]["axes"][0][1].get<double>(), std::sin(0.7), 1e-15);
  const std::string dot = tasc::graph_to_dot(g);
  EXPECT_NE(dot.find("\"marker\" -> \"mug\" [label=\"insert\\n[0,2,+1]\"]"), std::string::npos)
      << dot;
}

TEST(GraphIo, RejectsBadGraphs) {
  const std::string good = tasc::graph_to_json_text(authors_graph());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto p = s.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    return s.replace(p, from.size(), to);
  };
  expect_bad_graph(with("\"target\": \"block\"", "\"target\": \"anvil\""), "/edges/0/target");
  expect_bad_graph(with("[\n          1,\n          2,\n          -1\n        ]", "[3, 2, -1]"),
                   "/edges/0/constraints/0");
  expect_bad_graph(with("[\n          1,\n          2,\n          -1\n        ]", "[1, 2, 0]"),
                   "/edges/0/constraints/0");
  expect_bad_graph(with("\"id\": \"banana\"", "\"id\": \"plate\""), "/nodes/2/id");
  expect_bad_graph(with("\"extents_m\"", "\"extent\""), "/nodes/0/extents_m");
  expect_bad_graph(with("\"format\": \"tasc-graph\"", "\"format\": \"other\""), "/format");
  expect_bad_graph(with("\"target\": \"block\"", "\"target\": \"hammer\""), "/edges/0");
  expect_bad_graph(with("\"point_count\": 100", "\"point_count\": -1"), "/nodes/0/point_count");
  expect_bad_graph("{\"format\": \"tasc-graph\",", "byte");
  // axes scaled: not a rotation
  auto g = authors_graph();
  g.nodes[0].axes_world *= 2.0;
  EXPECT_THROW(g.validate("x"), tasc::InputError);
}

TEST(GraphIo, FileErrorsNameTheFile) {
  tasc::test::TempDir dir;
  try {
    tasc::read_graph_json(dir / "missing.json");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_NE(e.source().find("missing.json"), std::string::npos);
  }
  tasc::write_graph_json(authors_graph(), dir / "out/graph.json");
  EXPECT_EQ(tasc::read_graph_json(dir / "out/graph.json").edges.size(), 5u);
}
