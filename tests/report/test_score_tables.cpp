// Tables of `tasc score` on hand-made rows: efficiency over successful trials, pairing by scene
// and seed, comparisons against closed-form t and exact Wilcoxon values, robustness rates.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "tasc/core/csv.hpp"
#include "tasc/report/score_tables.hpp"

namespace tasc {
namespace {

const double kPi = std::acos(-1.0);

TrialRow trial(const std::string& method, const std::string& scene, long long seed, bool success, double time_s,
               long long inputs) {
  TrialRow r;
  r.task = "hammer-peg";
  r.method = method;
  r.scene = scene;
  r.seed = seed;
  r.user_model = "keyboard";
  r.success = success;
  r.failure = success ? "" : "timeout";
  r.completion_time_s = time_s;
  r.path_length_m = 0.01 * static_cast<double>(inputs);
  r.inputs = inputs;
  r.rotation_inputs = inputs / 4;
  r.assisted_fraction = method == "teleop" ? 0.0 : 0.5;
  r.goal_accuracy = std::nan("");
  return r;
}

ScoreInputs study() {
  ScoreInputs in;
  // teleop and tasc on the same 4 (scene, seed) pairs; tasc fails on hp-1 seed 2; one extra tasc
  // trial (seed 99) has no teleop partner.
  in.trials = {trial("teleop", "hp-0", 1, true, 30.0, 100), trial("teleop", "hp-0", 2, true, 34.0, 120),
               trial("teleop", "hp-1", 1, true, 41.0, 150), trial("teleop", "hp-1", 2, true, 28.0, 90),
               trial("tasc", "hp-0", 1, true, 20.0, 70),    trial("tasc", "hp-0", 2, true, 25.0, 85),
               trial("tasc", "hp-1", 1, true, 27.0, 100),   trial("tasc", "hp-1", 2, false, 90.0, 400),
               trial("tasc", "hp-2", 99, true, 22.0, 60)};
  return in;
}

const ComparisonRow& find(const ScoreTables& t, const std::string& metric) {
  for (const auto& c : t.comparisons)
    if (c.metric == metric) return c;
  throw std::runtime_error("no comparison row for " + metric);
}

TEST(ScoreTables, EfficiencyOverSuccessfulTrials) {
  const ScoreTables t = compute_score_tables(study());
  ASSERT_EQ(t.efficiency.size(), 2u);  // sorted: tasc before teleop
  const EfficiencyRow& tasc = t.efficiency[0];
  EXPECT_EQ(tasc.method, "tasc");
  EXPECT_EQ(tasc.n, 5u);
  EXPECT_EQ(tasc.n_success, 4u);
  EXPECT_NEAR(tasc.success_rate, 0.8, 1e-15);
  EXPECT_EQ(tasc.failures.at("timeout"), 1u);
  // inputs of the successful tasc trials: 70, 85, 100, 60 (one-pass formulas here).
  const double xs[] = {70, 85, 100, 60};
  double s = 0, ss = 0;
  for (double x : xs) {
    s += x;
    ss += x * x;
  }
  const double mean = s / 4, sd = std::sqrt((ss - 4 * mean * mean) / 3);
  EXPECT_NEAR(tasc.inputs.mean, mean, 1e-12);
  EXPECT_NEAR(tasc.inputs.sd, sd, 1e-12);
  EXPECT_NEAR(tasc.completion_time_s.mean, (20.0 + 25.0 + 27.0 + 22.0) / 4.0, 1e-12);
  EXPECT_NEAR(tasc.assisted_fraction.mean, 0.5, 1e-15);
  EXPECT_EQ(tasc.goal_accuracy.n, 0u);
}

TEST(ScoreTables, PairedComparisonsAgainstClosedForms) {
  const ScoreTables t = compute_score_tables(study());
  ASSERT_EQ(t.comparisons.size(), trial_metrics().size());  // tasc vs teleop, one row per metric
  // inputs: pairs where both succeeded: (70-100, 85-120, 100-150) = (-30, -35, -50), df = 2.
  const ComparisonRow& in = find(t, "inputs");
  EXPECT_EQ(in.n_pairs, 3u);
  const double mean = -115.0 / 3.0;
  const double sd = std::sqrt(((-30 - mean) * (-30 - mean) + (-35 - mean) * (-35 - mean) + (-50 - mean) * (-50 - mean)) / 2.0);
  const double tt = mean / (sd / std::sqrt(3.0));
  EXPECT_NEAR(in.t.mean_diff, mean, 1e-12);
  EXPECT_NEAR(in.t.sd_diff, sd, 1e-12);
  EXPECT_NEAR(in.t.t, tt, 1e-12);
  EXPECT_NEAR(in.t.p, 1.0 - std::fabs(tt) / std::sqrt(2.0 + tt * tt), 1e-12);  // Student t, df = 2
  const double q = 0.95 / std::sqrt(2.0 * 0.975 * 0.025);                         // t_{0.975, 2}
  EXPECT_NEAR(in.t.ci_low, mean - q * sd / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(in.t.ci_high, mean + q * sd / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(in.t.cohen_dz, mean / sd, 1e-12);
  EXPECT_NEAR(in.mean_method, 85.0, 1e-12);
  EXPECT_NEAR(in.mean_reference, (100.0 + 120.0 + 150.0) / 3.0, 1e-12);
  // All three differences negative: W+ = 0, exact two-sided p = 2 / 2^3.
  EXPECT_EQ(in.w.w_plus, 0.0);
  EXPECT_TRUE(in.w.exact);
  EXPECT_NEAR(in.w.p, 0.25, 1e-15);
  // success over all 4 pairs: d = (0, 0, 0, -1): mean -1/4, sd 1/2, t = -1, df = 3:
  // p = 2/3 - sqrt(3) / (2 pi) (A&S 26.7.3 at theta = pi/6).
  const ComparisonRow& su = find(t, "success");
  EXPECT_EQ(su.n_pairs, 4u);
  EXPECT_NEAR(su.t.t, -1.0, 1e-12);
  EXPECT_NEAR(su.t.p, 2.0 / 3.0 - std::sqrt(3.0) / (2.0 * kPi), 1e-12);
  EXPECT_EQ(su.w.n_nonzero, 1u);
  EXPECT_NEAR(su.w.p, 1.0, 1e-15);
  // The unpaired tasc trial is reported.
  ASSERT_FALSE(t.warnings.empty());
  EXPECT_NE(t.warnings[0].find("1 tasc trials"), std::string::npos) << t.warnings[0];
}

TEST(ScoreTables, NoReferenceMeansNoComparisonsAndAWarning) {
  ScoreOptions o;
  o.reference_method = "vosa";
  const ScoreTables t = compute_score_tables(study(), o);
  EXPECT_TRUE(t.comparisons.empty());
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_NE(t.warnings[0].find("no vosa trials"), std::string::npos);
}

TEST(ScoreTables, RobustnessPerObjectCountAndMetricKeys) {
  ScoreInputs in;
  auto rel = [](const std::string& scene, long long n, long long k, bool rel_ok, bool aff_ok) {
    RelationRow r;
    r.dataset = "d";
    r.scene = scene;
    r.n_objects = n;
    r.n_relations_kept = k;
    r.rel_rr = 1.0 - static_cast<double>(k) / static_cast<double>(n * (n - 1));
    r.rel_success = rel_ok;
    r.aff_success = aff_ok;
    return r;
  };
  in.relations = {rel("a", 3, 1, true, true), rel("b", 3, 2, true, false), rel("c", 3, 1, false, false),
                  rel("d", 6, 4, true, true)};
  const ScoreTables t = compute_score_tables(in);
  ASSERT_EQ(t.robustness.size(), 2u);
  EXPECT_EQ(t.robustness[0].n_objects, 3);
  EXPECT_EQ(t.robustness[0].n_scenes, 3u);
  EXPECT_NEAR(t.robustness[0].rel_sr, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(t.robustness[0].aff_sr, 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(t.robustness[0].rel_rr.mean, (5.0 / 6.0 + 4.0 / 6.0 + 5.0 / 6.0) / 3.0, 1e-15);
  EXPECT_NEAR(t.robustness[1].rel_rr.mean, 1.0 - 4.0 / 30.0, 1e-15);
  const auto m = score_metrics(t);
  EXPECT_NEAR(m.at("robustness/3/rel_sr"), 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(m.at("robustness/6/aff_sr"), 1.0, 1e-15);
  const auto m2 = score_metrics(compute_score_tables(study()));
  EXPECT_NEAR(m2.at("efficiency/hammer-peg/keyboard/tasc/inputs_mean"), 78.75, 1e-12);
  EXPECT_NEAR(m2.at("efficiency/hammer-peg/keyboard/teleop/success_rate"), 1.0, 1e-15);
}

TEST(ScoreTables, CsvWritersLeaveUndefinedCellsEmpty) {
  ScoreInputs in;
  in.trials = {trial("teleop", "s", 1, false, 60.0, 10)};  // no successful trial: no means
  const ScoreTables t = compute_score_tables(in);
  std::ostringstream out;
  write_efficiency_csv(out, t);
  const CsvTable csv = parse_csv(out.str(), "efficiency.csv");
  ASSERT_EQ(csv.rows.size(), 1u);
  EXPECT_EQ(csv.rows[0].fields[csv.column("inputs_mean")], "");
  EXPECT_EQ(csv.rows[0].fields[csv.column("success_rate")], "0");
  EXPECT_EQ(csv.rows[0].fields[csv.column("failures_timeout")], "1");
}

}  // namespace
}  // namespace tasc
