// TASC-minus's pair queries (issue 13, item 1): every provider answers a (held, target) pair asked
// about without a relation. Recorded: from vlm/pairs/, a missing reply names the pair and the
// file; openai: live, cached for a recorded rerun; oracle: the truth for a true relation, else its
// documented policy (never no answer); none: no constraints.
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/vlm/provider.hpp"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace {

namespace fs = std::filesystem;
using tasc::test::TempDir;

tasc::SceneTruth truth() {
  tasc::SceneTruth t;
  for (const char* n : {"plate", "mug", "marker", "banana", "bowl"}) {
    tasc::ObjectTruth o;
    o.name = n;
    o.category = n;
    t.objects.push_back(o);
  }
  t.relations = {{"marker", "insert", "mug", {{0, 2, 1}}},
                 {"banana", "place", "plate", {{2, 2, 1}}}};
  t.required = {0};
  return t;
}

tasc::ConstraintQuery pair(const fs::path& folder, const tasc::SceneTruth* t,
                           const std::string& held, const std::string& target) {
  tasc::ConstraintQuery q;
  q.scene_id = "s";
  q.scene_folder = folder;
  q.truth = t;
  q.actor_name = held;
  q.target_name = target;
  q.action = tasc::kPairQueryAction;
  q.prompt = "pair prompt";
  return q;
}

TEST(PairQuery, RecordedReadsVlmPairsAndNamesAMissingPairAndItsFile) {
  TempDir dir;
  tasc::test::spit(dir / "vlm/pairs/marker__plate.txt", "<output>[[2, 2, 1]]</output>");
  // A constraint reply of the edge marker -> mug is not a pair reply: pairs are asked without a
  // relation.
  tasc::test::spit(dir / "vlm/constraints/marker__mug.txt", "<output>[[0, 2, 1]]</output>");
  auto p = tasc::make_vlm_provider({});
  const tasc::PairReply r = p->query_pair(pair(dir.path(), nullptr, "marker", "plate"));
  ASSERT_EQ(r.constraints.size(), 1u);
  EXPECT_EQ(r.constraints[0].actor_axis, 2);
  EXPECT_EQ(r.action, "");
  try {
    p->query_pair(pair(dir.path(), nullptr, "marker", "mug"));
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_NE(e.source().find("vlm/pairs/marker__mug.txt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pair marker -> mug"), std::string::npos) << e.what();
  }
}

TEST(PairQuery, OracleAnswersTrueRelationsWithTheTruthAndOtherPairsByItsPolicy) {
  const tasc::SceneTruth t = truth();
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
  // A true relation: its constraints (perceived axes = truth axes here).
  tasc::PairReply r = p->query_pair(pair("/nonexistent", &t, "marker", "mug"));
  EXPECT_EQ(r.action, "insert");
  ASSERT_EQ(r.constraints.size(), 1u);
  EXPECT_EQ(r.constraints[0].actor_axis, 0);
  EXPECT_EQ(r.constraints[0].target_axis, 2);
  // No relation: the target's category decides. A mug has an opening (insert along the held
  // object's long axis), a plate a flat top (put on, upright), a bowl a wide opening (put in).
  r = p->query_pair(pair("/nonexistent", &t, "banana", "mug"));
  EXPECT_EQ(r.action, "insert");
  ASSERT_EQ(r.constraints.size(), 1u);
  EXPECT_EQ(r.constraints[0].actor_axis, 0);
  EXPECT_EQ(r.constraints[0].target_axis, 2);
  EXPECT_EQ(r.constraints[0].sign, 1);
  r = p->query_pair(pair("/nonexistent", &t, "marker", "plate"));
  EXPECT_EQ(r.action, "put on");
  ASSERT_EQ(r.constraints.size(), 1u);
  EXPECT_EQ(r.constraints[0].actor_axis, 2);
  r = p->query_pair(pair("/nonexistent", &t, "mug", "bowl"));
  EXPECT_EQ(r.action, "put in");
  // Never silent: every category of the object library has an answer with a constraint.
  for (const tasc::OraclePairPolicy& policy : tasc::oracle_pair_policies())
    EXPECT_FALSE(policy.constraints.empty()) << policy.category;
  // The answer is in the perceived axes: with the marker's perceived axes turned by 90 degrees
  // about z and its axis 2 flipped, the truth's axis 2 is perceived axis 2 with the sign folded.
  tasc::ConstraintQuery q = pair("/nonexistent", &t, "marker", "plate");
  q.actor_axes_world << 0, 1, 0, -1, 0, 0, 0, 0, -1;  // columns: x' = -y, y' = x, z' = -z
  r = p->query_pair(q);
  ASSERT_EQ(r.constraints.size(), 1u);
  EXPECT_EQ(r.constraints[0].actor_axis, 2);
  EXPECT_EQ(r.constraints[0].sign, -1);
}

TEST(PairQuery, OraclePolicyFallsBackToTheShapeForAnUnknownCategory) {
  EXPECT_EQ(tasc::oracle_pair_policy("vase", {{"wall", 0.004}}).action, "insert");
  EXPECT_EQ(tasc::oracle_pair_policy("tray", {{"length", 0.3}}).action, "put on");
  EXPECT_EQ(tasc::oracle_pair_policy("plate", {}).category, "plate");
}

TEST(PairQuery, NoneProviderHasNoConstraints) {
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kNone, {}, {}});
  EXPECT_TRUE(p->query_pair(pair("/nonexistent", nullptr, "a", "b")).constraints.empty());
}

TEST(PairQuery, OpenAiAsksLiveAndCachesForARecordedRerun) {
  httplib::Server server;
  std::string body;
  server.Post("/v1/chat/completions", [&](const httplib::Request& req, httplib::Response& res) {
    body = req.body;
    const tasc::Json reply = {
        {"choices", {{{"message", {{"content", "<output>[[2, 2, 1]]</output>"}}}}}}};
    res.set_content(reply.dump(), "application/json");
  });
  const int port = server.bind_to_any_port("127.0.0.1");
  std::thread thread([&] { server.listen_after_bind(); });
  while (!server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  TempDir dir;
  tasc::OpenAiOptions o;
  o.base_url = "http://127.0.0.1:" + std::to_string(port) + "/v1";
  o.timeout_s = 5.0;
  o.retries = 0;
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, o, {}});
  const tasc::PairReply r = p->query_pair(pair(dir.path(), nullptr, "marker", "plate"));
  server.stop();
  thread.join();
  ASSERT_EQ(r.constraints.size(), 1u);
  EXPECT_NE(body.find("pair prompt"), std::string::npos);
  ASSERT_TRUE(fs::exists(dir / "vlm/pairs/marker__plate.txt"));
  auto recorded = tasc::make_vlm_provider({});
  EXPECT_EQ(recorded->query_pair(pair(dir.path(), nullptr, "marker", "plate")).constraints.size(),
            1u);
}

}  // namespace
