#pragma once
// Resumable study shards (issue 17, docs/cluster.md "Resumable shards"): the append-only partial
// results of one `tasc replay --dataset` run, kept beside its output folder while it runs.
//
//   <out>.partial/study.json   what the run computes (options, shard, plan fingerprint)
//   <out>.partial/trials.csv   the trials.csv schema (format_trials_csv), one row appended per
//                              finished trial, in completion order, and flushed to disk by a
//                              background thread right after
//
// A run that is killed (scancel, a time limit, a node failure) and started again with the same
// arguments checks these files, skips the trials they hold and appends the rest. The final
// trials.csv is built from the partial file in the canonical order, so it is byte-identical to
// an uninterrupted run's.
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tasc/core/json_io.hpp"
#include "tasc/sim/replay.hpp"

namespace tasc {

// <out>.partial: the partial-results folder of an output folder (a sibling, so that a job's
// output folder still appears whole, on success only).
std::filesystem::path partial_folder_for(const std::filesystem::path& out);

// A fingerprint of a plan (count and FNV-1a 64 of the trial keys) for study.json: a partial file
// of a shard whose plan differs (other tasks, users, scenes, shard) is refused.
OrderedJson plan_fingerprint(const std::vector<TrialSpec>& plan, UserModel user_model);

class PartialTrials {
 public:
  // Opens the partial results in `folder`, creating them when absent. Existing files are
  // checked, and any problem is InputError (exit 3), never mixed in:
  //   study.json missing beside a trials.csv, or differing from `study` (the first differing key
  //   is named); trials.csv with another header, a truncated line (no line end, or fewer
  //   fields), a trial that is not one of `planned` (with `user_model`), or a trial twice.
  PartialTrials(std::filesystem::path folder, const OrderedJson& study,
                const std::vector<TrialSpec>& planned, UserModel user_model);
  ~PartialTrials();
  PartialTrials(const PartialTrials&) = delete;
  PartialTrials& operator=(const PartialTrials&) = delete;

  bool finished(const TrialSpec& spec) const;  // its row is in the partial file
  std::size_t finished_count() const { return finished_.size(); }
  // Appends the trial's row in one write(2): a SIGKILL lands between rows, never inside one.
  // The rows reach the disk in the background: a flusher thread calls fdatasync after each batch
  // of appends (one sync covers every row written before it), so a worker never waits for the
  // disk. Thread-safe. OutputError when the write, or an earlier background sync, fails.
  void append(const TrialResult& result);
  // The partial file's rows as the final trials.csv text (canonical order, merge_trials_csv).
  std::string trials_csv() const;
  const std::filesystem::path& folder() const { return folder_; }
  std::filesystem::path trials_path() const { return folder_ / "trials.csv"; }
  // Removes the folder (after the final output was committed).
  void remove();

 private:
  void load_existing(const OrderedJson& study, const std::vector<TrialSpec>& planned,
                     UserModel user_model);
  void flush_loop();    // the flusher thread: fdatasync while rows were written since the last
  void stop_flusher();  // syncs what is left and joins the thread

  std::filesystem::path folder_;
  std::set<std::string> finished_;  // trial keys (task, method, scene, seed)
  std::mutex mutex_;
  std::condition_variable wake_;            // an append, or stopping
  std::uint64_t written_ = 0, synced_ = 0;  // rows appended, rows covered by a finished sync
  bool stopping_ = false;
  int sync_errno_ = 0;  // the first failed background sync's errno
  std::thread flusher_;
  int fd_ = -1;
};

}  // namespace tasc
