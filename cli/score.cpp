// `tasc score`: merges relations.csv, trials.csv (shards), posterior.csv, summary.csv and
// align.csv files into efficiency / robustness / comparison tables, summary.md and plots, and
// optionally gates the metrics against a committed baseline (exit 1 on a regression).
// Everything is read and validated before anything is written (docs/report.md).
#include <spdlog/spdlog.h>

#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/core/version.hpp"
#include "tasc/report/plots.hpp"
#include "tasc/report/profile_conclusions.hpp"
#include "tasc/report/regression_gate.hpp"
#include "tasc/report/score_inputs.hpp"
#include "tasc/report/score_summary.hpp"
#include "tasc/report/score_tables.hpp"

namespace fs = std::filesystem;

namespace tasc::cli {

namespace {

struct ScoreArgs {
  std::vector<std::string> in;
  std::string out;
  bool overwrite = false;
  std::vector<std::string> references = ScoreOptions{}.reference_methods;
  std::size_t wilcoxon_exact_max_n = ScoreOptions{}.wilcoxon_exact_max_n;
  std::string baseline, tolerances, write_baseline;
  std::string gnuplot = "auto";
  std::vector<std::string> profile_studies;  // NAME=trials.csv: the study under other user profiles
  std::vector<std::string> notes;            // --note: lines for summary.md's provenance
};

std::string quoted(const std::string& s) {
  if (!s.empty() && s.find_first_of(" \t'\"\\$`*?;&|<>()") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The effective command line (defaults included), for summary.md.
std::string command_line(const ScoreArgs& a) {
  std::ostringstream c;
  c << "tasc score --in";
  for (const auto& p : a.in) c << ' ' << quoted(p);
  c << " --out " << quoted(a.out);
  for (const auto& r : a.references) c << " --reference " << quoted(r);
  c << " --wilcoxon-exact-max-n " << a.wilcoxon_exact_max_n << " --gnuplot " << quoted(a.gnuplot);
  if (!a.baseline.empty())
    c << " --baseline " << quoted(a.baseline) << " --tolerances " << quoted(a.tolerances);
  if (!a.write_baseline.empty()) c << " --write-baseline " << quoted(a.write_baseline);
  if (a.overwrite) c << " --overwrite";
  return c.str();
}

// The summary's provenance: the command line, the tool and the settings the numbers depend on.
ScoreProvenance score_provenance(const ScoreArgs& a, const std::string& gnuplot) {
  ScoreProvenance prov;
  prov.command = command_line(a);
  prov.tool = std::string("tasc ") + version() + " (git " + git_revision() + ")";
  std::string refs;
  for (const auto& r : a.references) refs += (refs.empty() ? "" : ", ") + r;
  prov.config = {
      {"reference methods", refs},
      {"Wilcoxon",
       "exact up to " + std::to_string(a.wilcoxon_exact_max_n) +
           " non-zero differences, else normal approximation (tie + continuity correction)"},
      {"baseline", a.baseline.empty() ? "none" : a.baseline},
      {"tolerances", a.tolerances.empty() ? "none" : a.tolerances},
      {"gnuplot", gnuplot.empty() ? "not run" : gnuplot}};
  for (const std::string& n : a.notes) prov.config.emplace_back("note", n);
  return prov;
}

void run_score(const ScoreArgs& a) {
  if (a.baseline.empty() != a.tolerances.empty()) {
    throw UsageError(a.baseline.empty() ? "--tolerances" : "--baseline",
                     "--baseline and --tolerances go together");
  }
  if (a.references.empty()) throw UsageError("--reference", "must name a method");
  for (const auto& r : a.references)
    if (r.empty()) throw UsageError("--reference", "must name a method");
  const std::string gnuplot = find_gnuplot(a.gnuplot);

  // 1. Read and check everything (InputError, exit 3, before any output exists).
  std::vector<fs::path> paths(a.in.begin(), a.in.end());
  const ScoreInputs inputs = read_score_inputs(collect_score_files(paths));
  // The gate's files too, before anything is computed or logged (a bad file: one error line).
  std::optional<std::map<std::string, double>> baseline;
  std::optional<Tolerances> tolerances;
  if (!a.baseline.empty()) {
    baseline = read_baseline_csv(a.baseline);
    tolerances = read_tolerances(a.tolerances);
  }
  ScoreOptions options;
  options.reference_methods = a.references;
  options.wilcoxon_exact_max_n = a.wilcoxon_exact_max_n;
  const ScoreTables tables = compute_score_tables(inputs, options);
  for (const auto& w : tables.warnings) spdlog::warn("{}", w);
  const std::map<std::string, double> metrics = score_metrics(tables);
  std::unique_ptr<GateResult> gate;
  if (baseline)
    gate = std::make_unique<GateResult>(evaluate_gate(*baseline, metrics, *tolerances, a.baseline));

  std::vector<ProfileStudy> profile_studies;
  for (const std::string& p : a.profile_studies) profile_studies.push_back(parse_profile_study(p));
  // Against the first reference method (teleop in the main job); computed before any output so
  // that bad input leaves nothing behind.
  std::vector<ProfileConclusion> conclusions;
  if (!profile_studies.empty())
    conclusions = profile_conclusions(profile_studies, a.references.front());

  // 2. Write the report folder all at once.
  StagingFolder stage(a.out, a.overwrite);
  auto write_csv = [&](const char* name, void (*writer)(std::ostream&, const ScoreTables&)) {
    AtomicFileWriter w(stage.path() / name);
    writer(w.stream(), tables);
    w.commit();
  };
  write_csv("efficiency.csv", &write_efficiency_csv);
  write_csv("robustness.csv", &write_robustness_csv);
  write_csv("comparisons.csv", &write_comparisons_csv);
  write_csv("inference.csv", &write_inference_csv);
  write_file_atomically(stage.path() / "metrics.csv", baseline_csv_text(metrics));
  if (gate) {
    AtomicFileWriter w(stage.path() / "gate.csv");
    write_gate_csv(w.stream(), *gate);
    w.commit();
  }
  const fs::path plots = stage.path() / "plots";
  const std::vector<std::string> stems = write_plot_sources(plots, tables, inputs);
  if (!gnuplot.empty())
    render_plots(plots, stems, gnuplot);
  else if (!stems.empty())
    spdlog::warn("gnuplot not found (or --gnuplot none): wrote the plots' .dat and .gp files only");

  std::string summary = summary_markdown(score_provenance(a, gnuplot), inputs, tables, gate.get(),
                                         stems, !gnuplot.empty());
  if (!profile_studies.empty()) {  // which conclusions survive the user model (issue 14)
    summary += "\n" + profile_conclusions_markdown(profile_studies, conclusions);
    write_file_atomically(stage.path() / "profiles.csv",
                          profile_conclusions_csv(profile_studies, conclusions));
  }
  write_file_atomically(stage.path() / "summary.md", summary);
  stage.commit();
  spdlog::info("{} input files, {} trials, {} scenes -> {}", inputs.files.size(),
               inputs.trials.size(), inputs.relations.size(),
               (fs::path(a.out) / "summary.md").string());

  if (!a.write_baseline.empty()) {
    write_file_atomically(a.write_baseline, baseline_csv_text(metrics));
    spdlog::info("wrote baseline {} ({} metrics)", a.write_baseline, metrics.size());
  }
  if (gate) {
    print_data(format_gate_table(*gate));
    if (!gate->passed()) {
      throw Error("regression gate failed against " + a.baseline + ": " +
                  std::to_string(gate->regressed) + " regressed, " + std::to_string(gate->changed) +
                  " changed, " + std::to_string(gate->missing) + " missing (table on stdout)");
    }
  }
}

}  // namespace

void add_score_command(CLI::App& sub) {
  auto a = std::make_shared<ScoreArgs>();
  sub.add_option("--in", a->in,
                 "relations.csv, trials.csv (shards), posterior.csv, summary.csv, align.csv files "
                 "or folders")
      ->required()
      ->expected(1, -1);
  sub.add_option(
         "--out", a->out,
         "output folder: efficiency.csv, robustness.csv, comparisons.csv, summary.md, plots/")
      ->required();
  sub.add_flag("--overwrite", a->overwrite, "replace an existing output folder");
  sub.add_option("--reference", a->references,
                 "comparisons: every method against this one (any method; repeat or comma-separate "
                 "for several)")
      ->delimiter(',')
      ->capture_default_str();
  sub.add_option(
         "--wilcoxon-exact-max-n", a->wilcoxon_exact_max_n,
         "exact Wilcoxon p up to this many non-zero differences, normal approximation above")
      ->capture_default_str()
      ->check(CLI::Range(0, 200));
  sub.add_option("--profile-study", a->profile_studies,
                 "NAME=trials.csv (repeatable): the same study under other user profiles; "
                 "summary.md then shows which "
                 "conclusions hold under every profile (profiles.csv)");
  sub.add_option(
      "--note", a->notes,
      "a line for summary.md's provenance (repeatable), e.g. which user profile a study used");
  sub.add_option("--baseline", a->baseline,
                 "regression gate: committed baseline CSV (metric,value)");
  sub.add_option("--tolerances", a->tolerances,
                 "regression gate: per-metric tolerances (configs/regression.yaml)");
  sub.add_option("--write-baseline", a->write_baseline,
                 "also write this run's metrics as a baseline CSV here");
  sub.add_option("--gnuplot", a->gnuplot,
                 "auto (search PATH), none (only .dat/.gp), or the gnuplot executable")
      ->capture_default_str();
  sub.callback([a] { run_score(*a); });
}

}  // namespace tasc::cli
