#include "tasc/report/score_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

#include "tasc/core/csv.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {

const std::vector<std::string>& trial_metrics() {
  static const std::vector<std::string> m = [] {
    std::vector<std::string> v = {"success"};
    v.insert(v.end(), cost_metrics().begin(), cost_metrics().end());
    return v;
  }();
  return m;
}

const char* to_string(TrialSet s) { return s == TrialSet::kAll ? "all" : "success"; }

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A trial's value of a metric; NaN when its trials.csv has no column for it.
double metric_value(const TrialRow& r, const std::string& metric) {
  if (metric == "success") return r.success ? 1.0 : 0.0;
  if (metric == "completion_time_s") return r.completion_time_s;
  if (metric == "path_length_m") return r.path_length_m;
  if (metric == "inputs") return static_cast<double>(r.inputs);
  if (metric == "rotation_inputs") return static_cast<double>(r.rotation_inputs);
  if (metric == "presses") return r.has_presses ? r.presses : kNaN;
  if (metric == "rotation_presses") return r.has_presses ? r.rotation_presses : kNaN;
  if (!r.has_phases) return kNaN;
  // Never grasped: the whole trial was before the grasp.
  const double grasp_time = std::isnan(r.time_to_grasp_s) ? r.completion_time_s : r.time_to_grasp_s;
  if (metric == "grasp_time_s") return grasp_time;
  if (metric == "interaction_time_s") return r.completion_time_s - grasp_time;
  if (metric == "grasp_inputs") return r.inputs_to_grasp;
  if (metric == "interaction_inputs") return static_cast<double>(r.inputs) - r.inputs_to_grasp;
  if (metric == "grasp_rotation_inputs") return r.rotation_inputs_to_grasp;
  if (metric == "interaction_rotation_inputs")
    return static_cast<double>(r.rotation_inputs) - r.rotation_inputs_to_grasp;
  if (!r.has_presses) return kNaN;
  if (metric == "grasp_presses") return r.presses_to_grasp;
  if (metric == "interaction_presses") return r.presses - r.presses_to_grasp;
  return kNaN;
}

// A trial counts for a metric over a trial set when it is in the set and the metric is defined.
bool counts_for(const TrialRow& r, const std::string& metric, TrialSet set) {
  return (set == TrialSet::kAll || metric == "success" || r.success) &&
         !std::isnan(metric_value(r, metric));
}

void num(CsvWriter& csv, double v) {
  if (std::isnan(v))
    csv.cell("");
  else
    csv.cell(v);
}

using GroupKey = std::tuple<std::string, std::string, std::string>;  // task, user_model, method

// ---- the stages of compute_score_tables, one per table ----

// Efficiency: group trials by (task, user_model, method); std::map keeps the output order fixed.
std::vector<EfficiencyRow> efficiency_rows(const std::vector<TrialRow>& trials) {
  std::vector<EfficiencyRow> out;
  std::map<GroupKey, std::vector<const TrialRow*>> groups;
  for (const auto& r : trials) groups[{r.task, r.user_model, r.method}].push_back(&r);
  for (auto& [key, rows] : groups) {
    // Sums in trial order (scene, seed), not file order: any shard split gives the same bits.
    std::sort(rows.begin(), rows.end(), [](const TrialRow* a, const TrialRow* b) {
      return std::tie(a->scene, a->seed) < std::tie(b->scene, b->seed);
    });
    EfficiencyRow e;
    std::tie(e.task, e.user_model, e.method) = key;
    e.n = rows.size();
    std::vector<double> time, path, inputs, rot, assisted, accuracy;
    for (const TrialRow* r : rows) {
      assisted.push_back(r->assisted_fraction);
      if (!std::isnan(r->goal_accuracy)) accuracy.push_back(r->goal_accuracy);
      if (!r->success) {
        ++e.failures[r->failure];
        continue;
      }
      ++e.n_success;
      time.push_back(r->completion_time_s);
      path.push_back(r->path_length_m);
      inputs.push_back(static_cast<double>(r->inputs));
      rot.push_back(static_cast<double>(r->rotation_inputs));
    }
    e.success_rate = static_cast<double>(e.n_success) / static_cast<double>(e.n);
    for (const TrialRow* r : rows)
      e.n_grasped += r->has_phases && !std::isnan(r->time_to_grasp_s) ? 1 : 0;
    for (const std::string& m : cost_metrics()) {
      std::vector<double> all, ok;
      for (const TrialRow* r : rows) {
        if (counts_for(*r, m, TrialSet::kAll)) all.push_back(metric_value(*r, m));
        if (counts_for(*r, m, TrialSet::kSuccessful)) ok.push_back(metric_value(*r, m));
      }
      e.all_trials[m] = describe(all);
      e.successful[m] = describe(ok);
    }
    e.completion_time_s = describe(time);
    e.path_length_m = describe(path);
    e.inputs = describe(inputs);
    e.rotation_inputs = describe(rot);
    e.assisted_fraction = describe(assisted);
    e.goal_accuracy = describe(accuracy);
    out.push_back(std::move(e));
  }

  return out;
}

// Comparisons: within (task, user_model), pair each method's trial with the reference's trial
// on the same (scene, seed).
// Appends a warning for each cell without the reference and each unpaired trial.
std::vector<ComparisonRow> comparison_rows(const std::vector<TrialRow>& all_trials,
                                           const ScoreOptions& options,
                                           std::vector<std::string>& warnings) {
  std::vector<ComparisonRow> out;
  using PairKey = std::pair<std::string, long long>;
  std::map<std::pair<std::string, std::string>,
           std::map<std::string, std::map<PairKey, const TrialRow*>>>
      by_cell;
  for (const auto& r : all_trials)
    by_cell[{r.task, r.user_model}][r.method][{r.scene, r.seed}] = &r;
  for (const std::string& reference : options.reference_methods) {
    for (const auto& [cell, methods] : by_cell) {
      const auto ref = methods.find(reference);
      if (ref == methods.end()) {
        warnings.push_back("no " + reference + " trials for task " + cell.first + " (" +
                           cell.second + "): no comparisons with it there");
        continue;
      }
      for (const auto& [method, trials] : methods) {
        if (method == reference) continue;
        std::size_t unpaired = 0;
        for (const auto& [pk, r] : trials) unpaired += ref->second.count(pk) == 0;
        if (unpaired > 0) {
          warnings.push_back(std::to_string(unpaired) + " " + method + " trials of task " +
                             cell.first + " (" + cell.second + ") have no " + reference +
                             " trial with the same scene and seed");
        }
        for (const auto& metric : trial_metrics()) {
          for (const TrialSet set : {TrialSet::kAll, TrialSet::kSuccessful}) {
            if (metric == "success" && set == TrialSet::kSuccessful) continue;
            ComparisonRow c;
            c.task = cell.first;
            c.user_model = cell.second;
            c.method = method;
            c.reference = reference;
            c.metric = metric;
            c.trials = set;
            std::vector<double> d, xs, ys;
            for (const auto& [pk, r] : trials) {
              const auto partner = ref->second.find(pk);
              if (partner == ref->second.end()) continue;
              if (!counts_for(*r, metric, set) || !counts_for(*partner->second, metric, set))
                continue;
              const double x = metric_value(*r, metric), y = metric_value(*partner->second, metric);
              xs.push_back(x);
              ys.push_back(y);
              d.push_back(x - y);
            }
            if (d.empty() && xs.empty() &&
                std::isnan(metric_value(*trials.begin()->second, metric)))
              continue;
            c.n_pairs = d.size();
            c.mean_method = describe(xs).mean;
            c.mean_reference = describe(ys).mean;
            c.t = paired_t_test(d);
            c.w = wilcoxon_signed_rank(d, options.wilcoxon_exact_max_n);
            out.push_back(std::move(c));
          }
        }
      }
    }
  }
  return out;
}

// Robustness per object count.
std::vector<RobustnessRow> robustness_rows(const std::vector<RelationRow>& relations) {
  std::vector<RobustnessRow> out;
  std::map<long long, std::vector<const RelationRow*>> by_n;
  for (const auto& r : relations) by_n[r.n_objects].push_back(&r);
  for (auto& [n, rows] : by_n) {
    std::sort(rows.begin(), rows.end(), [](const RelationRow* a, const RelationRow* b) {
      return std::tie(a->dataset, a->scene) < std::tie(b->dataset, b->scene);
    });
    RobustnessRow r;
    r.n_objects = n;
    r.n_scenes = rows.size();
    std::vector<double> rr;
    double rel = 0.0, aff = 0.0, implied = 0.0;
    bool have_implied = true;
    for (const RelationRow* s : rows) {
      rr.push_back(s->rel_rr);
      rel += s->rel_success;
      aff += s->aff_success;
      implied += s->aff_success_implied == 1 ? 1.0 : 0.0;
      have_implied = have_implied && s->aff_success_implied >= 0;
    }
    r.rel_sr = rel / static_cast<double>(rows.size());
    r.aff_sr = aff / static_cast<double>(rows.size());
    r.aff_sr_implied = have_implied ? implied / static_cast<double>(rows.size()) : kNaN;
    r.rel_rr = describe(rr);
    out.push_back(r);
  }

  return out;
}

// Goal inference per model and phase (infer's summary.csv rows, one per trial and phase).
std::vector<InferenceRow> inference_rows(const std::vector<InferSummaryRow>& summaries) {
  std::vector<InferenceRow> out;
  std::map<std::pair<std::string, std::string>, std::vector<const InferSummaryRow*>> by_model;
  for (const auto& r : summaries) by_model[{r.model, r.phase}].push_back(&r);
  for (auto& [key, rows] : by_model) {
    std::sort(rows.begin(), rows.end(), [](const InferSummaryRow* a, const InferSummaryRow* b) {
      return std::tie(a->graph, a->trace, a->source, a->line) <
             std::tie(b->graph, b->trace, b->source, b->line);
    });
    InferenceRow r;
    std::tie(r.model, r.phase) = key;
    r.n_trials = rows.size();
    std::vector<double> acc, first, conv;
    for (const InferSummaryRow* s : rows) {
      if (!std::isnan(s->accuracy)) acc.push_back(s->accuracy);
      if (!std::isnan(s->first_correct_s)) first.push_back(s->first_correct_s);
      if (!std::isnan(s->convergence_s)) conv.push_back(s->convergence_s);
    }
    r.accuracy = describe(acc);
    r.first_correct_s = describe(first);
    r.convergence_s = describe(conv);
    out.push_back(r);
  }

  return out;
}

// Alignment over all align.csv rows.
AlignSummary align_summary(const std::vector<AlignRow>& aligns) {
  AlignSummary out;
  std::vector<double> angle, residual;
  double aff = 0.0;
  for (const auto& a : aligns) {
    ++out.n_edges;
    out.n_degenerate += a.degenerate;
    angle.push_back(a.angle_rad);
    residual.push_back(a.residual_max);
    if (a.aff_success >= 0) {
      ++out.n_with_truth;
      aff += a.aff_success;
    }
  }
  out.aff_sr = out.n_with_truth ? aff / static_cast<double>(out.n_with_truth) : kNaN;
  out.angle_rad = describe(angle);
  out.residual_max = describe(residual);
  return out;
}

}  // namespace

ScoreTables compute_score_tables(const ScoreInputs& in, const ScoreOptions& options) {
  ScoreTables out;
  out.efficiency = efficiency_rows(in.trials);
  out.comparisons = comparison_rows(in.trials, options, out.warnings);
  for (const auto& r : in.trials)
    if (r.method == options.headline_method) out.headline_method = options.headline_method;
  out.robustness = robustness_rows(in.relations);
  out.inference = inference_rows(in.infer_summaries);
  out.align = align_summary(in.aligns);
  return out;
}

std::map<std::string, double> score_metrics(const ScoreTables& t) {
  std::map<std::string, double> m;
  auto put = [&](const std::string& key, double v) {
    if (!std::isnan(v)) m[key] = v;
  };
  for (const auto& e : t.efficiency) {
    const std::string p = "efficiency/" + e.task + "/" + e.user_model + "/" + e.method + "/";
    put(p + "success_rate", e.success_rate);
    put(p + "completion_time_s_mean", e.completion_time_s.mean);
    put(p + "path_length_m_mean", e.path_length_m.mean);
    put(p + "inputs_mean", e.inputs.mean);
    put(p + "rotation_inputs_mean", e.rotation_inputs.mean);
    for (const char* count : {"presses", "rotation_presses"}) {
      const auto it = e.successful.find(count);
      if (it != e.successful.end() && it->second.n > 0) put(p + count + "_mean", it->second.mean);
    }
    for (const auto& [count, stats] : e.all_trials)
      if (stats.n > 0) put(p + count + "_all_mean", stats.mean);
  }
  for (const auto& r : t.robustness) {
    const std::string p = "robustness/" + std::to_string(r.n_objects) + "/";
    put(p + "rel_sr", r.rel_sr);
    put(p + "rel_rr", r.rel_rr.mean);
    put(p + "aff_sr", r.aff_sr);
    put(p + "aff_sr_implied", r.aff_sr_implied);
  }
  for (const auto& r : t.inference)
    put("inference/" + r.model + "/" + r.phase + "/accuracy_mean", r.accuracy.mean);
  if (t.align.n_edges > 0) {
    put("align/aff_sr", t.align.aff_sr);
    put("align/residual_max_mean", t.align.residual_max.mean);
  }
  return m;
}

void write_efficiency_csv(std::ostream& out, const ScoreTables& t) {
  std::vector<std::string> header = {"task", "user_model", "method",
                                     "n",    "n_success",  "success_rate"};
  for (const char* m : {"completion_time_s", "path_length_m", "inputs", "rotation_inputs"}) {
    header.push_back(std::string(m) + "_mean");
    header.push_back(std::string(m) + "_std");
  }
  header.insert(header.end(), {"assisted_fraction_mean", "goal_accuracy_mean", "goal_accuracy_n"});
  for (const auto& [f, name] : kTrialFailureNames)
    if (f != TrialFailure::kNone) header.push_back(std::string("failures_") + name);
  header.push_back("n_grasped");
  for (const std::string& m : cost_metrics())
    for (const char* set : {"_all", "_success"}) {
      header.push_back(m + set + "_mean");
      header.push_back(m + set + "_std");
    }
  CsvWriter csv(out, header);
  for (const auto& e : t.efficiency) {
    csv.cell(e.task)
        .cell(e.user_model)
        .cell(e.method)
        .cell(e.n)
        .cell(e.n_success)
        .cell(e.success_rate);
    for (const SampleStats* s :
         {&e.completion_time_s, &e.path_length_m, &e.inputs, &e.rotation_inputs}) {
      num(csv, s->mean);
      num(csv, s->sd);
    }
    num(csv, e.assisted_fraction.mean);
    num(csv, e.goal_accuracy.mean);
    csv.cell(e.goal_accuracy.n);
    for (const auto& [f, name] : kTrialFailureNames) {
      if (f == TrialFailure::kNone) continue;
      const auto it = e.failures.find(name);
      csv.cell(it == e.failures.end() ? std::size_t{0} : it->second);
    }
    csv.cell(e.n_grasped);
    for (const std::string& m : cost_metrics())
      for (const auto* set : {&e.all_trials, &e.successful}) {
        const auto it = set->find(m);
        num(csv, it == set->end() ? kNaN : it->second.mean);
        num(csv, it == set->end() ? kNaN : it->second.sd);
      }
    csv.end_row();
  }
}

void write_robustness_csv(std::ostream& out, const ScoreTables& t) {
  CsvWriter csv(out, {"n_objects", "n_scenes", "rel_sr", "rel_rr_mean", "rel_rr_std", "aff_sr",
                      "aff_sr_implied"});
  for (const auto& r : t.robustness) {
    csv.cell(r.n_objects).cell(r.n_scenes).cell(r.rel_sr);
    num(csv, r.rel_rr.mean);
    num(csv, r.rel_rr.sd);
    csv.cell(r.aff_sr);
    num(csv, r.aff_sr_implied);
    csv.end_row();
  }
}

void write_comparisons_csv(std::ostream& out, const ScoreTables& t) {
  CsvWriter csv(out, {"task",
                      "user_model",
                      "method",
                      "reference",
                      "metric",
                      "trials",
                      "n_pairs",
                      "mean_method",
                      "mean_reference",
                      "mean_diff",
                      "std_diff",
                      "ci95_low",
                      "ci95_high",
                      "t",
                      "df",
                      "p_t",
                      "wilcoxon_n",
                      "wilcoxon_w_plus",
                      "p_wilcoxon",
                      "wilcoxon_method",
                      "cohen_dz"});
  for (const auto& c : t.comparisons) {
    csv.cell(c.task)
        .cell(c.user_model)
        .cell(c.method)
        .cell(c.reference)
        .cell(c.metric)
        .cell(to_string(c.trials));
    csv.cell(c.n_pairs);
    for (double v : {c.mean_method, c.mean_reference, c.t.mean_diff, c.t.sd_diff, c.t.ci_low,
                     c.t.ci_high, c.t.t, c.t.df, c.t.p})
      num(csv, v);
    csv.cell(c.w.n_nonzero);
    if (c.w.n_nonzero == 0)
      csv.cell("").cell("").cell("");
    else
      csv.cell(c.w.w_plus).cell(c.w.p).cell(c.w.exact ? "exact" : "normal");
    num(csv, c.t.cohen_dz);
    csv.end_row();
  }
}

void write_inference_csv(std::ostream& out, const ScoreTables& t) {
  CsvWriter csv(out, {"model", "phase", "n_trials", "accuracy_n", "accuracy_mean", "accuracy_std",
                      "first_correct_s_mean", "convergence_s_mean"});
  for (const auto& r : t.inference) {
    csv.cell(r.model).cell(r.phase).cell(r.n_trials).cell(r.accuracy.n);
    for (double v : {r.accuracy.mean, r.accuracy.sd, r.first_correct_s.mean, r.convergence_s.mean})
      num(csv, v);
    csv.end_row();
  }
}

namespace {

std::string fx(double v, int decimals) { return std::isnan(v) ? "–" : format_fixed(v, decimals); }
std::string mean_sd(const SampleStats& s, int decimals) {
  if (s.n == 0) return "–";
  return fx(s.mean, decimals) + (std::isnan(s.sd) ? "" : " ± " + fx(s.sd, decimals));
}
std::string pval(double p) {
  if (std::isnan(p)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, p < 1e-4 ? "%.1e" : "%.4f", p);
  return buf;
}

// One efficiency cell: mean ± std of a cost metric over a trial set ("–" when undefined).
std::string cost_cell(const std::map<std::string, SampleStats>& set, const std::string& metric,
                      int decimals) {
  const auto it = set.find(metric);
  return it == set.end() ? "–" : mean_sd(it->second, decimals);
}

int decimals_of(const std::string& metric) {
  if (metric.find("time_s") != std::string::npos) return 2;
  if (metric == "path_length_m") return 3;
  return 1;
}

std::string failures_text(const EfficiencyRow& e) {
  std::string failures;
  for (const auto& [name, count] : e.failures)
    failures += (failures.empty() ? "" : ", ") + name + " " + std::to_string(count);
  return failures.empty() ? "–" : failures;
}

void efficiency_markdown(std::ostringstream& md, const ScoreTables& t) {
  static const std::vector<std::string> totals = {
      "completion_time_s", "path_length_m",   "inputs",
      "presses",           "rotation_inputs", "rotation_presses"};
  md << "## Efficiency, all trials (per task, user model and method)\n\n"
     << "Mean ± sample std over **all** trials: a failed trial (failures column) is counted up to "
        "its end "
        "(a timeout's time is the timeout). Inputs count ticks with input, presses count key-down "
        "transitions (the paper's button presses).\n\n"
     << "| task | user | method | n | success | failures (counted) | time (s) | path (m) | inputs "
        "| presses | "
        "rotation inputs | rotation presses | assisted |\n"
     << "| --- | --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
        "|\n";
  for (const auto& e : t.efficiency) {
    md << "| " << e.task << " | " << e.user_model << " | " << e.method << " | " << e.n << " | "
       << fx(100.0 * e.success_rate, 1) << " % | " << failures_text(e) << " | ";
    for (const std::string& m : totals) md << cost_cell(e.all_trials, m, decimals_of(m)) << " | ";
    md << fx(e.assisted_fraction.mean, 2) << " |\n";
  }
  md << "\n## Efficiency, successful trials only\n\n"
     << "The same over successful trials only: methods with different success sets are averaged "
        "over "
        "different trials here.\n\n"
     << "| task | user | method | successes | time (s) | path (m) | inputs | presses | rotation "
        "inputs | "
        "rotation presses |\n| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
        "|\n";
  for (const auto& e : t.efficiency) {
    md << "| " << e.task << " | " << e.user_model << " | " << e.method << " | " << e.n_success;
    for (const std::string& m : totals) md << " | " << cost_cell(e.successful, m, decimals_of(m));
    md << " |\n";
  }
  md << "\n## Per phase, all trials: before / after the grasp\n\n"
     << "Before = up to and including the tick the world attached the task's actor (the whole "
        "trial when it "
        "never did: grasped column); after = the rest.\n\n"
     << "| task | user | method | grasped | time before (s) | time after (s) | inputs before | "
        "inputs after | "
        "rotation inputs before | rotation inputs after | presses before | presses after |\n"
     << "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& e : t.efficiency) {
    md << "| " << e.task << " | " << e.user_model << " | " << e.method << " | " << e.n_grasped
       << "/" << e.n;
    for (const char* m : {"grasp_time_s", "interaction_time_s", "grasp_inputs",
                          "interaction_inputs", "grasp_rotation_inputs",
                          "interaction_rotation_inputs", "grasp_presses", "interaction_presses"})
      md << " | " << cost_cell(e.all_trials, m, decimals_of(m));
    md << " |\n";
  }
  md << "\n";
}

void comparisons_markdown(std::ostringstream& md, const ScoreTables& t) {
  md << "## Paired comparisons (method − reference, paired by scene and seed)\n\n";
  if (!t.headline_method.empty())
    md << "Method " << t.headline_method
       << " against each reference; every method's comparisons are in "
       << "comparisons.csv. ";
  md << "All trials: every pair (failed trials counted up to their end); success only: the pairs "
        "in which "
        "both trials succeeded.\n\n"
     << "| task | user | method | reference | metric | pairs (all) | mean diff (all) | 95 % CI "
        "(all) | "
        "p Wilcoxon (all) | d_z (all) | pairs (success) | mean diff (success) | p Wilcoxon "
        "(success) |\n"
     << "| --- | --- | --- | --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: |\n";
  const auto wilcoxon = [](const ComparisonRow& c) {
    return pval(c.w.p) + (c.w.n_nonzero == 0 ? "" : (c.w.exact ? " (exact)" : " (normal)"));
  };
  for (std::size_t i = 0; i < t.comparisons.size(); ++i) {
    const ComparisonRow& c = t.comparisons[i];
    if (c.trials != TrialSet::kAll) continue;
    if (!t.headline_method.empty() && c.method != t.headline_method) continue;
    const ComparisonRow* ok = i + 1 < t.comparisons.size() &&
                                      t.comparisons[i + 1].trials == TrialSet::kSuccessful &&
                                      t.comparisons[i + 1].metric == c.metric
                                  ? &t.comparisons[i + 1]
                                  : nullptr;
    md << "| " << c.task << " | " << c.user_model << " | " << c.method << " | " << c.reference
       << " | " << c.metric << " | " << c.n_pairs << " | " << fx(c.t.mean_diff, 3) << " | "
       << (std::isnan(c.t.ci_low) ? std::string("–")
                                  : "[" + fx(c.t.ci_low, 3) + ", " + fx(c.t.ci_high, 3) + "]")
       << " | " << wilcoxon(c) << " | " << fx(c.t.cohen_dz, 2) << " | ";
    if (ok)
      md << ok->n_pairs << " | " << fx(ok->t.mean_diff, 3) << " | " << wilcoxon(*ok) << " |\n";
    else
      md << "– | – | – |\n";
  }
  md << "\n";
}

// The paper's Table II shape (real robot, joystick users): per task, each method's success rate
// with its Wilson 95 % interval and the execution time of its successful trials (mean ± std),
// then the paired tests against teleop. Only when the trials have joystick users.
void joystick_study_markdown(std::ostringstream& md, const ScoreTables& t) {
  const std::string joystick = to_string(UserModel::kJoystick),
                    teleop = to_string(MethodId::kTeleop);
  std::vector<std::string> methods, tasks;
  for (MethodId id : {MethodId::kTeleop, MethodId::kMaxentIoc, MethodId::kTasc})
    for (const auto& e : t.efficiency)
      if (e.user_model == joystick && e.method == to_string(id)) {
        methods.emplace_back(to_string(id));
        break;
      }
  for (const auto& e : t.efficiency)
    if (e.user_model == joystick && std::find(tasks.begin(), tasks.end(), e.task) == tasks.end())
      tasks.push_back(e.task);
  if (methods.empty()) return;
  md << "## Joystick study (the paper's real-robot table: success rate and execution time)\n\n"
     << "Success rate with its Wilson 95 % interval; time = execution time of the successful "
        "trials, "
        "mean ± sample std (s). Paired tests against teleop (pairs = same scene and seed) are "
        "below the "
        "table: success by the exact Wilcoxon signed-rank test of the 0/1 differences (for 0/1 "
        "differences this is McNemar's exact test), time over the pairs in which both "
        "succeeded.\n\n"
     << "| task |";
  for (const auto& m : methods) md << " " << m << " success [95 % CI] | " << m << " time (s) |";
  md << "\n| --- |";
  for (std::size_t i = 0; i < methods.size(); ++i) md << " ---: | ---: |";
  md << "\n";
  for (const auto& task : tasks) {
    md << "| " << task << " |";
    for (const auto& m : methods) {
      const EfficiencyRow* row = nullptr;
      for (const auto& e : t.efficiency)
        if (e.user_model == joystick && e.task == task && e.method == m) row = &e;
      if (row == nullptr) {
        md << " – | – |";
        continue;
      }
      const ProportionInterval ci = wilson_interval(row->n_success, row->n);
      md << " " << fx(row->success_rate, 2) << " [" << fx(ci.low, 2) << ", " << fx(ci.high, 2)
         << "] (n " << row->n << ") | " << mean_sd(row->completion_time_s, 1) << " |";
    }
    md << "\n";
  }
  md << "\n| task | method | metric | pairs | mean diff | p Wilcoxon |\n| --- | --- | --- | ---: | "
        "---: | ---: |\n";
  for (const ComparisonRow& c : t.comparisons) {
    if (c.user_model != joystick || c.reference != teleop) continue;
    const bool success = c.metric == "success" && c.trials == TrialSet::kAll;
    const bool time = c.metric == "completion_time_s" && c.trials == TrialSet::kSuccessful;
    if (!success && !time) continue;
    md << "| " << c.task << " | " << c.method << " | "
       << (success ? "success" : "time (both succeeded)") << " | " << c.n_pairs << " | "
       << fx(c.t.mean_diff, 3) << " | " << pval(c.w.p) << " |\n";
  }
  md << "\n";
}

}  // namespace

std::string tables_markdown(const ScoreTables& t) {
  std::ostringstream md;
  if (!t.efficiency.empty()) joystick_study_markdown(md, t);
  if (!t.efficiency.empty()) efficiency_markdown(md, t);
  if (!t.comparisons.empty()) comparisons_markdown(md, t);
  if (!t.robustness.empty()) {
    md << "## Graph robustness (per object count)\n\n"
       << "Aff-SR judges the constraints the graph states (an edge without constraints fails); "
          "Aff-SR "
          "(implied) also counts an edge without constraints whose rest pose happens to satisfy "
          "the truth.\n\n"
       << "| objects | scenes | Rel-SR | Rel-RR | Aff-SR | Aff-SR (implied) |\n| ---: | ---: | "
          "---: | ---: | ---: | ---: |\n";
    for (const auto& r : t.robustness) {
      md << "| " << r.n_objects << " | " << r.n_scenes << " | " << fx(r.rel_sr, 3) << " | "
         << mean_sd(r.rel_rr, 3) << " | " << fx(r.aff_sr, 3) << " | " << fx(r.aff_sr_implied, 3)
         << " |\n";
    }
    md << "\n";
  }
  if (!t.inference.empty()) {
    md << "## Goal inference (infer summary.csv)\n\n"
       << "| model | phase | trials | accuracy | first correct (s) | convergence (s) |\n"
       << "| --- | --- | ---: | ---: | ---: | ---: |\n";
    for (const auto& r : t.inference) {
      md << "| " << r.model << " | " << r.phase << " | " << r.n_trials << " | "
         << mean_sd(r.accuracy, 3) << " | " << mean_sd(r.first_correct_s, 2) << " | "
         << mean_sd(r.convergence_s, 2) << " |\n";
    }
    md << "\n";
  }
  if (t.align.n_edges > 0) {
    md << "## Alignment (align.csv)\n\n"
       << "| edges | with ground truth | Aff-SR | degenerate | angle (rad) | max residual |\n"
       << "| ---: | ---: | ---: | ---: | ---: | ---: |\n"
       << "| " << t.align.n_edges << " | " << t.align.n_with_truth << " | " << fx(t.align.aff_sr, 3)
       << " | " << t.align.n_degenerate << " | " << mean_sd(t.align.angle_rad, 3) << " | "
       << mean_sd(t.align.residual_max, 4) << " |\n\n";
  }
  if (!t.warnings.empty()) {
    md << "## Warnings\n\n";
    for (const auto& w : t.warnings) md << "- " << w << "\n";
    md << "\n";
  }
  return md.str();
}

std::vector<PaperDisagreement> paper_disagreements(const ScoreTables& t) {
  // The paper's simulation table: TASC lowest in time and inputs, highest success, against every
  // simulation baseline.
  static const std::vector<MethodId> references = {MethodId::kTeleop, MethodId::kTascMinus,
                                                   MethodId::kVosa};
  static const std::vector<std::pair<std::string, double>> metrics = {
      {"success", +1.0}, {"completion_time_s", -1.0}, {"inputs", -1.0}, {"presses", -1.0}};
  std::vector<PaperDisagreement> out;
  for (const ComparisonRow& c : t.comparisons) {
    if (method_from_string(c.method) != MethodId::kTasc || c.trials != TrialSet::kAll ||
        c.n_pairs == 0 || std::isnan(c.t.mean_diff))
      continue;
    const std::optional<MethodId> reference = method_from_string(c.reference);
    if (!reference ||
        std::find(references.begin(), references.end(), *reference) == references.end())
      continue;
    for (const auto& [metric, sign] : metrics) {
      if (c.metric != metric) continue;
      // A tie on success (both at the same rate) agrees with "at least as often".
      const bool agrees = metric == "success" ? c.t.mean_diff >= 0.0 : c.t.mean_diff < 0.0;
      if (!agrees)
        out.push_back({c.task, c.user_model, c.reference, metric, c.t.mean_diff,
                       sign > 0 ? "TASC higher" : "TASC lower"});
    }
  }
  return out;
}

std::string paper_disagreements_markdown(const ScoreTables& t) {
  const std::vector<PaperDisagreement> d = paper_disagreements(t);
  std::ostringstream md;
  md << "## Where this study disagrees with the paper\n\n"
     << "The TASC paper's simulation table has TASC succeed at least as often as, and need less "
        "time and fewer "
        "inputs than, Teleop, TASC-minus and VOSA on every task. Comparisons of this run (all "
        "trials, paired) whose "
        "direction differs:\n\n";
  if (d.empty()) {
    md << "None.\n\n";
    return md.str();
  }
  md << "| task | user | TASC vs | metric | mean diff (TASC − reference) | paper |\n| --- | --- | "
        "--- | --- | ---: | --- |\n";
  for (const PaperDisagreement& x : d)
    md << "| " << x.task << " | " << x.user_model << " | " << x.reference << " | " << x.metric
       << " | " << fx(x.mean_diff, 3) << " | " << x.paper << " |\n";
  md << "\nThe reasons, as far as they are known, are in docs/replay.md (\"Where the study differs "
        "from the "
        "paper\"): the simulated user is not the paper's participants, the kinematic world is not "
        "robosuite, and "
        "our baselines are variants, not the authors' code.\n\n";
  return md.str();
}

}  // namespace tasc
