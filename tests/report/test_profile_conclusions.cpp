// Which conclusions survive the user model: signs of paired differences under several profiles,
// checked against hand-computed differences of small trials.csv files.
#include <gtest/gtest.h>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/report/profile_conclusions.hpp"

namespace tasc {
namespace {

const std::string kHeader = csv_header_line(kTrialsColumns) + "\n";

std::string row(const std::string& method, int seed, double time, double path, int inputs,
                int success) {
  return "mm," + method + ",s0," + std::to_string(seed) + ",keyboard," + std::to_string(success) +
         "," + (success ? "" : "timeout") + "," + std::to_string(time) + "," +
         std::to_string(path) + "," + std::to_string(inputs) + ",0,0.5,\n";
}

TEST(ProfileConclusions, SignsOfPairedDifferencesHoldFlipOrVanish) {
  test::TempDir dir;
  // Profile a: tasc faster (-10, -20 s), shorter (-0.1, -0.1), more inputs (+5, +5), same success.
  test::spit(dir.path() / "a.csv",
             kHeader + row("teleop", 1, 50, 1.0, 100, 1) + row("teleop", 2, 60, 1.2, 110, 1) +
                 row("tasc", 1, 40, 0.9, 105, 1) + row("tasc", 2, 40, 1.1, 115, 1));
  // Profile b: tasc faster (-5, -5), longer (+0.2, +0.1), more inputs (+1, +3), one more success.
  test::spit(dir.path() / "b.csv",
             kHeader + row("teleop", 1, 50, 1.0, 100, 0) + row("teleop", 2, 60, 1.2, 110, 1) +
                 row("tasc", 1, 45, 1.2, 101, 1) + row("tasc", 2, 55, 1.3, 113, 1));
  const std::vector<ProfileStudy> studies = {
      parse_profile_study("a=" + (dir.path() / "a.csv").string()),
      parse_profile_study("b=" + (dir.path() / "b.csv").string())};
  const auto c = profile_conclusions(studies);
  ASSERT_EQ(c.size(), 4u);  // one task x one method x four metrics
  std::map<std::string, const ProfileConclusion*> by;
  for (const auto& x : c) by[x.metric] = &x;
  EXPECT_EQ(by["completion_time_s"]->verdict, "holds");
  EXPECT_DOUBLE_EQ(by["completion_time_s"]->cells[0].mean_diff, -15.0);
  EXPECT_DOUBLE_EQ(by["completion_time_s"]->cells[1].mean_diff, -5.0);
  EXPECT_DOUBLE_EQ(by["completion_time_s"]->cells[0].ratio, 80.0 / 110.0);
  EXPECT_EQ(by["path_length_m"]->verdict, "flips");
  EXPECT_EQ(by["inputs"]->verdict, "holds");
  EXPECT_EQ(by["success"]->verdict, "vanishes");  // 0 under a, + under b
  EXPECT_EQ(by["success"]->cells[1].sign, 1);
  const std::string md = profile_conclusions_markdown(studies, c);
  EXPECT_NE(md.find("2 hold under every profile, 1 flip, 1 vanish"), std::string::npos) << md;
  EXPECT_THROW(parse_profile_study("no-equals-sign"), UsageError);
  test::spit(dir.path() / "bad.csv", "a,b\n1,2\n");
  EXPECT_THROW(profile_conclusions({{"x", dir.path() / "bad.csv"}}), InputError);
}

}  // namespace
}  // namespace tasc
