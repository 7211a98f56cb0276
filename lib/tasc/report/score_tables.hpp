#pragma once
// The tables of `tasc score` (docs/report.md): efficiency per task, user model and method;
// robustness per object count; paired comparisons against a reference method; goal-inference
// and alignment summaries. Pure computations over validated inputs, plus their CSV writers.
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "tasc/core/formats.hpp"
#include "tasc/report/score_inputs.hpp"
#include "tasc/report/statistics.hpp"

namespace tasc {

struct ScoreOptions {
  // Comparisons: every other method against each of these, in turn (`--reference`, repeatable).
  std::vector<std::string> reference_methods = {to_string(MethodId::kTeleop)};
  // summary.md lists the paired comparisons of this method (all of them in comparisons.csv);
  // every method's when it has no trials.
  std::string headline_method = to_string(MethodId::kTasc);
  std::size_t wilcoxon_exact_max_n = kWilcoxonExactMaxN;
};

// Trial costs summarised and compared (docs/report.md "Costs"): totals, key presses, and the split
// at the grasp ("grasp_" = up to and including the tick the world attached the actor; the whole
// trial when it never did; "interaction_" = the rest). Each is reported twice: over all trials
// (a failed trial counted up to its end: a timeout's time is the timeout) and over successful
// trials only.
inline const std::vector<std::string>& cost_metrics() {
  static const std::vector<std::string> m = {"completion_time_s",
                                             "path_length_m",
                                             "inputs",
                                             "presses",
                                             "rotation_inputs",
                                             "rotation_presses",
                                             "grasp_time_s",
                                             "interaction_time_s",
                                             "grasp_inputs",
                                             "interaction_inputs",
                                             "grasp_rotation_inputs",
                                             "interaction_rotation_inputs",
                                             "grasp_presses",
                                             "interaction_presses"};
  return m;
}
// Metrics compared: success (0/1 over all trials), then every cost metric.
const std::vector<std::string>& trial_metrics();
// Which trials a statistic is over.
enum class TrialSet { kAll, kSuccessful };
const char* to_string(TrialSet s);  // "all", "success"

struct EfficiencyRow {
  std::string task, user_model, method;
  std::size_t n = 0, n_success = 0;
  double success_rate = 0.0;
  SampleStats completion_time_s, path_length_m, inputs, rotation_inputs;  // successful trials
  SampleStats assisted_fraction, goal_accuracy;  // all trials (accuracy: non-empty)
  std::map<std::string, std::size_t> failures;   // failure name -> count
  std::size_t n_grasped = 0;                     // trials that grasped the actor
  // Per cost metric (cost_metrics()), over all trials and over successful ones; n = 0 where the
  // trials.csv had no such column.
  std::map<std::string, SampleStats> all_trials, successful;
};

struct RobustnessRow {
  long long n_objects = 0;  // graph nodes (relations.csv n_objects)
  std::size_t n_scenes = 0;
  double rel_sr = 0.0, aff_sr = 0.0;
  double aff_sr_implied = 0.0;  // NaN when relations.csv has no aff_success_implied column
  SampleStats rel_rr;
};

struct ComparisonRow {
  std::string task, user_model, method, reference, metric;
  TrialSet trials = TrialSet::kAll;  // pairs of all trials, or of trials both of which succeeded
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
  std::vector<EfficiencyRow> efficiency;  // sorted by task, user_model, method
  std::vector<RobustnessRow> robustness;  // sorted by n_objects
  std::vector<ComparisonRow>
      comparisons;              // sorted by task, user_model, reference, method, metric order
  std::string headline_method;  // ScoreOptions::headline_method, when it has trials
  std::vector<InferenceRow> inference;  // sorted by model, phase
  AlignSummary align;
  std::vector<std::string> warnings;  // e.g. no reference trials for a task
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

// Where the study's direction differs from the paper's (TASC paper, simulation table: TASC needs
// less time and fewer inputs than Teleop, TASC-minus and VOSA on every task, and succeeds at least
// as often): one line per disagreeing (task, reference, metric), over all trials. docs/replay.md
// gives the reasons as far as they are known.
struct PaperDisagreement {
  std::string task, user_model, reference, metric;
  double mean_diff = 0.0;  // tasc - reference
  std::string paper;       // the paper's direction, e.g. "TASC lower"
};
std::vector<PaperDisagreement> paper_disagreements(const ScoreTables& tables);
std::string paper_disagreements_markdown(const ScoreTables& tables);

}  // namespace tasc
