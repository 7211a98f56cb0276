#pragma once
// The tables of `tasc score` (docs/report.md): efficiency per task, user model and method;
// robustness per object count; paired comparisons against a reference method; goal-inference
// and alignment summaries. Pure computations over validated inputs, plus their CSV writers.
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "tasc/report/score_inputs.hpp"
#include "tasc/report/statistics.hpp"

namespace tasc {

struct ScoreOptions {
  std::string reference_method = "teleop";  // comparisons: every other method against this one
  std::size_t wilcoxon_exact_max_n = kWilcoxonExactMaxN;
};

// Trial metrics compared and summarised. `success` is 0/1 over all trials; the others are taken
// over successful trials only (a failed trial's time is a timeout, not a completion time).
inline const std::vector<std::string>& trial_metrics() {
  static const std::vector<std::string> m = {"success", "completion_time_s", "path_length_m", "inputs",
                                             "rotation_inputs"};
  return m;
}

struct EfficiencyRow {
  std::string task, user_model, method;
  std::size_t n = 0, n_success = 0;
  double success_rate = 0.0;
  SampleStats completion_time_s, path_length_m, inputs, rotation_inputs;  // successful trials
  SampleStats assisted_fraction, goal_accuracy;                            // all trials (accuracy: non-empty)
  std::map<std::string, std::size_t> failures;                             // failure name -> count
};

struct RobustnessRow {
  long long n_objects = 0;  // graph nodes (relations.csv n_objects)
  std::size_t n_scenes = 0;
  double rel_sr = 0.0, aff_sr = 0.0;
  SampleStats rel_rr;
};

struct ComparisonRow {
  std::string task, user_model, method, reference, metric;
  std::size_t n_pairs = 0;
  double mean_method = 0.0, mean_reference = 0.0;
  PairedTTest t;     // on d = method - reference
  WilcoxonResult w;  // on the same d
};

struct InferenceRow {
  std::string model, phase;
  std::size_t n_trials = 0;
  SampleStats accuracy, first_correct_s, convergence_s;  // over trials where defined
};

struct AlignSummary {
  std::size_t n_edges = 0, n_with_truth = 0, n_degenerate = 0;
  double aff_sr = 0.0;  // over edges with ground truth; NaN without any
  SampleStats angle_rad, residual_max;
};

struct ScoreTables {
  std::vector<EfficiencyRow> efficiency;    // sorted by task, user_model, method
  std::vector<RobustnessRow> robustness;    // sorted by n_objects
  std::vector<ComparisonRow> comparisons;   // sorted by task, user_model, method, metric order
  std::vector<InferenceRow> inference;      // sorted by model, phase
  AlignSummary align;
  std::vector<std::string> warnings;        // e.g. no reference trials for a task
};

ScoreTables compute_score_tables(const ScoreInputs& inputs, const ScoreOptions& options = {});

// The gated metrics, keyed as in the baseline CSV (docs/report.md "Baseline"), e.g.
// efficiency/<task>/<user_model>/<method>/inputs_mean, robustness/<n>/rel_sr. Undefined values
// (no successful trial) are left out.
std::map<std::string, double> score_metrics(const ScoreTables& tables);

// CSV writers (headers in docs/report.md). NaN is written as an empty cell.
void write_efficiency_csv(std::ostream& out, const ScoreTables& tables);
void write_robustness_csv(std::ostream& out, const ScoreTables& tables);
void write_comparisons_csv(std::ostream& out, const ScoreTables& tables);
void write_inference_csv(std::ostream& out, const ScoreTables& tables);

// The tables as Markdown sections (no title, no provenance: see write_summary_md).
std::string tables_markdown(const ScoreTables& tables);

}  // namespace tasc
