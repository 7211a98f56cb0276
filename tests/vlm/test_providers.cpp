#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/text.hpp"
#include "tasc/vlm/provider.hpp"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace fs = std::filesystem;
using tasc::test::TempDir;

namespace {

tasc::SceneTruth marker_mug_truth() {
  tasc::SceneTruth t;
  for (const char* n : {"plate", "mug", "marker", "banana"}) {
    tasc::ObjectTruth o;
    o.name = n;
    o.category = n;
    t.objects.push_back(o);
  }
  t.relations = {{"marker", "insert", "mug", {{0, 2, 1}}},
                 {"mug", "place", "plate", {{2, 2, 1}}},
                 {"banana", "place", "plate", {}}};
  t.required = {0};
  return t;
}

// A loopback chat-completions server whose behaviour each test sets.
class FakeServer {
 public:
  std::function<void(const httplib::Request&, httplib::Response&)> handler;
  std::atomic<int> requests{0};
  std::string last_body, last_auth;

  FakeServer() {
    server_.Post("/v1/chat/completions",
                 [this](const httplib::Request& req, httplib::Response& res) {
                   ++requests;
                   last_body = req.body;
                   last_auth = req.get_header_value("Authorization");
                   handler(req, res);
                 });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    // The socket is bound already (connections queue); wait briefly for the accept loop.
    for (int i = 0; i < 2000 && !server_.is_running(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~FakeServer() {
    server_.stop();
    thread_.join();
  }
  std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }
  static std::string completion(const std::string& content) {
    return tasc::Json{{"choices", {{{"message", {{"role", "assistant"}, {"content", content}}}}}}}
        .dump();
  }

 private:
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
};

tasc::OpenAiOptions fast_options(const FakeServer& s) {
  tasc::OpenAiOptions o;
  o.base_url = s.base_url();
  o.model = "test-model";
  o.api_key = "secret";
  o.timeout_s = 0.5;
  o.retries = 1;
  o.retry_backoff_s = 0.01;
  return o;
}

tasc::SceneQuery query_in(const fs::path& folder) {
  tasc::SceneQuery q;
  q.scene_id = "s1";
  q.scene_folder = folder;
  q.prompt = "describe";
  q.images = {{"rgb.png", std::string("\x89PNG fake", 9)}};
  return q;
}

bool nothing_cached(const fs::path& folder) { return !fs::exists(folder / "vlm"); }

}  // namespace

TEST(RecordedProvider, ReadsTaggedAndJsonRepliesAndNamesMissingFiles) {
  TempDir dir;
  tasc::test::spit(dir / "vlm/scene.txt",
                   "<output1>\n0-marker\n1-mug\n</output1>\n<output2>\n0-insert-1\n</output2>\n");
  tasc::test::spit(dir / "vlm/constraints/marker__mug.json", R"({"constraints": [[0, 2, 1]]})");
  auto p = tasc::make_vlm_provider({});
  EXPECT_EQ(p->name(), "recorded");
  const auto reply = p->query_scene(query_in(dir.path()));
  ASSERT_EQ(reply.relations.size(), 1u);
  tasc::ConstraintQuery cq;
  cq.scene_folder = dir.path();
  cq.actor_name = "marker";
  cq.target_name = "mug";
  EXPECT_EQ(p->query_constraints(cq).at(0).target_axis, 2);
  cq.target_name = "Plate Big";
  try {
    p->query_constraints(cq);
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_NE(e.source().find("vlm/constraints/marker__plate_big.txt"), std::string::npos)
        << e.what();
  }
  tasc::test::spit(dir / "vlm/scene.txt",
                   "<output1>\n0-marker\n</output1>\n<output2>\n0-insert-3\n</output2>\n");
  try {
    p->query_scene(query_in(dir.path()));
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_NE(e.source().find("vlm/scene.txt"), std::string::npos);  // names the file
  }
}

TEST(OracleProvider, ReproducesGroundTruthWithoutErrors) {
  const auto truth = marker_mug_truth();
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
  auto q = query_in("/nonexistent");
  q.truth = &truth;
  const auto reply = p->query_scene(q);
  ASSERT_EQ(reply.objects.size(), 4u);
  ASSERT_EQ(reply.relations.size(), 3u);
  EXPECT_EQ(reply.objects[static_cast<std::size_t>(reply.relations[0].actor)].name, "marker");
  tasc::ConstraintQuery cq;
  cq.truth = &truth;
  cq.actor_name = "mug";
  cq.target_name = "plate";
  const auto c = p->query_constraints(cq);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].sign, 1);
  EXPECT_TRUE(p->oracle_log()->dropped.empty());
}

TEST(OracleProvider, InjectedErrorsAreLoggedAndSeeded) {
  const auto truth = marker_mug_truth();
  tasc::VlmOptions o{tasc::VlmKind::kOracle, {}, {}};
  o.oracle_errors.drop_relation = 1.0;
  auto p = tasc::make_vlm_provider(o);
  auto q = query_in("/nonexistent");
  q.truth = &truth;
  EXPECT_TRUE(p->query_scene(q).relations.empty());
  EXPECT_EQ(p->oracle_log()->dropped.size(), 3u);

  o.oracle_errors = {};
  o.oracle_errors.flip_sign = 1.0;
  o.oracle_errors.spurious_relation = 1.0;
  auto f = tasc::make_vlm_provider(o);
  const auto reply = f->query_scene(q);
  EXPECT_EQ(reply.relations.size(), 4u);
  EXPECT_EQ(f->oracle_log()->spurious.size(), 1u);
  tasc::ConstraintQuery cq;
  cq.truth = &truth;
  cq.actor_name = "marker";
  cq.target_name = "mug";
  EXPECT_EQ(f->query_constraints(cq).at(0).sign, -1);
  EXPECT_EQ(f->oracle_log()->corrupted, std::vector<std::string>{"marker-insert-mug"});

  // Same seed, same errors; the draw depends on the scene, not on the call order.
  o.oracle_errors = {};
  o.oracle_errors.drop_relation = 0.5;
  o.oracle_errors.seed = 9;
  auto a = tasc::make_vlm_provider(o), b = tasc::make_vlm_provider(o);
  auto q2 = q;
  q2.scene_id = "s2";
  a->query_scene(q);
  a->query_scene(q2);
  b->query_scene(q2);
  b->query_scene(q);
  auto la = a->oracle_log()->dropped, lb = b->oracle_log()->dropped;
  std::sort(la.begin(), la.end());
  std::sort(lb.begin(), lb.end());
  EXPECT_EQ(la, lb);
  q.truth = nullptr;
  EXPECT_THROW(a->query_scene(q), tasc::InputError);
}

TEST(OpenAiProvider, RoundTripSendsImagesAndCachesTheReply) {
  FakeServer server;
  server.handler = [](const httplib::Request&, httplib::Response& res) {
    res.set_content(
        FakeServer::completion(
            "<output1>\n0-marker\n1-mug\n</output1>\n<output2>\n0-insert-1\n</output2>"),
        "application/json");
  };
  TempDir dir;
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, fast_options(server), {}});
  const auto reply = p->query_scene(query_in(dir.path()));
  ASSERT_EQ(reply.relations.size(), 1u);
  EXPECT_EQ(server.requests.load(), 1);
  EXPECT_EQ(server.last_auth, "Bearer secret");
  const auto body = tasc::Json::parse(server.last_body);
  EXPECT_EQ(body["model"], "test-model");
  const auto& content = body["messages"][0]["content"];
  EXPECT_EQ(content[0]["text"], "describe");
  EXPECT_EQ(content[1]["image_url"]["url"],
            "data:image/png;base64," + tasc::base64_encode(std::string("\x89PNG fake", 9)));
  // cached: a recorded provider now answers the same offline
  ASSERT_TRUE(fs::exists(dir / "vlm/scene.txt"));
  auto recorded = tasc::make_vlm_provider({});
  EXPECT_EQ(recorded->query_scene(query_in(dir.path())).relations.size(), 1u);
}

TEST(OpenAiProvider, TimeoutIsAClearErrorAndCachesNothing) {
  FakeServer server;
  server.handler = [](const httplib::Request&, httplib::Response& res) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    res.set_content(FakeServer::completion("<output1>0-a</output1><output2></output2>"),
                    "application/json");
  };
  TempDir dir;
  auto o = fast_options(server);
  o.timeout_s = 0.2;
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, o, {}});
  try {
    p->query_scene(query_in(dir.path()));
    FAIL();
  } catch (const tasc::InputError&) {
    FAIL() << "a timeout is not bad input";
  } catch (const tasc::Error& e) {
    EXPECT_EQ(e.exit_code(), tasc::ExitCode::kFailure);
    EXPECT_NE(std::string(e.what()).find("gave up after 2 attempts"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(nothing_cached(dir.path()));
}

TEST(OpenAiProvider, HttpErrorsRetryOnlyWhenWorthIt) {
  FakeServer server;
  int status = 500;
  server.handler = [&](const httplib::Request&, httplib::Response& res) {
    res.status = status;
    res.set_content("{\"error\": \"nope\"}", "application/json");
  };
  TempDir dir;
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, fast_options(server), {}});
  EXPECT_THROW(p->query_scene(query_in(dir.path())), tasc::Error);
  EXPECT_EQ(server.requests.load(), 2);  // 1 + 1 retry
  status = 401;
  server.requests = 0;
  try {
    p->query_scene(query_in(dir.path()));
    FAIL();
  } catch (const tasc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("HTTP 401"), std::string::npos);
  }
  EXPECT_EQ(server.requests.load(), 1);  // not retried
  EXPECT_TRUE(nothing_cached(dir.path()));
}

TEST(OpenAiProvider, ReplyInTheWrongFormatIsBadInputAndNotCached) {
  FakeServer server;
  std::string content = "I think the marker goes into the mug!";
  server.handler = [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(FakeServer::completion(content), "application/json");
  };
  TempDir dir;
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, fast_options(server), {}});
  try {
    p->query_scene(query_in(dir.path()));
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_NE(e.source().find("openai reply (test-model) for scene s1"), std::string::npos)
        << e.what();
  }
  server.handler = [](const httplib::Request&, httplib::Response& res) {
    res.set_content("not json", "text/plain");
  };
  EXPECT_THROW(p->query_scene(query_in(dir.path())), tasc::InputError);
  EXPECT_TRUE(nothing_cached(dir.path()));
}

TEST(OpenAiProvider, OverlongReplyIsCutOffAndNotCached) {
  FakeServer server;
  const std::string reply_text =
      "<output1>\n0-marker\n1-mug\n</output1>\n<output2>\n0-insert-1\n</output2>";
  server.handler = [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(FakeServer::completion(reply_text + std::string(6000, ' ')),
                    "application/json");
  };
  TempDir dir;
  auto o = fast_options(server);
  o.max_reply_bytes = 4096;
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, o, {}});
  try {
    p->query_scene(query_in(dir.path()));
    FAIL() << "a 6 kB reply passed a 4 kB cap";
  } catch (const tasc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("longer than 4096 bytes"), std::string::npos) << e.what();
  }
  EXPECT_EQ(server.requests.load(), 1);  // not retried: the server would send the same again
  EXPECT_TRUE(nothing_cached(dir.path()));
  // The same reply exactly at the cap still parses: the cap counts the whole HTTP body.
  o.max_reply_bytes = FakeServer::completion(reply_text + std::string(6000, ' ')).size();
  auto q = tasc::make_vlm_provider({tasc::VlmKind::kOpenai, o, {}});
  EXPECT_EQ(q->query_scene(query_in(dir.path())).relations.size(), 1u);
}

TEST(OpenAiProvider, BadOptionsAreUsageErrors) {
  tasc::VlmOptions o{tasc::VlmKind::kOpenai, {}, {}};
  o.openai.base_url = "ftp://x";
  EXPECT_THROW(tasc::make_vlm_provider(o), tasc::UsageError);
  EXPECT_FALSE(tasc::vlm_kind_from_string("gpt").has_value());
}

TEST(Prompts, BuiltinTemplatesAreEmbedded) {
  const std::string scene = tasc::prompt_template("scene");
  EXPECT_NE(scene.find("<output1>"), std::string::npos);
  const std::string c =
      tasc::fill_template(tasc::prompt_template("constraints"),
                          {{"actor", "marker"}, {"target", "mug"}, {"action", "insert"}});
  EXPECT_NE(c.find("holds the marker"), std::string::npos);
  EXPECT_EQ(c.find("{{actor}}"), std::string::npos);
  TempDir dir;
  EXPECT_THROW(tasc::prompt_template("scene", dir.path()), tasc::InputError);
}

TEST(Text, Base64KnownVectors) {
  // RFC 4648 test vectors
  EXPECT_EQ(tasc::base64_encode(""), "");
  EXPECT_EQ(tasc::base64_encode("f"), "Zg==");
  EXPECT_EQ(tasc::base64_encode("fo"), "Zm8=");
  EXPECT_EQ(tasc::base64_encode("foo"), "Zm9v");
  EXPECT_EQ(tasc::base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(tasc::identifier_from_name("Wood Block (with peg)"), "wood_block_with_peg");
}

TEST(OracleProvider, ConstraintsAreExpressedInThePerceivedAxes) {
  // The truth's marker axes are the world axes; perception found axis 0 and 1 pointing the other
  // way (a 180-degree turn about z). "marker axis 0 aligned with mug axis 2" must then read
  // "perceived axis 0 ANTI-aligned": the same physical rotation.
  auto truth = marker_mug_truth();
  auto p = tasc::make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
  tasc::ConstraintQuery cq;
  cq.truth = &truth;
  cq.actor_name = "marker";
  cq.target_name = "mug";
  cq.actor_axes_world = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  auto c = p->query_constraints(cq);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].actor_axis, 0);
  EXPECT_EQ(c[0].sign, -1);
  // Perceived axes permuted: perceived axis 1 is the true axis 0.
  cq.actor_axes_world << 0, 1, 0, /**/ 1, 0, 0, /**/ 0, 0, -1;  // columns: y, x, -z (right-handed)
  c = p->query_constraints(cq);
  EXPECT_EQ(c[0].actor_axis, 1);
  EXPECT_EQ(c[0].sign, 1);
}
