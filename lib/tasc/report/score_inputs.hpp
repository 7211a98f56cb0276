#pragma once
// Reading and merging the per-scene and per-trial CSVs that `tasc score` summarises:
// relations.csv (build-graph), trials.csv (replay, shards included), posterior.csv and
// summary.csv (infer), align.csv (solve-align). Formats: docs/formats.md and docs/report.md.
//
// A file's kind is recognised by its header; every row is validated. Failure modes (all
// InputError, CLI exit 3, thrown before anything is written): unreadable file, a header that is
// none of the kinds (field "header"), a missing or unknown column, a bad cell
// ("line N, column 'x'"), the same trial (task, method, scene, seed, user_model) or the same
// scene (dataset, scene) twice (naming both files and lines), the same file given twice.
#include <filesystem>
#include <string>
#include <vector>

namespace tasc {

enum class ScoreFileKind { kRelations, kTrials, kPosterior, kInferSummary, kAlign };
const char* to_string(ScoreFileKind kind);

struct TrialRow {
  std::string task, method, scene;
  long long seed = 0;
  std::string user_model;
  bool success = false;
  std::string failure;  // empty when success
  double completion_time_s = 0.0, path_length_m = 0.0;
  long long inputs = 0, rotation_inputs = 0;
  double assisted_fraction = 0.0;
  double goal_accuracy = 0.0;  // NaN when the cell is empty
  // Optional columns (trials.csv from before they existed: NaN / false). Key-down transitions,
  // and the counts up to the grasp (docs/replay.md); time_to_grasp_s is NaN when the trial never
  // grasped the actor (its whole length is then "before the grasp").
  bool has_presses = false, has_phases = false;
  double presses = 0.0, rotation_presses = 0.0;
  double time_to_grasp_s = 0.0, inputs_to_grasp = 0.0, rotation_inputs_to_grasp = 0.0,
         presses_to_grasp = 0.0, rotation_presses_to_grasp = 0.0;
  std::string source;  // file
  std::size_t line = 0;
};

struct RelationRow {  // kind=scene rows; summary rows are checked and then recomputed
  std::string dataset, scene;
  long long n_objects = 0, n_relations_kept = 0;
  double rel_rr = 0.0;
  bool rel_success = false, aff_success = false;
  int aff_success_implied = -1;  // optional column: 0/1, -1 when absent
  double aff_error_rad = 0.0;
  std::string missing;
  std::string source;
  std::size_t line = 0;
};

struct PosteriorSeries {  // one posterior.csv: one trial's per-tick goal belief
  std::string source;
  std::string label;               // the folder name of the file (infer --out DIR)
  std::vector<std::string> nodes;  // p_<node> columns, in file order
  std::vector<double> t_s;
  std::vector<std::string> phase;      // grasp | interaction
  std::vector<std::vector<double>> p;  // per tick, per node
  std::vector<std::string> argmax, true_goal;
  std::vector<int> correct;  // 1, 0, or -1 when empty (no true goal)
};

struct InferSummaryRow {
  std::string trace, graph, model, phase;
  long long ticks = 0, counted_ticks = 0;
  double accuracy = 0.0, first_correct_s = 0.0, convergence_s = 0.0;  // NaN when empty
  long long argmax_switches = 0;
  std::string source;
  std::size_t line = 0;
};

struct AlignRow {
  std::string actor, target, action;
  long long n_constraints = 0;
  double angle_rad = 0.0, residual_max = 0.0;
  bool degenerate = false;
  int aff_success = -1;  // -1 without ground truth (no --scene)
  double aff_error_rad = 0.0;
  std::string source;
  std::size_t line = 0;
};

struct ScoreInputFile {
  std::string path;
  ScoreFileKind kind;
  std::size_t rows = 0;
};

struct ScoreInputs {
  std::vector<ScoreInputFile> files;  // in the order read
  std::vector<TrialRow> trials;
  std::vector<RelationRow> relations;
  std::vector<PosteriorSeries> posteriors;
  std::vector<InferSummaryRow> infer_summaries;
  std::vector<AlignRow> aligns;
};

// The kind of a CSV from its header; InputError(source, "header", ...) when it is none.
ScoreFileKind classify_score_csv(const std::vector<std::string>& header, const std::string& source);

// Files and folders to read. A file given by name is read whatever its name; a folder is
// searched recursively (sorted, so the merge order is stable) for files named relations*.csv,
// trials*.csv, posterior*.csv, summary.csv and align*.csv; other files in folders are skipped.
// InputError when a path does not exist, or when nothing readable was found.
std::vector<std::filesystem::path> collect_score_files(
    const std::vector<std::filesystem::path>& paths);

// Reads and validates every file (see the header comment for the failure modes).
ScoreInputs read_score_inputs(const std::vector<std::filesystem::path>& files);

// Adds one CSV text (what read_score_inputs does per file, without the duplicate check).
void add_score_csv(ScoreInputs& inputs, const std::string& text, const std::string& source);
// InputError naming both files and lines when a trial or a scene occurs twice.
void check_score_duplicates(const ScoreInputs& inputs);

}  // namespace tasc
