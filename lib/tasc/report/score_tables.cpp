#include "tasc/report/score_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

#include "tasc/core/csv.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kFailureNames[] = {"deadlock", "timeout", "failed_grasp_limit", "dropped"};

double metric_value(const TrialRow& r, const std::string& metric) {
  if (metric == "success") return r.success ? 1.0 : 0.0;
  if (metric == "completion_time_s") return r.completion_time_s;
  if (metric == "path_length_m") return r.path_length_m;
  if (metric == "inputs") return static_cast<double>(r.inputs);
  if (metric == "rotation_inputs") return static_cast<double>(r.rotation_inputs);
  return kNaN;
}

// A trial counts for a metric when the metric is defined for it (see trial_metrics()).
bool counts_for(const TrialRow& r, const std::string& metric) { return metric == "success" || r.success; }

void num(CsvWriter& csv, double v) {
  if (std::isnan(v)) csv.cell("");
  else csv.cell(v);
}

using GroupKey = std::tuple<std::string, std::string, std::string>;  // task, user_model, method

}  // namespace

ScoreTables compute_score_tables(const ScoreInputs& in, const ScoreOptions& options) {
  ScoreTables out;

  // Efficiency: group trials by (task, user_model, method); std::map keeps the output order fixed.
  std::map<GroupKey, std::vector<const TrialRow*>> groups;
  for (const auto& r : in.trials) groups[{r.task, r.user_model, r.method}].push_back(&r);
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
    e.completion_time_s = describe(time);
    e.path_length_m = describe(path);
    e.inputs = describe(inputs);
    e.rotation_inputs = describe(rot);
    e.assisted_fraction = describe(assisted);
    e.goal_accuracy = describe(accuracy);
    out.efficiency.push_back(std::move(e));
  }

  // Comparisons: within (task, user_model), pair each method's trial with the reference's trial
  // on the same (scene, seed).
  using PairKey = std::pair<std::string, long long>;
  std::map<std::pair<std::string, std::string>, std::map<std::string, std::map<PairKey, const TrialRow*>>> by_cell;
  for (const auto& r : in.trials) by_cell[{r.task, r.user_model}][r.method][{r.scene, r.seed}] = &r;
  for (const auto& [cell, methods] : by_cell) {
    const auto ref = methods.find(options.reference_method);
    if (ref == methods.end()) {
      out.warnings.push_back("no " + options.reference_method + " trials for task " + cell.first + " (" + cell.second +
                             "): no comparisons there");
      continue;
    }
    for (const auto& [method, trials] : methods) {
      if (method == options.reference_method) continue;
      std::size_t unpaired = 0;
      for (const auto& [pk, r] : trials) unpaired += ref->second.count(pk) == 0;
      if (unpaired > 0) {
        out.warnings.push_back(std::to_string(unpaired) + " " + method + " trials of task " + cell.first + " (" +
                               cell.second + ") have no " + options.reference_method + " trial with the same scene and seed");
      }
      for (const auto& metric : trial_metrics()) {
        ComparisonRow c;
        c.task = cell.first;
        c.user_model = cell.second;
        c.method = method;
        c.reference = options.reference_method;
        c.metric = metric;
        std::vector<double> d, xs, ys;
        for (const auto& [pk, r] : trials) {
          const auto partner = ref->second.find(pk);
          if (partner == ref->second.end()) continue;
          if (!counts_for(*r, metric) || !counts_for(*partner->second, metric)) continue;
          const double x = metric_value(*r, metric), y = metric_value(*partner->second, metric);
          xs.push_back(x);
          ys.push_back(y);
          d.push_back(x - y);
        }
        c.n_pairs = d.size();
        c.mean_method = describe(xs).mean;
        c.mean_reference = describe(ys).mean;
        c.t = paired_t_test(d);
        c.w = wilcoxon_signed_rank(d, options.wilcoxon_exact_max_n);
        out.comparisons.push_back(std::move(c));
      }
    }
  }

  // Robustness per object count.
  std::map<long long, std::vector<const RelationRow*>> by_n;
  for (const auto& r : in.relations) by_n[r.n_objects].push_back(&r);
  for (auto& [n, rows] : by_n) {
    std::sort(rows.begin(), rows.end(), [](const RelationRow* a, const RelationRow* b) {
      return std::tie(a->dataset, a->scene) < std::tie(b->dataset, b->scene);
    });
    RobustnessRow r;
    r.n_objects = n;
    r.n_scenes = rows.size();
    std::vector<double> rr;
    double rel = 0.0, aff = 0.0;
    for (const RelationRow* s : rows) {
      rr.push_back(s->rel_rr);
      rel += s->rel_success;
      aff += s->aff_success;
    }
    r.rel_sr = rel / static_cast<double>(rows.size());
    r.aff_sr = aff / static_cast<double>(rows.size());
    r.rel_rr = describe(rr);
    out.robustness.push_back(r);
  }

  // Goal inference per model and phase (infer's summary.csv rows, one per trial and phase).
  std::map<std::pair<std::string, std::string>, std::vector<const InferSummaryRow*>> by_model;
  for (const auto& r : in.infer_summaries) by_model[{r.model, r.phase}].push_back(&r);
  for (auto& [key, rows] : by_model) {
    std::sort(rows.begin(), rows.end(), [](const InferSummaryRow* a, const InferSummaryRow* b) {
      return std::tie(a->graph, a->trace, a->source, a->line) < std::tie(b->graph, b->trace, b->source, b->line);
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
    out.inference.push_back(r);
  }

  // Alignment over all align.csv rows.
  std::vector<double> angle, residual;
  double aff = 0.0;
  for (const auto& a : in.aligns) {
    ++out.align.n_edges;
    out.align.n_degenerate += a.degenerate;
    angle.push_back(a.angle_rad);
    residual.push_back(a.residual_max);
    if (a.aff_success >= 0) {
      ++out.align.n_with_truth;
      aff += a.aff_success;
    }
  }
  out.align.aff_sr = out.align.n_with_truth ? aff / static_cast<double>(out.align.n_with_truth) : kNaN;
  out.align.angle_rad = describe(angle);
  out.align.residual_max = describe(residual);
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
  }
  for (const auto& r : t.robustness) {
    const std::string p = "robustness/" + std::to_string(r.n_objects) + "/";
    put(p + "rel_sr", r.rel_sr);
    put(p + "rel_rr", r.rel_rr.mean);
    put(p + "aff_sr", r.aff_sr);
  }
  for (const auto& r : t.inference) put("inference/" + r.model + "/" + r.phase + "/accuracy_mean", r.accuracy.mean);
  if (t.align.n_edges > 0) {
    put("align/aff_sr", t.align.aff_sr);
    put("align/residual_max_mean", t.align.residual_max.mean);
  }
  return m;
}

void write_efficiency_csv(std::ostream& out, const ScoreTables& t) {
  std::vector<std::string> header = {"task", "user_model", "method", "n", "n_success", "success_rate"};
  for (const char* m : {"completion_time_s", "path_length_m", "inputs", "rotation_inputs"}) {
    header.push_back(std::string(m) + "_mean");
    header.push_back(std::string(m) + "_std");
  }
  header.insert(header.end(), {"assisted_fraction_mean", "goal_accuracy_mean", "goal_accuracy_n"});
  for (const char* f : kFailureNames) header.push_back(std::string("failures_") + f);
  CsvWriter csv(out, header);
  for (const auto& e : t.efficiency) {
    csv.cell(e.task).cell(e.user_model).cell(e.method).cell(e.n).cell(e.n_success).cell(e.success_rate);
    for (const SampleStats* s : {&e.completion_time_s, &e.path_length_m, &e.inputs, &e.rotation_inputs}) {
      num(csv, s->mean);
      num(csv, s->sd);
    }
    num(csv, e.assisted_fraction.mean);
    num(csv, e.goal_accuracy.mean);
    csv.cell(e.goal_accuracy.n);
    for (const char* f : kFailureNames) {
      const auto it = e.failures.find(f);
      csv.cell(it == e.failures.end() ? std::size_t{0} : it->second);
    }
    csv.end_row();
  }
}

void write_robustness_csv(std::ostream& out, const ScoreTables& t) {
  CsvWriter csv(out, {"n_objects", "n_scenes", "rel_sr", "rel_rr_mean", "rel_rr_std", "aff_sr"});
  for (const auto& r : t.robustness) {
    csv.cell(r.n_objects).cell(r.n_scenes).cell(r.rel_sr);
    num(csv, r.rel_rr.mean);
    num(csv, r.rel_rr.sd);
    csv.cell(r.aff_sr).end_row();
  }
}

void write_comparisons_csv(std::ostream& out, const ScoreTables& t) {
  CsvWriter csv(out, {"task", "user_model", "method", "reference", "metric", "n_pairs", "mean_method", "mean_reference",
                      "mean_diff", "std_diff", "ci95_low", "ci95_high", "t", "df", "p_t", "wilcoxon_n",
                      "wilcoxon_w_plus", "p_wilcoxon", "wilcoxon_method", "cohen_dz"});
  for (const auto& c : t.comparisons) {
    csv.cell(c.task).cell(c.user_model).cell(c.method).cell(c.reference).cell(c.metric).cell(c.n_pairs);
    for (double v : {c.mean_method, c.mean_reference, c.t.mean_diff, c.t.sd_diff, c.t.ci_low, c.t.ci_high, c.t.t, c.t.df,
                     c.t.p})
      num(csv, v);
    csv.cell(c.w.n_nonzero);
    if (c.w.n_nonzero == 0) csv.cell("").cell("").cell("");
    else csv.cell(c.w.w_plus).cell(c.w.p).cell(c.w.exact ? "exact" : "normal");
    num(csv, c.t.cohen_dz);
    csv.end_row();
  }
}

void write_inference_csv(std::ostream& out, const ScoreTables& t) {
  CsvWriter csv(out, {"model", "phase", "n_trials", "accuracy_n", "accuracy_mean", "accuracy_std",
                      "first_correct_s_mean", "convergence_s_mean"});
  for (const auto& r : t.inference) {
    csv.cell(r.model).cell(r.phase).cell(r.n_trials).cell(r.accuracy.n);
    for (double v : {r.accuracy.mean, r.accuracy.sd, r.first_correct_s.mean, r.convergence_s.mean}) num(csv, v);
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

}  // namespace

std::string tables_markdown(const ScoreTables& t) {
  std::ostringstream md;
  if (!t.efficiency.empty()) {
    md << "## Efficiency (per task, user model and method)\n\n"
       << "Time, path and inputs: mean ± sample std over successful trials.\n\n"
       << "| task | user | method | n | success | time (s) | path (m) | inputs | rotation inputs | assisted | failures |\n"
       << "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
    for (const auto& e : t.efficiency) {
      md << "| " << e.task << " | " << e.user_model << " | " << e.method << " | " << e.n << " | "
         << fx(100.0 * e.success_rate, 1) << " % | " << mean_sd(e.completion_time_s, 2) << " | "
         << mean_sd(e.path_length_m, 3) << " | " << mean_sd(e.inputs, 1) << " | " << mean_sd(e.rotation_inputs, 1)
         << " | " << fx(e.assisted_fraction.mean, 2) << " | ";
      std::string failures;
      for (const auto& [name, count] : e.failures) failures += (failures.empty() ? "" : ", ") + name + " " + std::to_string(count);
      md << (failures.empty() ? "–" : failures) << " |\n";
    }
    md << "\n";
  }
  if (!t.comparisons.empty()) {
    md << "## Paired comparisons (method − reference, paired by scene and seed)\n\n"
       << "| task | user | method | reference | metric | pairs | mean diff | 95 % CI | t | p (t) | p (Wilcoxon) | d_z |\n"
       << "| --- | --- | --- | --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |\n";
    for (const auto& c : t.comparisons) {
      md << "| " << c.task << " | " << c.user_model << " | " << c.method << " | " << c.reference << " | " << c.metric
         << " | " << c.n_pairs << " | " << fx(c.t.mean_diff, 3) << " | "
         << (std::isnan(c.t.ci_low) ? std::string("–") : "[" + fx(c.t.ci_low, 3) + ", " + fx(c.t.ci_high, 3) + "]")
         << " | " << fx(c.t.t, 2) << " | " << pval(c.t.p) << " | " << pval(c.w.p)
         << (c.w.n_nonzero == 0 ? "" : (c.w.exact ? " (exact)" : " (normal)")) << " | " << fx(c.t.cohen_dz, 2)
         << " |\n";
    }
    md << "\n";
  }
  if (!t.robustness.empty()) {
    md << "## Graph robustness (per object count)\n\n"
       << "| objects | scenes | Rel-SR | Rel-RR | Aff-SR |\n| ---: | ---: | ---: | ---: | ---: |\n";
    for (const auto& r : t.robustness) {
      md << "| " << r.n_objects << " | " << r.n_scenes << " | " << fx(r.rel_sr, 3) << " | " << mean_sd(r.rel_rr, 3)
         << " | " << fx(r.aff_sr, 3) << " |\n";
    }
    md << "\n";
  }
  if (!t.inference.empty()) {
    md << "## Goal inference (infer summary.csv)\n\n"
       << "| model | phase | trials | accuracy | first correct (s) | convergence (s) |\n"
       << "| --- | --- | ---: | ---: | ---: | ---: |\n";
    for (const auto& r : t.inference) {
      md << "| " << r.model << " | " << r.phase << " | " << r.n_trials << " | " << mean_sd(r.accuracy, 3) << " | "
         << mean_sd(r.first_correct_s, 2) << " | " << mean_sd(r.convergence_s, 2) << " |\n";
    }
    md << "\n";
  }
  if (t.align.n_edges > 0) {
    md << "## Alignment (align.csv)\n\n"
       << "| edges | with ground truth | Aff-SR | degenerate | angle (rad) | max residual |\n"
       << "| ---: | ---: | ---: | ---: | ---: | ---: |\n"
       << "| " << t.align.n_edges << " | " << t.align.n_with_truth << " | " << fx(t.align.aff_sr, 3) << " | "
       << t.align.n_degenerate << " | " << mean_sd(t.align.angle_rad, 3) << " | " << mean_sd(t.align.residual_max, 4)
       << " |\n\n";
  }
  if (!t.warnings.empty()) {
    md << "## Warnings\n\n";
    for (const auto& w : t.warnings) md << "- " << w << "\n";
    md << "\n";
  }
  return md.str();
}

}  // namespace tasc
