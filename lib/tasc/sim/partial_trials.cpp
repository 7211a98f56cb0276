#include "tasc/sim/partial_trials.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <system_error>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"

namespace fs = std::filesystem;

namespace tasc {
namespace {

std::string trial_key(const std::string& task, const std::string& method, const std::string& scene,
                      std::uint64_t seed) {
  return task + '\x1f' + method + '\x1f' + scene + '\x1f' + std::to_string(seed);
}
std::string trial_key(const TrialSpec& s) {
  return trial_key(s.task, to_string(s.method), s.scene, s.seed);
}

// The header and one row as format_trials_csv writes them (the one trials.csv writer).
std::string header_text() { return format_trials_csv({}); }
std::string row_text(const TrialResult& r) {
  const std::string both = format_trials_csv({r});
  return both.substr(both.find('\n') + 1);
}

// The first top-level key (in the study's order) whose value differs between the two studies
// ("" when none).
std::string first_difference(const OrderedJson& study, const Json& there) {
  const Json here = Json::parse(study.dump());
  for (const auto& [key, value] : study.items())
    if (!there.contains(key) || there.at(key) != here.at(key)) return key;
  for (const auto& [key, value] : there.items())
    if (!here.contains(key)) return key;
  return "";
}

}  // namespace

fs::path partial_folder_for(const fs::path& out) {
  fs::path p = out.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "study/" -> "study"
  return p.parent_path() / (p.filename().string() + ".partial");
}

OrderedJson plan_fingerprint(const std::vector<TrialSpec>& plan, UserModel user_model) {
  std::uint64_t h = 14695981039346656037ULL;  // FNV-1a 64: offset basis and prime
  for (const TrialSpec& s : plan)
    for (const char c : trial_key(s) + '\x1e' + to_string(user_model) + '\x1d') {
      h ^= static_cast<unsigned char>(c);
      h *= 1099511628211ULL;
    }
  std::ostringstream hex;
  hex << std::hex << h;
  OrderedJson j;
  j["trials"] = plan.size();
  j["fnv1a64"] = hex.str();
  return j;
}

PartialTrials::PartialTrials(fs::path folder, const OrderedJson& study,
                             const std::vector<TrialSpec>& planned, UserModel user_model)
    : folder_(std::move(folder)) {
  std::error_code ec;
  const bool have_trials = fs::exists(trials_path(), ec);
  if (!have_trials) {
    fs::create_directories(folder_, ec);
    if (ec) throw OutputError(folder_.string(), "cannot create folder: " + ec.message());
    write_json_file(folder_ / "study.json", study);
    write_file_atomically(trials_path(), header_text());
  }
  fd_ = ::open(trials_path().c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0)
    throw OutputError(trials_path().string(),
                      std::string("cannot open for appending: ") + std::strerror(errno));
  // One writer at a time: a second run on the same output (a task Slurm started twice) would
  // append the same trials again.
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw OutputError(trials_path().string(),
                      "another tasc replay is writing these partial results (locked)");
  }
  if (have_trials) {
    try {
      load_existing(study, planned, user_model);
    } catch (...) {
      ::close(fd_);
      throw;
    }
  }
  flusher_ = std::thread(&PartialTrials::flush_loop, this);
}

PartialTrials::~PartialTrials() {
  stop_flusher();
  if (fd_ >= 0) ::close(fd_);
}

void PartialTrials::flush_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stopping_ || written_ > synced_; });
    if (written_ == synced_) return;  // stopping, and every row is on disk
    const std::uint64_t target = written_;
    lock.unlock();
    const int err = ::fdatasync(fd_) == 0 ? 0 : errno;
    lock.lock();
    if (err != 0 && sync_errno_ == 0) sync_errno_ = err;
    synced_ = target;
  }
}

void PartialTrials::stop_flusher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (flusher_.joinable()) flusher_.join();
}

void PartialTrials::load_existing(const OrderedJson& study, const std::vector<TrialSpec>& planned,
                                  UserModel user_model) {
  const fs::path study_path = folder_ / "study.json";
  const std::string hint = "; delete " + folder_.string() + " to start this run over";
  if (!fs::exists(study_path))
    throw InputError(study_path.string(), "",
                     "missing beside partial results " + trials_path().string() + hint);
  const Json there = read_json_file(study_path);
  const Json here = Json::parse(study.dump());
  const std::string key = first_difference(study, there);
  if (!key.empty())
    throw InputError(study_path.string(), key,
                     "the partial results are of another study (here " +
                         (here.contains(key) ? here.at(key).dump() : "absent") + ", there " +
                         (there.contains(key) ? there.at(key).dump() : "absent") + ")" + hint);

  const fs::path path = trials_path();
  const std::string text = read_text_file(path);
  if (!text.empty() && text.back() != '\n') {
    const std::size_t line =
        1 + static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
    throw InputError(path.string(), "line " + std::to_string(line),
                     "truncated: the last line has no line end (a write cut short)" + hint);
  }
  const CsvTable t =
      parse_csv(text, path.string());  // a row with fewer fields: InputError with its line
  if (t.header != parse_csv(header_text(), "trials.csv").header)
    throw InputError(path.string(), "header",
                     "not the trials.csv header of this tasc version" + hint);
  std::set<std::string> plan_keys;
  for (const TrialSpec& s : planned) plan_keys.insert(trial_key(s));
  const std::size_t c_task = t.column("task"), c_method = t.column("method"),
                    c_scene = t.column("scene"), c_seed = t.column("seed"),
                    c_user = t.column("user_model");
  for (const CsvRecord& rec : t.rows) {
    const std::optional<long long> seed = parse_int(rec.fields[c_seed]);
    if (!seed || *seed < 0)
      throw InputError(path.string(), t.where(rec, c_seed),
                       "expected a non-negative integer seed" + hint);
    const std::string k = trial_key(rec.fields[c_task], rec.fields[c_method], rec.fields[c_scene],
                                    static_cast<std::uint64_t>(*seed));
    const std::string name = rec.fields[c_task] + "/" + rec.fields[c_method] + "/" +
                             rec.fields[c_scene] + "/" + rec.fields[c_seed];
    if (rec.fields[c_user] != to_string(user_model) || !plan_keys.count(k))
      throw InputError(
          path.string(), "line " + std::to_string(rec.line),
          "trial " + name + " (" + rec.fields[c_user] + ") is not one of this run's trials" + hint);
    if (!finished_.insert(k).second)
      throw InputError(path.string(), "line " + std::to_string(rec.line),
                       "trial " + name + " appears twice" + hint);
  }
}

bool PartialTrials::finished(const TrialSpec& spec) const {
  return finished_.count(trial_key(spec)) > 0;
}

void PartialTrials::append(const TrialResult& result) {
  const std::string row = row_text(result);
  std::lock_guard<std::mutex> lock(mutex_);
  if (sync_errno_ != 0)
    throw OutputError(trials_path().string(), std::string("cannot flush the trials to disk: ") +
                                                  std::strerror(sync_errno_));
  // One write(2) per row: a SIGKILL lands between rows, never inside one.
  const ssize_t n = ::write(fd_, row.data(), row.size());
  if (n != static_cast<ssize_t>(row.size()))
    throw OutputError(trials_path().string(),
                      std::string("cannot append a trial: ") + std::strerror(errno));
  finished_.insert(trial_key(result.spec));
  ++written_;
  wake_.notify_one();
}

std::string PartialTrials::trials_csv() const { return merge_trials_csv({trials_path()}); }

void PartialTrials::remove() {
  stop_flusher();
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  fs::remove_all(folder_, ec);
}

}  // namespace tasc
