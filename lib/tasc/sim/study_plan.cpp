// Study planning: the trial plan of a study (task x method x user), its shards and the Slurm
// array's shard.
#include <algorithm>
#include <cstdlib>
#include <map>
#include <tuple>

#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/sim/replay.hpp"

namespace tasc {

void validate_study_spec(const StudySpec& spec) {
  if (spec.users < 1 || spec.users > kMaxUsersPerCell)
    throw UsageError("--users", "must be in 1.." + std::to_string(kMaxUsersPerCell));
  if (spec.methods.empty()) throw UsageError("--methods", "no method given");
}

std::vector<TrialSpec> plan_study(const std::vector<const ReplayScene*>& scenes,
                                  const StudySpec& spec) {
  validate_study_spec(spec);
  std::map<std::string, std::vector<std::string>> by_task;  // task -> scene ids (sorted)
  for (const ReplayScene* s : scenes)
    if (!s->truth.task.empty()) by_task[s->truth.task].push_back(s->id);
  for (auto& [task, ids] : by_task) std::sort(ids.begin(), ids.end());
  std::vector<std::string> tasks = spec.tasks;
  if (tasks.empty())
    for (const auto& [task, ids] : by_task) tasks.push_back(task);
  std::vector<TrialSpec> plan;
  for (const std::string& task : tasks) {
    const auto it = by_task.find(task);
    if (it == by_task.end())
      throw UsageError("--tasks", "no scene of the dataset has task '" + task + "'");
    for (const MethodId method : spec.methods)
      for (int k = 0; k < spec.users; ++k)
        plan.push_back({task, method, it->second[static_cast<std::size_t>(k) % it->second.size()],
                        spec.seed * 1000003ULL + static_cast<std::uint64_t>(k)});
  }
  std::sort(plan.begin(), plan.end(), [](const TrialSpec& a, const TrialSpec& b) {
    // By the method's name, the order of trials.csv (and so of the shards).
    const std::string_view ma = to_string(a.method), mb = to_string(b.method);
    return std::tie(a.task, ma, a.scene, a.seed) < std::tie(b.task, mb, b.scene, b.seed);
  });
  return plan;
}

std::vector<TrialSpec> shard_of(const std::vector<TrialSpec>& plan, int index, int count) {
  std::vector<TrialSpec> out;
  for (std::size_t i = 0; i < plan.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(count)) == index - 1) out.push_back(plan[i]);
  return out;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  const std::optional<long long> i =
      slash == std::string::npos ? std::nullopt : parse_int(text.substr(0, slash));
  const std::optional<long long> n =
      slash == std::string::npos ? std::nullopt : parse_int(text.substr(slash + 1));
  if (!i || !n || *n < 1 || *n > 100000 || *i < 1 || *i > *n)
    throw UsageError("--shard", "expected i/n with 1 <= i <= n; got '" + text + "'");
  return {static_cast<int>(*i), static_cast<int>(*n)};
}

std::pair<int, int> resolve_shard(const std::string& text) {
  if (text != "auto") return parse_shard(text);
  long long v[3] = {0, 0, 0};
  const char* const names[3] = {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN",
                                "SLURM_ARRAY_TASK_COUNT"};
  for (int k = 0; k < 3; ++k) {
    const char* env = std::getenv(names[k]);
    const std::optional<long long> x = env ? parse_int(env) : std::nullopt;
    if (!x)
      throw UsageError(
          "--shard",
          std::string("auto needs ") + names[k] +
              (env ? " to be an integer; got '" + std::string(env) + "'"
                   : " (set inside a Slurm job array: sbatch --array=...); it is not set"));
    v[k] = *x;
  }
  const long long i = v[0] - v[1] + 1, n = v[2];
  if (n < 1 || i < 1 || i > n)
    throw UsageError("--shard", "auto: array task " + std::to_string(v[0]) + " of a " +
                                    std::to_string(n) + "-task array starting at " +
                                    std::to_string(v[1]) +
                                    " is not a shard (use a contiguous --array=0-" +
                                    std::to_string(n - 1) + ")");
  return parse_shard(std::to_string(i) + "/" + std::to_string(n));
}

}  // namespace tasc
