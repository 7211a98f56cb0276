// Bad bags are bad input: exit 3, one stderr line naming the file (and, for a message, the topic
// and its index), nothing on stdout. Corrupted copies of rosbag2's own bags (skipped without
// ../shared) and hand-made CDR payloads.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/test_support.hpp"
#include "tasc/bag/cdr.hpp"
#include "tasc/bag/mcap_reader.hpp"
#include "tasc/core/error.hpp"

namespace fs = std::filesystem;
using tasc::test::run_tasc;

namespace {

fs::path fixtures() {
  if (const char* env = std::getenv("TASC_ROSBAG2_FIXTURES")) return env;
  return fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "fixtures" / "rosbag2";
}
#define REQUIRE_FIXTURES()                                         \
  if (!fs::exists(fixtures() / "mcap" / "talker" / "talker.mcap")) \
  GTEST_SKIP() << "no rosbag2 fixtures at " << fixtures()

std::string read_bytes(const fs::path& p) { return tasc::test::slurp(p); }

void expect_bad_input(const std::vector<std::string>& args,
                      const std::vector<std::string>& mentions) {
  const auto r = run_tasc(args);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(tasc::test::count_lines(r.err), 1) << r.err;
  for (const std::string& m : mentions)
    EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in: " << r.err;
}

void exec_sql(const fs::path& db3, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db3.string().c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

fs::path copy_bag(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(from)) {
    fs::copy_file(e.path(), to / e.path().filename());
    fs::permissions(to / e.path().filename(), fs::perms::owner_read | fs::perms::owner_write);
  }
  return to;
}

}  // namespace

TEST(BagErrors, TruncatedMcapIsBadInput) {
  REQUIRE_FIXTURES();
  tasc::test::TempDir tmp;
  const std::string bytes = read_bytes(fixtures() / "mcap" / "talker" / "talker.mcap");
  for (std::size_t cut : {std::size_t{5}, std::size_t{30}, bytes.size() / 2, bytes.size() - 3}) {
    const fs::path f = tmp / ("cut" + std::to_string(cut) + ".mcap");
    tasc::test::spit(f, bytes.substr(0, cut));
    expect_bad_input({"bag", "info", f.string()}, {f.string(), "truncated"});
  }
}

TEST(BagErrors, McapChunkWithBadCrcOrCorruptDataIsBadInput) {
  REQUIRE_FIXTURES();
  tasc::test::TempDir tmp;
  const std::string bytes = read_bytes(fixtures() / "mcap" / "talker" / "talker.mcap");
  // The talker's one chunk: record at byte 45 (opcode 0x06), CRC field 24 bytes into its body.
  ASSERT_EQ(static_cast<unsigned char>(bytes[45]), 0x06);
  std::string crc = bytes;
  crc[45 + 9 + 24] ^= 0x01;
  tasc::test::spit(tmp / "crc.mcap", crc);
  expect_bad_input({"bag", "info", (tmp / "crc.mcap").string()},
                   {"crc.mcap", "Chunk", "CRC mismatch"});
  std::string data = bytes;
  data[45 + 9 + 60] ^= 0x5a;  // inside the zstd frame
  tasc::test::spit(tmp / "data.mcap", data);
  expect_bad_input({"bag", "info", (tmp / "data.mcap").string()}, {"data.mcap", "Chunk"});
}

TEST(BagErrors, TruncatedSqliteIsBadInput) {
  REQUIRE_FIXTURES();
  tasc::test::TempDir tmp;
  const fs::path bag = copy_bag(fixtures() / "sqlite3" / "talker", tmp / "talker");
  const std::string bytes = read_bytes(bag / "talker.db3");
  tasc::test::spit(bag / "talker.db3", bytes.substr(0, bytes.size() / 3));
  expect_bad_input({"bag", "info", bag.string()}, {"talker.db3"});
}

TEST(BagErrors, MessageShorterThanItsSchemaNamesFileTopicAndIndex) {
  REQUIRE_FIXTURES();
  tasc::test::TempDir tmp;
  const fs::path bag = copy_bag(fixtures() / "sqlite3" / "talker", tmp / "talker");
  // The 4th /topic message (index 3) loses its last bytes: its string runs past the payload.
  exec_sql(bag / "talker.db3",
           "UPDATE messages SET data = substr(data, 1, 12) WHERE id = (SELECT m.id FROM messages m "
           "JOIN topics t "
           "ON m.topic_id = t.id WHERE t.name = '/topic' ORDER BY m.timestamp LIMIT 1 OFFSET 3)");
  const auto ok = run_tasc({"bag", "info", bag.string()});  // counting does not decode
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  expect_bad_input({"bag", "info", "--decode", bag.string()},
                   {"talker.db3", "topic '/topic', message 3", "data", "shorter than its schema"});
}

TEST(BagErrors, UnsupportedEncodingIsBadInput) {
  REQUIRE_FIXTURES();
  tasc::test::TempDir tmp;
  const fs::path bag = copy_bag(fixtures() / "sqlite3" / "talker", tmp / "talker");
  // XCDR2 encapsulation (00 07) on the first /topic message.
  exec_sql(bag / "talker.db3",
           "UPDATE messages SET data = X'0007' || substr(data, 3) WHERE id = (SELECT m.id FROM "
           "messages m JOIN topics t "
           "ON m.topic_id = t.id WHERE t.name = '/topic' ORDER BY m.timestamp LIMIT 1)");
  expect_bad_input({"bag", "info", "--decode", bag.string()},
                   {"talker.db3", "topic '/topic', message 0", "unsupported encoding"});
  // A serialisation other than CDR.
  const fs::path bag2 = copy_bag(fixtures() / "sqlite3" / "talker", tmp / "talker2");
  exec_sql(bag2 / "talker.db3",
           "UPDATE topics SET serialization_format = 'json' WHERE name = '/topic'");
  fs::remove(bag2 / "metadata.yaml");  // the table, not the metadata, says so
  expect_bad_input({"bag", "info", "--decode", bag2.string()},
                   {"talker.db3", "topic '/topic'", "unsupported encoding 'json'"});
}

TEST(BagErrors, MissingBagAndBadMetadataAreBadInput) {
  tasc::test::TempDir tmp;
  expect_bad_input({"bag", "info", (tmp / "nothing").string()}, {"nothing"});
  tasc::test::spit(tmp / "b" / "metadata.yaml",
                   "rosbag2_bagfile_information:\n  storage_identifier: hdf5\n");
  expect_bad_input({"bag", "info", (tmp / "b").string()}, {"metadata.yaml", "storage_identifier"});
  tasc::test::spit(tmp / "c" / "metadata.yaml",
                   "rosbag2_bagfile_information:\n  storage_identifier: mcap\n"
                   "  relative_file_paths: [c_0.mcap]\n");
  expect_bad_input({"bag", "info", (tmp / "c").string()},
                   {"metadata.yaml", "relative_file_paths", "c_0.mcap"});
}

// ---- CDR decoder on hand-made payloads (layout by the XCDR1 rules, written out byte by byte) --

TEST(Cdr, DecodesAlignedFieldsOfAKnownLayout) {
  // geometry_msgs/Vector3 inside TwistStamped: header (stamp sec=1, nanosec=2, frame_id "b"),
  // then 6 doubles aligned to 8 from the byte after the 4-byte encapsulation.
  std::vector<std::uint8_t> p = {0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 'b', 0};
  p.resize(4 + 16, 0);  // pad to offset 16 (after header: 14 bytes, aligned to 8 -> 16)
  const double values[6] = {1.5, -2.25, 3.0, 0.0, 1e-300, -0.0};
  for (double v : values) {
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    p.insert(p.end(), b, b + 8);
  }
  const tasc::MsgValue m = tasc::decode_cdr("geometry_msgs/msg/TwistStamped", p.data(), p.size());
  EXPECT_EQ(m["header"]["stamp"]["sec"].i, 1);
  EXPECT_EQ(m["header"]["stamp"]["nanosec"].u, 2u);
  EXPECT_EQ(m["header"]["frame_id"].s, "b");
  EXPECT_EQ(m["twist"]["linear"]["y"].f, -2.25);
  EXPECT_EQ(m["twist"]["angular"]["y"].f, 1e-300);
  EXPECT_TRUE(std::signbit(m["twist"]["angular"]["z"].f));
  // One byte short: the error names the field.
  try {
    tasc::decode_cdr("geometry_msgs/msg/TwistStamped", p.data(), p.size() - 1);
    FAIL() << "no error";
  } catch (const tasc::CdrError& e) {
    EXPECT_EQ(e.field, "twist.angular.z");
    EXPECT_NE(e.problem.find("shorter than its schema"), std::string::npos);
  }
}

TEST(Cdr, BigEndianPayloadsDecodeToTheSameValues) {
  const std::vector<std::uint8_t> le = {0, 1, 0, 0, 6, 0, 0, 0, 'h', 'e', 'l', 'l', 'o', 0};
  const std::vector<std::uint8_t> be = {0, 0, 0, 0, 0, 0, 0, 6, 'h', 'e', 'l', 'l', 'o', 0};
  EXPECT_EQ(tasc::decode_cdr("std_msgs/msg/String", le.data(), le.size())["data"].s, "hello");
  EXPECT_EQ(tasc::decode_cdr("std_msgs/msg/String", be.data(), be.size())["data"].s, "hello");
}

TEST(Cdr, RefusesHostileCountsAndTrailingBytes) {
  // A sequence claiming 2^32-1 names in a 16-byte payload: refused before allocating.
  std::vector<std::uint8_t> js = {0, 1, 0, 0, 0, 0, 0, 0, 0,    0,    0,    0,
                                  1, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff};
  EXPECT_THROW(tasc::decode_cdr("sensor_msgs/msg/JointState", js.data(), js.size()),
               tasc::CdrError);
  // A String followed by 8 bytes no definition accounts for.
  const std::vector<std::uint8_t> extra = {0, 1, 0, 0, 2, 0, 0, 0, 'a', 0,
                                           0, 0, 1, 2, 3, 4, 5, 6, 7,   8};
  EXPECT_THROW(tasc::decode_cdr("std_msgs/msg/String", extra.data(), extra.size()), tasc::CdrError);
  // A bool that is neither 0 nor 1.
  std::vector<std::uint8_t> roi(4 + 17, 0);
  roi[1] = 1;
  roi[4 + 16] = 7;
  EXPECT_THROW(tasc::decode_cdr("test_msgs/msg/BasicTypes", roi.data(), roi.size()),
               tasc::CdrError);
  EXPECT_FALSE(tasc::has_message_definition("sensor_msgs/msg/Imu"));
}

TEST(Mcap, NonMcapAndEmptyStreamsAreBadInput) {
  tasc::McapHandler h;
  std::istringstream empty(""), junk("not an mcap file at all");
  EXPECT_THROW(tasc::read_mcap(empty, "empty", h), tasc::InputError);
  EXPECT_THROW(tasc::read_mcap(junk, "junk", h), tasc::InputError);
}
