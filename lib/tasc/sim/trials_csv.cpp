// trials.csv: writing a study's rows in their canonical order and merging shards' files.
#include <algorithm>
#include <map>
#include <sstream>
#include <tuple>

#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/sim/replay.hpp"

namespace tasc {
namespace {
// Sort key of a trial row: task, method, scene, seed (numeric), user model.
using TrialKey = std::tuple<std::string, std::string, std::string, std::uint64_t, std::string>;
}  // namespace

std::string format_trials_csv(std::vector<TrialResult> results) {
  std::sort(results.begin(), results.end(), [](const TrialResult& a, const TrialResult& b) {
    return TrialKey{a.spec.task, to_string(a.spec.method), a.spec.scene, a.spec.seed,
                    to_string(a.user_model)} < TrialKey{b.spec.task, to_string(b.spec.method),
                                                        b.spec.scene, b.spec.seed,
                                                        to_string(b.user_model)};
  });
  std::ostringstream os;
  CsvWriter w(os, trials_csv_header());
  for (const TrialResult& r : results) {
    w.cell(r.spec.task)
        .cell(to_string(r.spec.method))
        .cell(r.spec.scene)
        .cell(std::to_string(r.spec.seed))
        .cell(to_string(r.user_model));
    w.cell(r.success)
        .cell(to_string(r.failure))
        .cell(r.completion_time_s)
        .cell(r.path_length_m)
        .cell(r.inputs);
    w.cell(r.rotation_inputs).cell(r.assisted_fraction);
    if (r.goal_accuracy)
      w.cell(*r.goal_accuracy);
    else
      w.cell("");
    w.cell(r.presses).cell(r.rotation_presses);
    if (r.time_to_grasp_s)
      w.cell(*r.time_to_grasp_s);
    else
      w.cell("");
    w.cell(r.to_grasp.inputs)
        .cell(r.to_grasp.rotation_inputs)
        .cell(r.to_grasp.presses)
        .cell(r.to_grasp.rotation_presses);
    w.end_row();
  }
  return os.str();
}

std::string merge_trials_csv(const std::vector<std::filesystem::path>& files) {
  const std::vector<std::string> header = trials_csv_header();
  std::map<TrialKey, std::pair<std::vector<std::string>, std::string>> rows;  // key -> cells, file
  for (const auto& f : files) {
    const CsvTable t = read_csv_file(f);
    if (t.header != header)
      throw InputError(f.string(), "header",
                       "not a trials.csv header (expected " + csv_header_line(header) + ")");
    for (const CsvRecord& rec : t.rows) {
      const std::optional<long long> seed = parse_int(rec.fields[3]);
      if (!seed || *seed < 0)
        throw InputError(f.string(), t.where(rec, 3), "expected a non-negative integer seed");
      TrialKey key{rec.fields[0], rec.fields[1], rec.fields[2], static_cast<std::uint64_t>(*seed),
                   rec.fields[4]};
      const auto [it, inserted] = rows.emplace(key, std::make_pair(rec.fields, f.string()));
      if (!inserted)
        throw InputError(f.string(), "line " + std::to_string(rec.line),
                         "trial " + rec.fields[0] + "/" + rec.fields[1] + "/" + rec.fields[2] +
                             "/" + rec.fields[3] + " also in " + it->second.second);
    }
  }
  std::ostringstream os;
  CsvWriter w(os, header);
  for (const auto& [key, row] : rows) {
    for (const std::string& c : row.first) w.cell(c);
    w.end_row();
  }
  return os.str();
}

}  // namespace tasc
