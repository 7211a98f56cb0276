// Resumable study shards (issue 17, docs/cluster.md): a shard SIGKILLed at a random trial and run
// again gives a trials.csv byte-identical to an uninterrupted run's; corrupt or foreign partial
// results are bad input (exit 3, one line) and are left as they were. `--shard auto` reads the
// Slurm array variables. No Slurm needed: the kill comes from this test.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <random>
#include <thread>

#include "support/test_support.hpp"

namespace tasc {
namespace {

namespace fs = std::filesystem;
using test::run_tasc;
using test::RunResult;
using test::slurp;
using test::spit;

const std::string kData = std::string(TASC_SOURCE_DIR) + "/tests/data/synth";
constexpr int kTrials = 27;  // 3 tasks (fixtures) x 3 methods x 3 users

std::vector<std::string> study(const fs::path& out, const std::string& seed = "5") {
  return {"replay",      "--dataset", kData,    "--users", "3",     "--methods", "teleop,tasc,vosa",
          "--timeout-s", "30",        "--seed", seed,      "--out", out.string()};
}

// Finished trials in a partial trials.csv (its lines less the header; 0 while it is absent).
int rows_in(const fs::path& file) {
  const std::string t = slurp(file);
  return t.empty() ? 0 : static_cast<int>(std::count(t.begin(), t.end(), '\n')) - 1;
}

// Starts `tasc args` and SIGKILLs it as soon as its partial file holds `at_least` trials.
// Returns false when the run ended by itself first.
bool kill_after(const std::vector<std::string>& args, const fs::path& partial_trials,
                int at_least) {
  std::vector<std::string> argv_s = {test::tasc_binary()};
  for (const std::string& a : test::with_test_prepared_cache(args)) argv_s.push_back(a);
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (rows_in(partial_trials) < at_least) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

// The reference: the same study run once, uninterrupted, on one thread.
const std::string& reference_trials() {
  static const std::string text = [] {
    test::TempDir dir;
    auto a = study(dir / "ref");
    a.insert(a.end(), {"--threads", "1"});
    const auto r = run_tasc(a);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return slurp(dir / "ref/trials.csv");
  }();
  return text;
}

TEST(CliResume, ShardKilledAtARandomTrialAndRerunIsByteIdentical) {
  // A random kill point, printed so that a failure can be replayed (TASC_KILL_AT=k).
  const char* fixed = std::getenv("TASC_KILL_AT");
  std::random_device entropy;
  const int k =
      fixed ? std::atoi(fixed) : std::uniform_int_distribution<int>(1, kTrials - 2)(entropy);
  std::cout << "killing the shard once its partial file holds " << k << " of " << kTrials
            << " trials (TASC_KILL_AT)\n";
  test::TempDir dir;
  const fs::path out = dir / "study", partial = dir / "study.partial/trials.csv";
  auto first = study(out);
  first.insert(first.end(), {"--threads", "1"});
  ASSERT_TRUE(kill_after(first, partial, k)) << "the run finished before the kill";
  EXPECT_FALSE(fs::exists(out)) << "a killed run must not leave an output folder";
  const int kept = rows_in(partial);
  EXPECT_GE(kept, k);
  EXPECT_LT(kept, kTrials);
  // Every line of the partial file is whole: the kill fell between two appends.
  const std::string partial_text = slurp(partial);
  ASSERT_FALSE(partial_text.empty());
  EXPECT_EQ(partial_text.back(), '\n');

  auto again = study(out);
  again.insert(again.end(), {"--threads", "2"});
  const auto r = run_tasc(again);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::to_string(kept) + " of " + std::to_string(kTrials) +
                       " trials already finished"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(out / "trials.csv"), reference_trials());
  EXPECT_FALSE(fs::exists(dir / "study.partial"))
      << "the partial results are removed once the output is written";
}

TEST(CliResume, KilledShardOfATwoWaySplitMergesToTheSingleRun) {
  test::TempDir dir;
  auto s1 = study(dir / "s1");
  s1.insert(s1.end(), {"--shard", "1/2", "--threads", "1"});
  ASSERT_TRUE(kill_after(s1, dir / "s1.partial/trials.csv", 3));
  ASSERT_EQ(run_tasc(s1).exit_code, 0);
  auto s2 = study(dir / "s2");
  s2.insert(s2.end(), {"--shard", "2/2"});
  ASSERT_EQ(run_tasc(s2).exit_code, 0);
  const auto m = run_tasc({"replay", "--merge", (dir / "s1/trials.csv").string(),
                           (dir / "s2/trials.csv").string(), "--out", (dir / "merged").string()});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(slurp(dir / "merged/trials.csv"), reference_trials());
}

// A partial folder left by a kill, for the corruption cases below.
class CorruptPartial : public ::testing::Test {
 protected:
  void SetUp() override {
    auto a = study(dir_ / "study");
    a.insert(a.end(), {"--threads", "1"});
    ASSERT_TRUE(kill_after(a, trials(), 4));
  }
  fs::path trials() const { return dir_ / "study.partial/trials.csv"; }
  fs::path study_json() const { return dir_ / "study.partial/study.json"; }
  // Runs the study again: exit 3, one stderr line holding `mention`, no output, partial untouched.
  void expect_refused(const std::string& mention) {
    const std::string before = slurp(trials()), before_json = slurp(study_json());
    const auto r = run_tasc(study(dir_ / "study"));
    EXPECT_EQ(r.exit_code, 3) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("tasc: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << "'" << mention << "' not in: " << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "study"));
    EXPECT_EQ(slurp(trials()), before) << "a refused partial file is never changed";
    EXPECT_EQ(slurp(study_json()), before_json);
  }
  test::TempDir dir_;
};

TEST_F(CorruptPartial, TruncatedLastLineIsExit3) {
  std::string t = slurp(trials());
  t.resize(t.size() - 4);  // the end of the last row, line end included
  spit(trials(), t);
  expect_refused(trials().string() + ": line " +
                 std::to_string(std::count(t.begin(), t.end(), '\n') + 1) + ": truncated");
}

TEST_F(CorruptPartial, RowCutShortInsideTheFileIsExit3) {
  std::string t = slurp(trials());
  const std::size_t row2 = t.find('\n') + 1, end2 = t.find('\n', row2);
  t.erase(t.rfind(',', end2 - 1), end2 - t.rfind(',', end2 - 1));  // row 2 loses its last field
  spit(trials(), t);
  expect_refused(trials().string() + ": line 2");
}

TEST_F(CorruptPartial, WrongHeaderIsExit3) {
  std::string t = slurp(trials());
  t.replace(0, 4, "trial");
  spit(trials(), t);
  expect_refused(trials().string() + ": header");
}

TEST_F(CorruptPartial, PartialResultsOfAnotherStudyAreExit3) {
  // The partial folder of the same study with another seed, moved in place.
  auto other = study(dir_ / "other", "6");
  other.insert(other.end(), {"--threads", "1"});
  ASSERT_TRUE(kill_after(other, dir_ / "other.partial/trials.csv", 2));
  fs::rename(dir_ / "study.partial", dir_ / "ours.partial");
  fs::rename(dir_ / "other.partial", dir_ / "study.partial");
  expect_refused(study_json().string() + ": seed: the partial results are of another study");
  // Its trials under our study.json: each row is checked against this run's plan.
  fs::copy_file(dir_ / "ours.partial/study.json", study_json(),
                fs::copy_options::overwrite_existing);
  expect_refused(trials().string() + ": line 2: trial ");
}

TEST_F(CorruptPartial, TrialTwiceIsExit3) {
  std::string t = slurp(trials());
  const std::size_t row2 = t.find('\n') + 1;
  t += t.substr(row2, t.find('\n', row2) + 1 - row2);
  spit(trials(), t);
  expect_refused("appears twice");
}

TEST(CliResume, ASecondRunOnTheSamePartialResultsIsRefused) {
  // Slurm can start one array task twice (a node lost and found): while one run holds the
  // partial file's lock (here: this test, as the first run would), another must not append.
  test::TempDir dir;
  auto a = study(dir / "study");
  a.insert(a.end(), {"--threads", "1"});
  const fs::path partial = dir / "study.partial/trials.csv";
  ASSERT_TRUE(kill_after(a, partial, 2));
  const std::string before = slurp(partial);
  const int fd = ::open(partial.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const RunResult second = run_tasc(a);
  ::close(fd);  // releases the lock
  EXPECT_EQ(second.exit_code, 1) << second.err;
  EXPECT_NE(
      second.err.find(partial.string() + ": another tasc replay is writing these partial results"),
      std::string::npos)
      << second.err;
  EXPECT_EQ(std::count(second.err.begin(), second.err.end(), '\n'), 1) << second.err;
  EXPECT_EQ(slurp(partial), before);
  EXPECT_FALSE(fs::exists(dir / "study"));
  // Once the lock is free the run resumes and finishes.
  const auto r = run_tasc(a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(dir / "study/trials.csv"), reference_trials());
}

TEST(CliResume, ShardAutoReadsTheSlurmArrayVariables) {
  test::TempDir dir;
  // Task 12 of --array=11-13 is shard 2/3: the same trials as --shard 2/3.
  auto expl = study(dir / "explicit");
  expl.insert(expl.end(), {"--shard", "2/3"});
  ASSERT_EQ(run_tasc(expl).exit_code, 0);
  ::setenv("SLURM_ARRAY_TASK_ID", "12", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "11", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "3", 1);
  auto aut = study(dir / "auto");
  aut.insert(aut.end(), {"--shard", "auto"});
  const auto r = run_tasc(aut);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(dir / "auto/trials.csv"), slurp(dir / "explicit/trials.csv"));
  EXPECT_NE(slurp(dir / "auto/run.json").find("\"shard\": \"2/3\""), std::string::npos);
  // Without the variables: a usage error naming the one that is missing.
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  auto none = study(dir / "none2");
  none.insert(none.end(), {"--shard", "auto"});
  const auto e = run_tasc(none);
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("--shard: auto needs SLURM_ARRAY_TASK_COUNT"), std::string::npos) << e.err;
  EXPECT_FALSE(fs::exists(dir / "none2"));
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
}

}  // namespace
}  // namespace tasc
