// The one constraint-list reader shared by graph.json, scene.json and VLM replies.
#include <gtest/gtest.h>

#include <string>

#include "tasc/core/error.hpp"
#include "tasc/scene/constraint_json.hpp"

namespace {

using tasc::Json;

// The pointer of the InputError thrown for `text`, or "" when it parses.
std::string error_pointer(const std::string& text, bool floats = false) {
  tasc::ConstraintListOptions o;
  o.accept_integral_floats = floats;
  try {
    tasc::constraints_from_json(Json::parse(text), "f.json", "/c", o);
  } catch (const tasc::InputError& e) {
    return e.field();
  }
  return "";
}

TEST(ConstraintJson, ReadsWhatItWritesInOrder) {
  const std::vector<tasc::AxisConstraint> in = {{0, 2, 1}, {1, 0, -1}, {2, 1, 1}};
  const auto j = tasc::constraints_to_json(in);
  EXPECT_EQ(j.dump(), "[[0,2,1],[1,0,-1],[2,1,1]]");
  const auto out = tasc::constraints_from_json(Json::parse(j.dump()), "f.json", "/c");
  ASSERT_EQ(out.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(out[k].actor_axis, in[k].actor_axis);
    EXPECT_EQ(out[k].target_axis, in[k].target_axis);
    EXPECT_EQ(out[k].sign, in[k].sign);
  }
  EXPECT_TRUE(tasc::constraints_from_json(Json::parse("[]"), "f.json", "/c").empty());
}

TEST(ConstraintJson, NamesTheListTripleOrNumberAtFault) {
  EXPECT_EQ(error_pointer("{}"), "/c");
  EXPECT_EQ(error_pointer("[[0,0,1],[1,1,1],[2,2,1],[0,1,1]]"), "/c");  // four constraints
  EXPECT_EQ(error_pointer("[[0,2,1],[0,2]]"), "/c/1");
  EXPECT_EQ(error_pointer("[[0,2,1],[0,2,-1]]"), "/c/1");  // same axis pair twice
  EXPECT_EQ(error_pointer("[[3,2,1]]"), "/c/0/0");
  EXPECT_EQ(error_pointer("[[0,-1,1]]"), "/c/0/1");
  EXPECT_EQ(error_pointer("[[0,2,0]]"), "/c/0/2");
  EXPECT_EQ(error_pointer("[[0,\"2\",1]]"), "/c/0/1");
}

TEST(ConstraintJson, HugeNumbersAreOutOfRangeNotOverflow) {
  EXPECT_EQ(error_pointer("[[9223372036854775807,0,1]]"), "/c/0/0");
  EXPECT_EQ(error_pointer("[[-9223372036854775808,0,1]]"), "/c/0/0");
  EXPECT_EQ(error_pointer("[[18446744073709551615,0,1]]"), "/c/0/0");
  EXPECT_EQ(error_pointer("[[1e88,0,1]]", true), "/c/0/0");
  EXPECT_EQ(error_pointer("[[0,0,4294967297]]"),
            "/c/0/2");  // 2^32 + 1 would be 1 if truncated to 32 bits
}

TEST(ConstraintJson, IntegralFloatsOnlyWhenAsked) {
  EXPECT_EQ(error_pointer("[[1.0,2,-1]]"), "/c/0/0");
  EXPECT_EQ(error_pointer("[[1.0,2,-1]]", true), "");
  EXPECT_EQ(error_pointer("[[1.5,2,-1]]", true), "/c/0/0");
  const auto c = tasc::constraints_from_json(Json::parse("[[1.0,2.0,-1.0]]"), "f", "", {true});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].actor_axis, 1);
  EXPECT_EQ(c[0].target_axis, 2);
  EXPECT_EQ(c[0].sign, -1);
}

}  // namespace
