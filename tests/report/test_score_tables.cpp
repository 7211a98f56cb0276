// Tables of `tasc score` on hand-made rows: efficiency over successful trials, pairing by scene
// and seed, comparisons against closed-form t and exact Wilcoxon values, robustness rates.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <sstream>

#include "tasc/core/csv.hpp"
#include "tasc/report/score_tables.hpp"

namespace tasc {
namespace {

const double kPi = std::acos(-1.0);

TrialRow trial(const std::string& method, const std::string& scene, long long seed, bool success,
               double time_s, long long inputs) {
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
  in.trials = {
      trial("teleop", "hp-0", 1, true, 30.0, 100), trial("teleop", "hp-0", 2, true, 34.0, 120),
      trial("teleop", "hp-1", 1, true, 41.0, 150), trial("teleop", "hp-1", 2, true, 28.0, 90),
      trial("tasc", "hp-0", 1, true, 20.0, 70),    trial("tasc", "hp-0", 2, true, 25.0, 85),
      trial("tasc", "hp-1", 1, true, 27.0, 100),   trial("tasc", "hp-1", 2, false, 90.0, 400),
      trial("tasc", "hp-2", 99, true, 22.0, 60)};
  return in;
}

const ComparisonRow& find(const ScoreTables& t, const std::string& metric,
                          TrialSet set = TrialSet::kSuccessful) {
  for (const auto& c : t.comparisons)
    if (c.metric == metric && (c.trials == set || metric == "success")) return c;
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
  // Over all trials, the failed one (400 inputs, 90 s) counted to its end.
  EXPECT_EQ(tasc.all_trials.at("inputs").n, 5u);
  EXPECT_NEAR(tasc.all_trials.at("inputs").mean, (70.0 + 85.0 + 100.0 + 400.0 + 60.0) / 5.0, 1e-12);
  EXPECT_NEAR(tasc.all_trials.at("completion_time_s").mean,
              (20.0 + 25.0 + 27.0 + 90.0 + 22.0) / 5.0, 1e-12);
  EXPECT_NEAR(tasc.successful.at("inputs").mean, mean, 1e-12);
  EXPECT_EQ(tasc.all_trials.at("presses").n, 0u);  // no presses column in these rows
  EXPECT_EQ(tasc.goal_accuracy.n, 0u);
}

TEST(ScoreTables, PairedComparisonsAgainstClosedForms) {
  const ScoreTables t = compute_score_tables(study());
  // tasc vs teleop: success, and each cost metric these rows have (no presses / phase columns) over
  // all trials and over successful ones.
  ASSERT_EQ(t.comparisons.size(), 1u + 2u * 4u);
  // inputs: pairs where both succeeded: (70-100, 85-120, 100-150) = (-30, -35, -50), df = 2.
  const ComparisonRow& in = find(t, "inputs");
  EXPECT_EQ(in.n_pairs, 3u);
  const double mean = -115.0 / 3.0;
  const double sd = std::sqrt(
      ((-30 - mean) * (-30 - mean) + (-35 - mean) * (-35 - mean) + (-50 - mean) * (-50 - mean)) /
      2.0);
  const double tt = mean / (sd / std::sqrt(3.0));
  EXPECT_NEAR(in.t.mean_diff, mean, 1e-12);
  EXPECT_NEAR(in.t.sd_diff, sd, 1e-12);
  EXPECT_NEAR(in.t.t, tt, 1e-12);
  EXPECT_NEAR(in.t.p, 1.0 - std::fabs(tt) / std::sqrt(2.0 + tt * tt), 1e-12);  // Student t, df = 2
  const double q = 0.95 / std::sqrt(2.0 * 0.975 * 0.025);                      // t_{0.975, 2}
  EXPECT_NEAR(in.t.ci_low, mean - q * sd / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(in.t.ci_high, mean + q * sd / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(in.t.cohen_dz, mean / sd, 1e-12);
  EXPECT_NEAR(in.mean_method, 85.0, 1e-12);
  EXPECT_NEAR(in.mean_reference, (100.0 + 120.0 + 150.0) / 3.0, 1e-12);
  // All three differences negative: W+ = 0, exact two-sided p = 2 / 2^3.
  EXPECT_EQ(in.w.w_plus, 0.0);
  EXPECT_TRUE(in.w.exact);
  EXPECT_NEAR(in.w.p, 0.25, 1e-15);
  // inputs over all 4 pairs: the failed tasc trial counts its 400 inputs up to its timeout:
  // d = (-30, -35, -50, 310).
  const ComparisonRow& all = find(t, "inputs", TrialSet::kAll);
  EXPECT_EQ(all.n_pairs, 4u);
  EXPECT_NEAR(all.t.mean_diff, (-30.0 - 35.0 - 50.0 + 310.0) / 4.0, 1e-12);
  EXPECT_NEAR(all.mean_method, (70.0 + 85.0 + 100.0 + 400.0) / 4.0, 1e-12);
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
  o.reference_methods = {"vosa"};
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
  in.relations = {rel("a", 3, 1, true, true), rel("b", 3, 2, true, false),
                  rel("c", 3, 1, false, false), rel("d", 6, 4, true, true)};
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

namespace tasc {
namespace {

// Presses and the split at the grasp: the after-grasp values are the totals minus the before.
TEST(ScoreTables, PressesAndPhasesOverAllTrials) {
  ScoreInputs in = study();
  for (TrialRow& r : in.trials) {
    r.has_presses = r.has_phases = true;
    r.presses = static_cast<double>(r.inputs) / 5.0;
    r.rotation_presses = static_cast<double>(r.rotation_inputs) / 5.0;
    r.time_to_grasp_s =
        r.success ? 0.25 * r.completion_time_s : std::nan("");  // the failure never grasped
    r.inputs_to_grasp = r.success ? 10.0 : static_cast<double>(r.inputs);
    r.rotation_inputs_to_grasp = r.success ? 2.0 : static_cast<double>(r.rotation_inputs);
    r.presses_to_grasp = r.success ? 3.0 : r.presses;
    r.rotation_presses_to_grasp = 0.0;
  }
  const ScoreTables t = compute_score_tables(in);
  const EfficiencyRow& tasc = t.efficiency[0];
  ASSERT_EQ(tasc.method, "tasc");
  EXPECT_EQ(tasc.n_grasped, 4u);
  EXPECT_NEAR(tasc.all_trials.at("grasp_time_s").mean, (5.0 + 6.25 + 6.75 + 90.0 + 5.5) / 5.0,
              1e-12);
  EXPECT_NEAR(tasc.all_trials.at("interaction_time_s").mean,
              (15.0 + 18.75 + 20.25 + 0.0 + 16.5) / 5.0, 1e-12);
  EXPECT_NEAR(tasc.all_trials.at("interaction_inputs").mean,
              (60.0 + 75.0 + 90.0 + 0.0 + 50.0) / 5.0, 1e-12);
  EXPECT_NEAR(tasc.all_trials.at("presses").mean, (14.0 + 17.0 + 20.0 + 80.0 + 12.0) / 5.0, 1e-12);
  EXPECT_NEAR(tasc.successful.at("presses").mean, (14.0 + 17.0 + 20.0 + 12.0) / 4.0, 1e-12);
  const ComparisonRow* presses = nullptr;
  for (const auto& c : t.comparisons)
    if (c.metric == "interaction_presses" && c.trials == TrialSet::kAll) presses = &c;
  ASSERT_NE(presses, nullptr);
  // tasc - teleop on (hp-0 1, hp-0 2, hp-1 1, hp-1 2): (14-3)-(20-3), (17-3)-(24-3), (20-3)-(30-3),
  // (80-80)-(18-3).
  EXPECT_NEAR(presses->t.mean_diff, (-6.0 - 7.0 - 10.0 - 15.0) / 4.0, 1e-12);
  std::ostringstream md;
  md << tables_markdown(t);
  for (const char* section :
       {"Efficiency, all trials", "Efficiency, successful trials only", "Per phase"})
    EXPECT_NE(md.str().find(section), std::string::npos) << section;
}

// The paper has TASC ahead of every baseline; a run where TASC needs more inputs says so.
TEST(ScoreTables, DisagreementsWithThePaperAreListed) {
  ScoreOptions o;
  o.reference_methods = {"teleop"};
  ScoreInputs in = study();
  for (TrialRow& r : in.trials)
    if (r.method == "tasc") r.inputs += 1000;
  const std::vector<PaperDisagreement> d = paper_disagreements(compute_score_tables(in, o));
  bool inputs = false, success = false;
  for (const auto& x : d) {
    inputs = inputs || (x.metric == "inputs" && x.reference == "teleop" && x.mean_diff > 0);
    success = success || x.metric == "success";
  }
  EXPECT_TRUE(inputs);
  EXPECT_TRUE(success);  // 3 of 4 against 4 of 4
  // Unchanged rows: over all trials the failed tasc trial (90 s, 400 inputs) outweighs the three
  // faster ones, d = (-10, -9, -14, +62) s and (-30, -35, -50, +310) inputs, so time, inputs and
  // success disagree.
  std::set<std::string> metrics;
  for (const auto& x : paper_disagreements(compute_score_tables(study(), o)))
    metrics.insert(x.metric);
  EXPECT_EQ(metrics, (std::set<std::string>{"success", "completion_time_s", "inputs"}));
}

}  // namespace
}  // namespace tasc
