#pragma once
// ROS 2 bags (rosbag2): a folder with metadata.yaml and one or more storage files, or a single
// .db3 / .mcap file. Storages: sqlite3 (Foxy to Humble) and MCAP (Iron on; chunks uncompressed,
// zstd or lz4). Messages are streamed one at a time in storage order (sqlite3: by timestamp;
// MCAP: file order, which rosbag2 writes by arrival), files in metadata order: memory stays
// bounded by one MCAP chunk plus one message, whatever the bag's size.
//
// Errors are InputError(file, field, problem) with field "topic '<t>', message <i>" (i counts from
// 0 per topic) where a message is concerned, or the record / table where the storage is: a
// truncated file, a CRC mismatch, a chunk that does not decompress to its stated size, an
// unsupported compression or serialisation format.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace tasc {

enum class BagStorage { kSqlite3, kMcap };
const char* to_string(BagStorage s);

struct BagTopic {
  std::string name;
  std::string type;                  // "pkg/msg/Type"
  std::string serialization_format;  // "cdr"
  std::string schema_encoding;       // MCAP only: "ros2msg", ... (empty for sqlite3)
  std::string schema;                // MCAP only: the definition text the writer stored
};

struct BagMessage {
  const BagTopic* topic = nullptr;
  std::int64_t log_time_ns = 0;        // receive time (rosbag2 "timestamp", MCAP log_time)
  std::uint64_t index = 0;             // per topic, from 0
  const std::uint8_t* data = nullptr;  // serialized payload, valid during the callback only
  std::size_t size = 0;
  const std::filesystem::path* file = nullptr;  // storage file it came from
};

struct BagReadOptions {
  std::set<std::string> topics;  // empty = all
  bool progress = false;         // info lines on stderr every kProgressBytes read
};
inline constexpr std::uint64_t kProgressBytes = std::uint64_t{256} << 20;

struct BagFiles {
  BagStorage storage = BagStorage::kMcap;
  std::vector<std::filesystem::path> files;  // in order
  std::filesystem::path metadata;            // empty when the bag is a single file
};
// Resolves a bag path (folder with metadata.yaml, or a .db3/.mcap file). InputError when missing
// or when metadata.yaml is malformed, names a missing file or an unsupported storage.
BagFiles locate_bag(const std::filesystem::path& bag);

// Streams every message (of options.topics) to `on_message`. Returns the topics seen, by name.
std::map<std::string, BagTopic> read_bag(const std::filesystem::path& bag,
                                         const std::function<void(const BagMessage&)>& on_message,
                                         const BagReadOptions& options = {});

// Field text for messages in errors: "topic '/joy', message 12".
std::string message_field(const BagMessage& m);

struct BagTopicInfo {
  BagTopic topic;
  std::uint64_t count = 0;
  std::int64_t first_ns = 0, last_ns = 0;  // log times (count > 0)
  bool decodable = false;                  // the CDR decoder knows the type
};
struct BagInfo {
  BagFiles files;
  std::vector<BagTopicInfo> topics;  // sorted by name
  std::uint64_t messages = 0;
  std::int64_t start_ns = 0, end_ns = 0;
  std::uint64_t bytes = 0;    // payload bytes
  std::uint64_t decoded = 0;  // messages decoded (decode = true)
};
// Reads the whole bag (counts are what is there, not what metadata.yaml claims). Topics declared
// without messages (in metadata.yaml or an MCAP channel) are listed with count 0.
// With `decode`, every message of a type the decoder knows is decoded too (a full check of the
// bag: InputError naming file, topic and message index for the first that does not fit).
BagInfo read_bag_info(const std::filesystem::path& bag, bool progress = false, bool decode = false);
std::string bag_info_json(const BagInfo& info);

}  // namespace tasc
