#pragma once
// Which conclusions of a simulated user study survive the user model (docs/report.md "User
// profiles"): the same study run under several user profiles (trials.csv each); per task, method
// (against the reference, teleop) and metric, the sign of the mean paired difference (pairs =
// same scene and seed) under every profile, its paired-t p, the ratio method / reference, and
// whether the sign holds under every profile or flips.
#include <filesystem>
#include <string>
#include <vector>

#include "tasc/core/formats.hpp"

namespace tasc {

struct ProfileStudy {
  std::string name;  // e.g. "fitted", "default", "fitted speed x0.5"
  std::filesystem::path trials_csv;
};
// "NAME=FILE"; UsageError("--profile-study") otherwise.
ProfileStudy parse_profile_study(const std::string& text);

struct ProfileCell {
  std::size_t pairs = 0;
  double mean_diff = 0.0;  // method - reference
  double p = 0.0;          // paired t, two-sided (NaN when undefined)
  double ratio = 0.0;      // mean(method) / mean(reference) (NaN when the reference mean is 0)
  int sign = 0;            // -1, 0, +1 of mean_diff
};
struct ProfileConclusion {
  std::string task, method, metric;
  std::vector<ProfileCell> cells;  // per study, in the given order
  bool holds = false;              // the same non-zero sign under every study
  // "holds", "flips" (both signs occur), "vanishes" (one non-zero sign, zero or no pairs under
  // some study) or "no difference" (zero everywhere).
  std::string verdict;
};
// InputError(file, column, ...) for a file that is not a trials.csv.
std::vector<ProfileConclusion> profile_conclusions(
    const std::vector<ProfileStudy>& studies,
    const std::string& reference = to_string(MethodId::kTeleop));
// The summary.md section ("## Conclusions under every user profile") and a CSV of the cells.
std::string profile_conclusions_markdown(const std::vector<ProfileStudy>& studies,
                                         const std::vector<ProfileConclusion>& conclusions);
std::string profile_conclusions_csv(const std::vector<ProfileStudy>& studies,
                                    const std::vector<ProfileConclusion>& conclusions);

}  // namespace tasc
