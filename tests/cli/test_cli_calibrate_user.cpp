// tasc calibrate-user end to end: identifiability (traces of a known profile, written by
// `replay --traces`, give back its parameters), determinism (the same targets and seeds give a
// byte-identical fitted profile for any thread count; a profile's trials.csv does not depend on
// the thread count), run.json's record of the profile, and bad profiles.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/test_support.hpp"

namespace tasc {
namespace {

using test::run_tasc;
using test::slurp;
namespace fs = std::filesystem;

const std::string kSource = TASC_SOURCE_DIR;
const std::string kData = kSource + "/tests/data/synth";

// The known user: every value differs from the defaults and from the calibration's start.
const std::string kKnown =
    "model: keyboard\n"
    "key_translation_step_m: 0.008\n"
    "key_rotation_step_rad: 0.06\n"
    "reaction_time_s: 0.2\n"
    "hold_mean_s: 0.6\n"
    "think_pause_mean_s: 2\n"
    "think_pause_probability: 0.25\n"
    "counter_rotation_s: 0.8\n"
    "stuck_time_s: 0.6\n"
    "tap_distance_m: 0.04\n";
// The calibration's start: the known user with the parameters to recover set wrong.
const std::string kStart =
    "model: keyboard\n"
    "key_translation_step_m: 0.005\n"
    "key_rotation_step_rad: 0.075\n"
    "reaction_time_s: 0.15\n"
    "hold_mean_s: 0.3\n"
    "think_pause_mean_s: 1\n"
    "think_pause_probability: 0.5\n"
    "counter_rotation_s: 0.8\n"
    "stuck_time_s: 0.6\n";

// "key: value" of a profile text.
double value_of(const std::string& profile, const std::string& key) {
  const auto at = profile.find("\n" + key + ": ");
  if (at == std::string::npos) return std::nan("");
  return std::stod(profile.substr(at + key.size() + 3));
}

TEST(CliCalibrateUser, RecoversAKnownProfileFromItsTraces) {
  test::TempDir dir;
  test::spit(dir.path() / "known.yaml", kKnown);
  test::spit(dir.path() / "start.yaml", kStart);
  const auto gen =
      run_tasc({"replay", "--dataset", kData, "--tasks", "banana-plate", "--methods", "teleop",
                "--users", "16", "--user-profile", (dir.path() / "known.yaml").string(), "--traces",
                "--seed", "3", "--out", (dir.path() / "gen").string()});
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  const auto cal = run_tasc({"calibrate-user", "--dataset", kData, "--traces",
                             (dir.path() / "gen/traces").string(), "--profile",
                             (dir.path() / "start.yaml").string(), "--fit",
                             "tap_distance_m:0.005:0.1", "--users", "16", "--seed", "11",
                             "--max-evaluations", "30", "--out", (dir.path() / "cal").string()});
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  EXPECT_NE(cal.err.find("evaluation 1/30"), std::string::npos);  // progress on stderr
  const std::string fitted = slurp(dir.path() / "cal/profile.yaml");
  // Shown directly by the logs: within 10 %.
  for (const auto& [key, truth] :
       std::vector<std::pair<std::string, double>>{{"key_translation_step_m", 0.008},
                                                   {"key_rotation_step_rad", 0.06},
                                                   {"reaction_time_s", 0.2},
                                                   {"hold_mean_s", 0.6},
                                                   {"think_pause_mean_s", 2.0},
                                                   {"think_pause_probability", 0.25}})
    EXPECT_NEAR(value_of(fitted, key), truth, 0.1 * truth) << key;
  // Fitted to the per-task means (other users: seed 11, not 3): within 20 %.
  EXPECT_NEAR(value_of(fitted, "tap_distance_m"), 0.04, 0.2 * 0.04);
  // Assisted traces are refused: users are calibrated on unassisted trials only.
  fs::create_directories(dir.path() / "assisted");
  for (const auto& e : fs::directory_iterator(dir.path() / "gen/traces")) {
    std::string name = e.path().filename().string();
    name.replace(name.find("__teleop__"), 10, "__tasc__");
    fs::copy_file(e.path(), dir.path() / "assisted" / name);
    break;
  }
  const auto bad =
      run_tasc({"calibrate-user", "--dataset", kData, "--traces",
                (dir.path() / "assisted").string(), "--out", (dir.path() / "bad").string()});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("method"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir.path() / "bad"));
}

TEST(CliCalibrateUser, SameTargetsAndSeedsGiveAByteIdenticalProfile) {
  test::TempDir dir;
  test::spit(
      dir.path() / "targets.csv",
      "# a made-up "
      "target\ntask,completion_time_s,path_length_m,inputs,success_rate\nmarker-mug,40,1.5,200,\n");
  std::vector<std::string> out;
  for (const std::string threads : {"1", "2"}) {
    out.push_back((dir.path() / ("t" + threads)).string());
    const auto r = run_tasc(
        {"calibrate-user", "--dataset", kData, "--targets", (dir.path() / "targets.csv").string(),
         "--profile", kSource + "/configs/users/human.yaml", "--fit",
         "key_translation_step_m:0.003:0.02,think_pause_probability:0.05:0.8", "--users", "4",
         "--max-evaluations", "8", "--threads", threads, "--out", out.back()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(slurp(out[0] + "/profile.yaml"), slurp(out[1] + "/profile.yaml"));
  EXPECT_EQ(slurp(out[0] + "/calibration.md"), slurp(out[1] + "/calibration.md"));
  EXPECT_NE(slurp(out[0] + "/calibration.md").find("| marker-mug | inputs | 200.000 |"),
            std::string::npos);
}

TEST(CliCalibrateUser, AProfilesTrialsDoNotDependOnTheThreadCountAndRunJsonRecordsIt) {
  test::TempDir dir;
  const std::string profile = kSource + "/configs/users/human.yaml";
  std::vector<std::string> out;
  for (const std::string threads : {"1", "2"}) {
    out.push_back((dir.path() / ("t" + threads)).string());
    const auto r = run_tasc({"replay", "--dataset", kData, "--users", "3", "--methods",
                             "teleop,tasc", "--user-profile", profile, "--threads", threads,
                             "--timeout-s", "60", "--out", out.back()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(slurp(out[0] + "/trials.csv"), slurp(out[1] + "/trials.csv"));
  const auto run = nlohmann::json::parse(slurp(out[0] + "/run.json"));
  EXPECT_EQ(run["user_profile"]["file"], profile);
  EXPECT_EQ(run["user_profile"]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(run["user_profile"]["parameters"]["hold_mean_s"], 0.5);
}

TEST(CliCalibrateUser, BadProfilesAreBadInputNamingFileAndKey) {
  test::TempDir dir;
  test::spit(dir.path() / "p.yaml", "model: keyboard\nthink_pause_mean: 2\n");
  const auto r = run_tasc({"replay", "--dataset", kData, "--users", "1", "--user-profile",
                           (dir.path() / "p.yaml").string(), "--out", (dir.path() / "o").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("p.yaml"), std::string::npos);
  EXPECT_NE(r.err.find("think_pause_mean"), std::string::npos);
  EXPECT_EQ(test::count_lines(r.err), 1);
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
}

// success_time_s (the paper's real-robot execution time) is the mean time of the successful
// teleop trials only: checked against replay's trials.csv of the same users (the calibration's
// plan is the study plan of teleop, the task, --users and --seed), with a timeout short enough
// that some trials fail.
TEST(CliCalibrateUser, SuccessTimeIsTheMeanOverTheSuccessfulTrialsOfTheSameUsers) {
  test::TempDir dir;
  test::spit(dir.path() / "targets.csv",
             "task,completion_time_s,path_length_m,inputs,success_rate,success_time_s\n"
             "banana-plate,,,,0.5,30\n");
  const std::string profile = kSource + "/configs/users/human.yaml";
  const auto cal = run_tasc({"calibrate-user", "--dataset", kData, "--targets",
                             (dir.path() / "targets.csv").string(), "--profile", profile, "--users",
                             "8", "--timeout-s", "75", "--out", (dir.path() / "cal").string()});
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const auto rep = run_tasc({"replay", "--dataset", kData, "--tasks", "banana-plate", "--methods",
                             "teleop", "--users", "8", "--user-profile", profile, "--timeout-s",
                             "75", "--out", (dir.path() / "rep").string()});
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  std::istringstream csv(slurp(dir.path() / "rep/trials.csv"));
  std::string line;
  std::getline(csv, line);
  const auto column = [&](const std::string& name) {
    std::istringstream h(line);
    int i = 0;
    for (std::string c; std::getline(h, c, ',');) {
      if (c == name) return i;
      ++i;
    }
    return -1;
  };
  const int success_col = column("success"), time_col = column("completion_time_s");
  double n = 0, successes = 0, time_sum = 0;
  for (std::string row; std::getline(csv, row);) {
    std::vector<std::string> f;
    std::istringstream r(row);
    for (std::string c; std::getline(r, c, ',');) f.push_back(c);
    n += 1;
    if (f[success_col] == "1") {
      successes += 1;
      time_sum += std::stod(f[time_col]);
    }
  }
  ASSERT_EQ(n, 8);
  ASSERT_GT(successes, 0);
  ASSERT_LT(successes, n);  // some fail: the mean over successes differs from the mean over all
  const auto j = nlohmann::json::parse(slurp(dir.path() / "cal/calibration.json"));
  std::map<std::string, double> start;
  for (const auto& row : j["targets_vs_fitted"])
    start[row["metric"].get<std::string>()] = row["start"].get<double>();
  EXPECT_NEAR(start.at("success_rate"), successes / n, 1e-12);
  EXPECT_NEAR(start.at("success_time_s"), time_sum / successes, 1e-9);
  // A negative execution time is bad input naming the file and the column.
  test::spit(dir.path() / "bad.csv",
             "task,completion_time_s,path_length_m,inputs,success_time_s\nbanana-plate,,,,-3\n");
  const auto bad =
      run_tasc({"calibrate-user", "--dataset", kData, "--targets",
                (dir.path() / "bad.csv").string(), "--out", (dir.path() / "bad").string()});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("success_time_s"), std::string::npos) << bad.err;
  EXPECT_EQ(test::count_lines(bad.err), 1);
}

}  // namespace
}  // namespace tasc
