#include <gtest/gtest.h>

#include "tasc/core/error.hpp"
#include "tasc/vlm/reply_parser.hpp"

using tasc::InputError;
using tasc::parse_constraint_reply;
using tasc::parse_scene_reply;

namespace {
// Expects an InputError whose source is "r.txt" and whose field contains `field_part`.
void expect_bad_scene(const std::string& text, const std::string& field_part) {
  try {
    parse_scene_reply(text, "r.txt");
    FAIL() << "accepted: " << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "r.txt");
    EXPECT_NE(e.field().find(field_part), std::string::npos) << e.what();
  }
}
void expect_bad_constraints(const std::string& text, const std::string& problem_part) {
  try {
    parse_constraint_reply(text, "c.txt");
    FAIL() << "accepted: " << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "c.txt");
    EXPECT_NE(std::string(e.what()).find(problem_part), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(SceneReply, AuthorsSimulationGraphTagged) {
  // The six-object graph of the authors' cached simulation scene (tasc.md).
  const std::string reply =
      "Here are the objects.\n<output1>\n0-plate\n1-wood block with peg\n2-banana\n3-hammer\n"
      "4-mug\n5-marker\n</output1>\n<output2>\n3-hammer-1\n3-place-0\n2-place-0\n5-insert-4\n"
      "4-place-0\n</output2>\n";
  const auto r = parse_scene_reply(reply, "r.txt");
  ASSERT_EQ(r.objects.size(), 6u);
  EXPECT_EQ(r.objects[1].name, "wood block with peg");
  EXPECT_EQ(r.objects[5].index, 5);
  ASSERT_EQ(r.relations.size(), 5u);
  EXPECT_EQ(r.relations[0].actor, 3);
  EXPECT_EQ(r.relations[0].action, "hammer");
  EXPECT_EQ(r.relations[0].target, 1);
  EXPECT_EQ(r.relations[3].action, "insert");
}

TEST(SceneReply, MultiWordAndHyphenatedVerbsAndFences) {
  const auto r = parse_scene_reply(
      "```\n<output1>\n0-kettle\n1- cup \n</output1>\n<output2>\n- 0-pour  "
      "into-1\n1-put-on-0\n</output2>\n```",
      "r.txt");
  ASSERT_EQ(r.relations.size(), 2u);
  EXPECT_EQ(r.relations[0].action, "pour into");
  EXPECT_EQ(r.relations[1].action, "put-on");
  EXPECT_EQ(r.objects[1].name, "cup");
}

TEST(SceneReply, EmptyInteractionListIsValid) {
  const auto r = parse_scene_reply("<output1>\n0-apple\n</output1><output2></output2>", "r.txt");
  EXPECT_EQ(r.objects.size(), 1u);
  EXPECT_TRUE(r.relations.empty());
}

TEST(SceneReply, JsonFormNamesAndIndices) {
  const auto r = parse_scene_reply(
      R"({"objects": [{"index": 4, "name": "marker"}, {"index": 7, "name": "mug"}],
          "relations": [{"actor": "marker", "action": "insert", "target": 7}]})",
      "r.txt");
  ASSERT_EQ(r.relations.size(), 1u);
  EXPECT_EQ(r.relations[0].actor, 4);
  EXPECT_EQ(r.relations[0].target, 7);
}

TEST(SceneReply, RejectsMalformed) {
  expect_bad_scene("no tags at all", "");
  expect_bad_scene("<output1>\n0-a\n</output1>", "<output2>");
  expect_bad_scene("<output1>\nhammer\n</output1><output2></output2>", "<output1> line 2");
  expect_bad_scene("<output1>\n0-a\n1-b\n</output1><output2>\n0-hit-5\n</output2>", "relations");
  expect_bad_scene("<output1>\n0-a\n0-b\n</output1><output2></output2>", "objects");
  expect_bad_scene("<output1>\n0-a\n1-a\n</output1><output2></output2>", "objects");
  expect_bad_scene("<output1>\n0-a\n1-b\n</output1><output2>\n0-hit-0\n</output2>", "relations");
  expect_bad_scene("<output1>\n0-a\n1-b\n</output1><output2>\n0-hit-1\n0-hit-1\n</output2>",
                   "relations");
  expect_bad_scene("<output1>\n0-a\n1-b\n</output1><output2>\nhit 0 1\n</output2>",
                   "<output2> line 2");
  expect_bad_scene("<output1></output1><output2></output2>", "objects");
  expect_bad_scene(R"({"objects": [{"index": -1, "name": "a"}]})", "/objects/0/index");
  expect_bad_scene(
      R"({"objects": ["a"], "relations": [{"actor": "zz", "action": "x", "target": 0}]})",
      "/relations/0/actor");
}

TEST(SceneReply, CodeIsNeverAcceptedAsAName) {
  expect_bad_scene(
      "<output1>\n0-__import__('os').system('rm -rf /')\n</output1><output2></output2>",
      "<output1> line 2");
  expect_bad_scene(
      "<output1>\n0-a\n1-b\n</output1><output2>\n0-exec(open('x').read())-1\n</output2>",
      "<output2> line 2");
}

TEST(ConstraintReply, TaggedAndJsonForms) {
  const auto c =
      parse_constraint_reply("The marker goes in tip-down.\n<output>[[0, 2, 1]]</output>", "c.txt");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].actor_axis, 0);
  EXPECT_EQ(c[0].target_axis, 2);
  EXPECT_EQ(c[0].sign, 1);
  const auto h = parse_constraint_reply("<output>[[1,2,-1], [2, 0, 1.0]]</output>", "c.txt");
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].sign, -1);
  EXPECT_EQ(h[1].actor_axis, 2);
  EXPECT_TRUE(parse_constraint_reply("<output>[]</output>", "c.txt").empty());
  EXPECT_TRUE(parse_constraint_reply("<output></output>", "c.txt").empty());
  EXPECT_EQ(parse_constraint_reply(R"({"constraints": [[2, 2, 1]]})", "c.txt").size(), 1u);
}

TEST(ConstraintReply, RejectsBadIndicesSignsAndCode) {
  expect_bad_constraints("<output>[[3, 2, 1]]</output>", "outside 0..2");
  expect_bad_constraints("<output>[[0, -1, 1]]</output>", "outside 0..2");
  expect_bad_constraints("<output>[[0, 2, 0]]</output>", "must be +1 or -1");
  expect_bad_constraints("<output>[[0, 2, 2]]</output>", "must be +1 or -1");
  expect_bad_constraints("<output>[[0, 2]]</output>", "triple");
  expect_bad_constraints("<output>[[0.5, 2, 1]]</output>", "integers");
  expect_bad_constraints("<output>[[0, 2, 1], [0, 2, -1]]</output>", "twice");
  expect_bad_constraints("<output>__import__('os').system('ls')</output>", "expected a list");
  expect_bad_constraints("<output>[[0, 2, 1]]</output><output>[]</output>", "twice");
  expect_bad_constraints("", "empty");
  expect_bad_constraints("sure! align the axes", "not a constraint reply");
}

TEST(SceneReply, TwoDimensionalHints) {
  const auto r = parse_scene_reply(
      "<output1>\n0-hammer [10, 20, 110, 60]\n1-peg block [200.5, "
      "80]\n2-plate\n</output1>\n<output2>\n0-hit-1\n</output2>",
      "r.txt");
  ASSERT_TRUE(r.objects[0].box_px.has_value());
  EXPECT_EQ(*r.objects[0].box_px, Eigen::Vector4d(10, 20, 110, 60));
  EXPECT_EQ(r.objects[0].name, "hammer");
  ASSERT_TRUE(r.objects[1].point_px.has_value());
  EXPECT_DOUBLE_EQ(r.objects[1].point_px->x(), 200.5);
  EXPECT_EQ(r.objects[1].name, "peg block");
  EXPECT_FALSE(r.objects[2].box_px || r.objects[2].point_px);
  const auto j =
      parse_scene_reply(R"({"objects": [{"index": 0, "name": "mug", "bbox_2d": [1, 2, 3, 4]},
                                                    {"index": 1, "name": "pen", "point_2d": [5, 6]}]})",
                        "r.txt");
  EXPECT_EQ(*j.objects[0].box_px, Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_EQ(*j.objects[1].point_px, Eigen::Vector2d(5, 6));
  expect_bad_scene("<output1>\n0-hammer [1, 2, 3]\n</output1><output2></output2>",
                   "<output1> line 2");
  expect_bad_scene("<output1>\n0-hammer [os.system(1), 2]\n</output1><output2></output2>",
                   "<output1> line 2");
  expect_bad_scene(R"({"objects": [{"index": 0, "name": "mug", "bbox_2d": [1, 2]}]})",
                   "/objects/0/bbox_2d");
}
