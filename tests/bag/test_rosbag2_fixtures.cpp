// Bags that rosbag2 itself recorded (../shared/fixtures/rosbag2, README there), in both storages.
// Expected topics and counts are the README's table; the two storages of one recording must decode
// to identical messages, and the MCAP copies to the same values through the definitions the MCAP
// writer stored (an independent source of the message layout).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <vector>

#include "tasc/bag/bag_reader.hpp"
#include "tasc/bag/cdr.hpp"
#include "tasc/bag/ros_messages.hpp"

namespace fs = std::filesystem;

namespace {

fs::path fixtures() {
  if (const char* env = std::getenv("TASC_ROSBAG2_FIXTURES")) return env;
  return fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "fixtures" / "rosbag2";
}

#define REQUIRE_FIXTURES()                                              \
  if (!fs::exists(fixtures() / "sqlite3" / "talker" / "metadata.yaml")) \
  GTEST_SKIP() << "no rosbag2 fixtures at " << fixtures()

struct Expected {
  std::string type;
  std::uint64_t count;
};

void expect_topics(const fs::path& bag, const std::map<std::string, Expected>& expected) {
  const tasc::BagInfo info = tasc::read_bag_info(bag);
  ASSERT_EQ(info.topics.size(), expected.size()) << bag;
  for (const tasc::BagTopicInfo& t : info.topics) {
    const auto it = expected.find(t.topic.name);
    ASSERT_NE(it, expected.end()) << t.topic.name;
    EXPECT_EQ(t.topic.type, it->second.type) << t.topic.name;
    EXPECT_EQ(t.count, it->second.count) << t.topic.name;
  }
}

using Decoded = std::map<std::string, std::vector<tasc::MsgValue>>;

// Every message of a known type, decoded with the built-in definitions; MCAP ones also with the
// file's own schema, which must give the same value.
Decoded decode_all(const fs::path& bag) {
  Decoded out;
  tasc::read_bag(bag, [&](const tasc::BagMessage& m) {
    if (!tasc::has_message_definition(m.topic->type)) return;
    tasc::MsgValue v = tasc::decode_bag_message(m);
    if (m.topic->schema_encoding == "ros2msg") {
      const auto reg = tasc::parse_msg_definitions(m.topic->type, m.topic->schema);
      EXPECT_EQ(tasc::decode_cdr(*reg, m.topic->type, m.data, m.size), v) << tasc::message_field(m);
    }
    out[m.topic->name].push_back(std::move(v));
  });
  return out;
}

}  // namespace

TEST(Rosbag2Fixtures, InfoListsExactlyTheTalkerTopicsAndCounts) {
  REQUIRE_FIXTURES();
  const std::map<std::string, Expected> talker = {
      {"/topic", {"std_msgs/msg/String", 10}},
      {"/rosout", {"rcl_interfaces/msg/Log", 10}},
      {"/parameter_events", {"rcl_interfaces/msg/ParameterEvent", 0}}};
  expect_topics(fixtures() / "sqlite3" / "talker", talker);
  expect_topics(fixtures() / "mcap" / "talker", talker);
}

TEST(Rosbag2Fixtures, InfoListsExactlyTheCdrTestTopicsAndCounts) {
  REQUIRE_FIXTURES();
  const std::map<std::string, Expected> cdr = {{"/array_topic", {"test_msgs/msg/Arrays", 4}},
                                               {"/test_topic", {"test_msgs/msg/BasicTypes", 3}}};
  expect_topics(fixtures() / "sqlite3" / "cdr_test", cdr);
  expect_topics(fixtures() / "mcap" / "cdr_test", cdr);
}

TEST(Rosbag2Fixtures, TalkerStringsReadHelloWorldInOrder) {
  REQUIRE_FIXTURES();
  for (const char* storage : {"sqlite3", "mcap"}) {
    const Decoded d = decode_all(fixtures() / storage / "talker");
    ASSERT_EQ(d.at("/topic").size(), 10u) << storage;
    for (std::size_t i = 0; i < 10; ++i)
      EXPECT_EQ(d.at("/topic")[i]["data"].s, "Hello, world! " + std::to_string(i)) << storage;
    // The talker logs what it publishes: "Publishing: 'Hello, world! N'".
    ASSERT_EQ(d.at("/rosout").size(), 10u);
    for (const tasc::MsgValue& log : d.at("/rosout")) {
      EXPECT_NE(log["msg"].s.find("Hello, world!"), std::string::npos) << tasc::to_text(log);
      EXPECT_EQ(log["level"].u, 20u);  // INFO
    }
  }
}

TEST(Rosbag2Fixtures, Sqlite3AndMcapCopiesDecodeIdentically) {
  REQUIRE_FIXTURES();
  for (const char* bag : {"talker", "cdr_test"}) {
    const Decoded a = decode_all(fixtures() / "sqlite3" / bag);
    const Decoded b = decode_all(fixtures() / "mcap" / bag);
    ASSERT_EQ(a.size(), b.size()) << bag;
    for (const auto& [topic, msgs] : a) {
      ASSERT_EQ(msgs.size(), b.at(topic).size()) << topic;
      for (std::size_t i = 0; i < msgs.size(); ++i)
        EXPECT_EQ(msgs[i], b.at(topic)[i]) << topic << " #" << i;
    }
  }
}

TEST(Rosbag2Fixtures, TestMsgsDefaultsDecodeToTheirDefinedValues) {
  REQUIRE_FIXTURES();
  // The *_default arrays and Defaults carry the values their .msg definitions state, so they are
  // known independently of the decoder (test_msgs/msg/Arrays.msg, Defaults.msg).
  const Decoded d = decode_all(fixtures() / "mcap" / "cdr_test");
  ASSERT_EQ(d.at("/array_topic").size(), 4u);
  for (const tasc::MsgValue& a : d.at("/array_topic")) {
    EXPECT_EQ(a["int64_values_default"].items[2].i, std::numeric_limits<std::int64_t>::min());
    EXPECT_EQ(a["uint64_values_default"].items[2].u, std::numeric_limits<std::uint64_t>::max());
    EXPECT_EQ(a["float64_values_default"].items[0].f, 3.1415);
    EXPECT_EQ(a["float32_values_default"].items[2].f, -1.125);
    EXPECT_EQ(a["string_values_default"].items[1].s, "max value");
    EXPECT_EQ(a["bool_values_default"].items[1].b, true);
    EXPECT_EQ(a["uint8_values_default"].bytes, (std::vector<std::uint8_t>{0, 1, 255}));
    EXPECT_EQ(a["defaults_values"].items[1]["int32_value"].i, -30000);
    EXPECT_EQ(a["defaults_values"].items[0]["float64_value"].f, 1.125);
  }
}
