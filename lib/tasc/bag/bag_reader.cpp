// Bag location (metadata.yaml via yaml-cpp), the two storages, and `bag info`.
#include "tasc/bag/bag_reader.hpp"

#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <memory>

#include "tasc/bag/cdr.hpp"
#include "tasc/bag/mcap_reader.hpp"
#include "tasc/bag/ros_messages.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"

namespace fs = std::filesystem;

namespace tasc {

const char* to_string(BagStorage s) { return s == BagStorage::kSqlite3 ? "sqlite3" : "mcap"; }

std::string message_field(const BagMessage& m) {
  return "topic '" + m.topic->name + "', message " + std::to_string(m.index);
}

namespace {

BagStorage storage_of_file(const fs::path& file) {
  if (file.extension() == ".db3") return BagStorage::kSqlite3;
  if (file.extension() == ".mcap") return BagStorage::kMcap;
  throw InputError(file.string(), "file name", "not a rosbag2 storage file (.db3 or .mcap)");
}

// metadata.yaml: the storage, the files in order, and the declared topics.
struct Metadata {
  BagFiles files;
  std::vector<BagTopic> topics;
};

Metadata read_metadata(const fs::path& folder) {
  const fs::path path = folder / "metadata.yaml";
  const std::string src = path.string();
  Metadata m;
  m.files.metadata = path;
  YAML::Node root;
  try {
    root = YAML::Load(read_text_file(path));
  } catch (const YAML::Exception& e) {
    throw InputError(src, "line " + std::to_string(e.mark.line + 1), "not valid YAML: " + e.msg);
  }
  try {
    const YAML::Node info = root["rosbag2_bagfile_information"];
    if (!info || !info.IsMap())
      throw InputError(src, "rosbag2_bagfile_information", "missing (not a rosbag2 metadata.yaml)");
    const std::string storage =
        info["storage_identifier"] ? info["storage_identifier"].as<std::string>() : "";
    if (storage == "sqlite3")
      m.files.storage = BagStorage::kSqlite3;
    else if (storage == "mcap")
      m.files.storage = BagStorage::kMcap;
    else
      throw InputError(src, "storage_identifier",
                       "unsupported storage '" + storage + "' (sqlite3 or mcap)");
    const std::string compression =
        info["compression_format"] ? info["compression_format"].as<std::string>() : "";
    if (!compression.empty())
      throw InputError(src, "compression_format",
                       "rosbag2 file/message compression '" + compression +
                           "' is not supported (MCAP chunk compression is)");
    const YAML::Node paths = info["relative_file_paths"];
    if (!paths || !paths.IsSequence() || paths.size() == 0)
      throw InputError(src, "relative_file_paths", "expected a non-empty list of storage files");
    for (const YAML::Node& p : paths) {
      const fs::path file = folder / p.as<std::string>();
      if (!fs::is_regular_file(file))
        throw InputError(src, "relative_file_paths", "file " + file.string() + " does not exist");
      m.files.files.push_back(file);
    }
    if (const YAML::Node topics = info["topics_with_message_count"];
        topics && topics.IsSequence()) {
      for (const YAML::Node& t : topics) {
        const YAML::Node md = t["topic_metadata"];
        if (!md || !md["name"] || !md["type"])
          throw InputError(src, "topics_with_message_count",
                           "entry without topic_metadata name/type");
        m.topics.push_back(
            {md["name"].as<std::string>(), normalise_type_name(md["type"].as<std::string>()),
             md["serialization_format"] ? md["serialization_format"].as<std::string>() : "cdr", "",
             ""});
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError(src, "line " + std::to_string(e.mark.line + 1), "unexpected value: " + e.msg);
  }
  return m;
}

Metadata locate(const fs::path& bag) {
  if (fs::is_directory(bag)) {
    if (fs::is_regular_file(bag / "metadata.yaml")) return read_metadata(bag);
    // A folder without metadata.yaml: its one storage file.
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(bag))
      if (e.path().extension() == ".db3" || e.path().extension() == ".mcap")
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (files.size() != 1)
      throw InputError(bag.string(), "metadata.yaml",
                       "missing, and the folder holds " + std::to_string(files.size()) +
                           " storage files (one needed without it)");
    Metadata m;
    m.files.storage = storage_of_file(files[0]);
    m.files.files = files;
    return m;
  }
  if (!fs::is_regular_file(bag))
    throw InputError(bag.string(), "", "no such bag (folder with metadata.yaml, .db3 or .mcap)");
  Metadata m;
  m.files.storage = storage_of_file(bag);
  m.files.files = {bag};
  return m;
}

// ---- Progress -------------------------------------------------------------------------------

class Progress {
 public:
  Progress(bool on, std::uint64_t total) : on_(on), total_(total) {}
  void update(std::uint64_t done_in_file) {
    if (!on_) return;
    const std::uint64_t done = base_ + done_in_file;
    if (done >= next_) {
      spdlog::info("bag: {} of {} MB read", done >> 20, total_ >> 20);
      next_ = done + kProgressBytes;
    }
  }
  void file_done(std::uint64_t size) { base_ += size; }

 private:
  bool on_;
  std::uint64_t total_, base_ = 0, next_ = kProgressBytes;
};

// ---- sqlite3 --------------------------------------------------------------------------------

struct SqliteCloser {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StatementCloser {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};

void read_sqlite(const fs::path& file, std::map<std::string, BagTopic>& topics,
                 std::map<std::string, std::uint64_t>& counters, const BagReadOptions& options,
                 const std::function<void(const BagMessage&)>& on_message, Progress& progress) {
  const std::string src = file.string();
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(src.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  std::unique_ptr<sqlite3, SqliteCloser> db(raw);
  if (rc != SQLITE_OK)
    throw InputError(src, "", std::string("cannot open as sqlite3: ") + sqlite3_errstr(rc));
  auto prepare = [&](const char* sql, const char* table) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db.get(), sql, -1, &s, nullptr) != SQLITE_OK)
      throw InputError(src, std::string("table ") + table,
                       std::string("not a rosbag2 sqlite3 storage: ") + sqlite3_errmsg(db.get()));
    return std::unique_ptr<sqlite3_stmt, StatementCloser>(s);
  };
  auto step_error = [&](const char* table) {
    return InputError(src, std::string("table ") + table,
                      std::string("corrupt or truncated database: ") + sqlite3_errmsg(db.get()));
  };
  std::map<std::int64_t, const BagTopic*> by_id;
  {
    auto st =
        prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id", "topics");
    int r;
    while ((r = sqlite3_step(st.get())) == SQLITE_ROW) {
      auto text = [&](int col) {
        const unsigned char* t = sqlite3_column_text(st.get(), col);
        return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
      };
      BagTopic t{text(1), normalise_type_name(text(2)), text(3), "", ""};
      auto& slot = topics[t.name];
      if (slot.name.empty()) slot = t;
      by_id[sqlite3_column_int64(st.get(), 0)] = &slot;
    }
    if (r != SQLITE_DONE) throw step_error("topics");
  }
  auto st =
      prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id", "messages");
  int r;
  std::uint64_t bytes = 0;
  while ((r = sqlite3_step(st.get())) == SQLITE_ROW) {
    const auto it = by_id.find(sqlite3_column_int64(st.get(), 0));
    if (it == by_id.end())
      throw InputError(src, "table messages",
                       "a message names topic id " +
                           std::to_string(sqlite3_column_int64(st.get(), 0)) +
                           ", which the topics table does not hold");
    const BagTopic* topic = it->second;
    if (!options.topics.empty() && !options.topics.count(topic->name)) continue;
    BagMessage m;
    m.topic = topic;
    m.log_time_ns = sqlite3_column_int64(st.get(), 1);
    m.data = static_cast<const std::uint8_t*>(sqlite3_column_blob(st.get(), 2));
    m.size = static_cast<std::size_t>(sqlite3_column_bytes(st.get(), 2));
    m.index = counters[topic->name]++;
    m.file = &file;
    on_message(m);
    bytes += m.size;
    progress.update(bytes);
  }
  if (r != SQLITE_DONE) throw step_error("messages");
}

// ---- MCAP -----------------------------------------------------------------------------------

void read_mcap_file(const fs::path& file, std::map<std::string, BagTopic>& topics,
                    std::map<std::string, std::uint64_t>& counters, const BagReadOptions& options,
                    const std::function<void(const BagMessage&)>& on_message, Progress& progress) {
  const std::string src = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(src, "", "cannot open");
  std::vector<char> buffer(std::size_t{1} << 20);
  in.rdbuf()->pubsetbuf(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  struct Schema {
    std::string name, encoding, text;
  };
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, const BagTopic*> channels;
  McapHandler h;
  h.on_schema = [&](std::uint16_t id, const std::string& name, const std::string& encoding,
                    const std::string& text) {
    schemas[id] = Schema{normalise_type_name(name), encoding, text};
  };
  h.on_channel = [&](std::uint16_t id, std::uint16_t schema, const std::string& topic,
                     const std::string& encoding) {
    if (channels.count(id)) return;
    const auto s = schemas.find(schema);
    auto& slot = topics[topic];
    if (slot.name.empty()) slot.name = topic;
    if (slot.type.empty() && s != schemas.end()) slot.type = s->second.name;
    if (slot.serialization_format.empty()) slot.serialization_format = encoding;
    if (s != schemas.end()) slot.schema_encoding = s->second.encoding, slot.schema = s->second.text;
    channels[id] = &slot;
  };
  h.on_message = [&](std::uint16_t channel, std::uint64_t log_time, const std::uint8_t* data,
                     std::size_t size) {
    const auto it = channels.find(channel);
    if (it == channels.end())
      throw InputError(src, "message on channel " + std::to_string(channel),
                       "the channel is not defined before it");
    const BagTopic* topic = it->second;
    if (!options.topics.empty() && !options.topics.count(topic->name)) return;
    BagMessage m;
    m.topic = topic;
    m.log_time_ns = static_cast<std::int64_t>(log_time);
    m.data = data;
    m.size = size;
    m.index = counters[topic->name]++;
    m.file = &file;
    on_message(m);
  };
  h.on_progress = [&](std::uint64_t bytes) { progress.update(bytes); };
  read_mcap(in, src, h);
}

}  // namespace

BagFiles locate_bag(const fs::path& bag) { return locate(bag).files; }

std::map<std::string, BagTopic> read_bag(const fs::path& bag,
                                         const std::function<void(const BagMessage&)>& on_message,
                                         const BagReadOptions& options) {
  const Metadata md = locate(bag);
  std::map<std::string, BagTopic> topics;
  for (const BagTopic& t : md.topics) topics[t.name] = t;
  std::map<std::string, std::uint64_t> counters;
  std::uint64_t total = 0;
  for (const fs::path& f : md.files.files) total += fs::file_size(f);
  Progress progress(options.progress, total);
  for (const fs::path& f : md.files.files) {
    if (md.files.storage == BagStorage::kSqlite3)
      read_sqlite(f, topics, counters, options, on_message, progress);
    else
      read_mcap_file(f, topics, counters, options, on_message, progress);
    progress.file_done(fs::file_size(f));
  }
  return topics;
}

BagInfo read_bag_info(const fs::path& bag, bool progress, bool decode) {
  BagInfo info;
  info.files = locate_bag(bag);
  std::map<std::string, BagTopicInfo> by_name;
  BagReadOptions options;
  options.progress = progress;
  const auto topics = read_bag(
      bag,
      [&](const BagMessage& m) {
        BagTopicInfo& t = by_name[m.topic->name];
        if (t.count == 0) t.first_ns = m.log_time_ns;
        t.first_ns = std::min(t.first_ns, m.log_time_ns);
        t.last_ns = std::max(t.last_ns, m.log_time_ns);
        ++t.count;
        if (info.messages == 0) info.start_ns = info.end_ns = m.log_time_ns;
        info.start_ns = std::min(info.start_ns, m.log_time_ns);
        info.end_ns = std::max(info.end_ns, m.log_time_ns);
        ++info.messages;
        info.bytes += m.size;
        if (decode && has_message_definition(m.topic->type)) {
          decode_bag_message(m);
          ++info.decoded;
        }
      },
      options);
  for (const auto& [name, topic] : topics) {
    BagTopicInfo t = by_name[name];
    t.topic = topic;
    t.decodable = topic.serialization_format == "cdr" && has_message_definition(topic.type);
    info.topics.push_back(t);
  }
  return info;
}

std::string bag_info_json(const BagInfo& info) {
  OrderedJson j;
  j["storage"] = to_string(info.files.storage);
  OrderedJson files = OrderedJson::array();
  for (const fs::path& f : info.files.files) files.push_back(f.string());
  j["files"] = files;
  j["messages"] = info.messages;
  j["payload_bytes"] = info.bytes;
  j["decoded_messages"] = info.decoded;
  j["start_ns"] = info.start_ns;
  j["end_ns"] = info.end_ns;
  j["duration_s"] = static_cast<double>(info.end_ns - info.start_ns) * 1e-9;
  OrderedJson topics = OrderedJson::array();
  for (const BagTopicInfo& t : info.topics) {
    OrderedJson o;
    o["name"] = t.topic.name;
    o["type"] = t.topic.type;
    o["serialization_format"] = t.topic.serialization_format;
    o["count"] = t.count;
    if (t.count > 0) {
      o["first_ns"] = t.first_ns;
      o["last_ns"] = t.last_ns;
    }
    o["decoded"] = t.decodable;  // false: listed and skipped by export
    topics.push_back(o);
  }
  j["topics"] = topics;
  return j.dump(2) + "\n";
}

}  // namespace tasc
