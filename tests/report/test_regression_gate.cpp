// The regression gate: direction and tolerance semantics, missing metrics, rule lookup, YAML and
// baseline parsing errors.
#include <gtest/gtest.h>

#include "tasc/core/error.hpp"
#include "tasc/report/regression_gate.hpp"

namespace tasc {
namespace {

const char* kRules = R"(
rules:
  - metric: "efficiency/*/success_rate"
    direction: higher
    abs: 0.05
  - metric: "efficiency/*/inputs_mean"
    direction: lower
    rel: 0.1
  - metric: "*"
    direction: both
    abs: 0.01
)";

GateVerdict verdict_of(const GateResult& r, const std::string& metric) {
  for (const auto& row : r.rows)
    if (row.metric == metric) return row.verdict;
  throw std::runtime_error("no row " + metric);
}

TEST(Gate, DirectionAndToleranceDecide) {
  const Tolerances tol = parse_tolerances_yaml(kRules, "rules.yaml");
  const std::map<std::string, double> base = {{"efficiency/a/k/tasc/success_rate", 0.90},
                                              {"efficiency/a/k/tasc/inputs_mean", 100.0},
                                              {"other", 1.0}};
  auto run = [&](double sr, double inputs, double other) {
    return evaluate_gate(base,
                         {{"efficiency/a/k/tasc/success_rate", sr},
                          {"efficiency/a/k/tasc/inputs_mean", inputs},
                          {"other", other}},
                         tol, "base.csv");
  };
  // Within tolerance in the bad direction, or better: pass.
  GateResult r = run(0.86, 109.0, 1.005);
  EXPECT_TRUE(r.passed());
  EXPECT_EQ(verdict_of(r, "efficiency/a/k/tasc/success_rate"), GateVerdict::kWorseWithin);
  EXPECT_EQ(verdict_of(r, "efficiency/a/k/tasc/inputs_mean"), GateVerdict::kWorseWithin);
  EXPECT_EQ(verdict_of(r, "other"), GateVerdict::kChangedWithin);
  r = run(1.0, 50.0, 1.0);
  EXPECT_TRUE(r.passed());
  EXPECT_EQ(verdict_of(r, "efficiency/a/k/tasc/success_rate"), GateVerdict::kBetter);
  EXPECT_EQ(verdict_of(r, "efficiency/a/k/tasc/inputs_mean"), GateVerdict::kBetter);
  EXPECT_EQ(verdict_of(r, "other"), GateVerdict::kUnchanged);
  // Beyond tolerance in the bad direction: fail, one metric at a time.
  r = run(0.84, 100.0, 1.0);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.regressed, 1u);
  EXPECT_EQ(verdict_of(r, "efficiency/a/k/tasc/success_rate"), GateVerdict::kRegressed);
  r = run(0.9, 111.0, 1.0);  // rel 10 % of 100 = 10
  EXPECT_EQ(verdict_of(r, "efficiency/a/k/tasc/inputs_mean"), GateVerdict::kRegressed);
  r = run(0.9, 100.0, 0.98);  // both: a move down beyond 0.01 fails too, as "changed"
  EXPECT_EQ(verdict_of(r, "other"), GateVerdict::kChanged);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.changed, 1u);
  EXPECT_EQ(r.regressed, 0u);
  // Exactly at the tolerance is within it.
  r = run(0.85, 110.0, 1.01);
  EXPECT_TRUE(r.passed()) << format_gate_table(r);
}

TEST(Gate, MissingMetricIsARegressionAndNewOnesDoNotFail) {
  const Tolerances tol = parse_tolerances_yaml(kRules, "rules.yaml");
  const GateResult r = evaluate_gate({{"other", 1.0}}, {{"brand/new", 3.0}}, tol, "base.csv");
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.missing, 1u);
  EXPECT_EQ(r.regressed, 0u);
  EXPECT_EQ(verdict_of(r, "other"), GateVerdict::kMissing);
  EXPECT_EQ(verdict_of(r, "brand/new"), GateVerdict::kNew);
  const std::string table = format_gate_table(r);
  EXPECT_NE(table.find("MISSING"), std::string::npos);
  EXPECT_NE(table.find("FAIL"), std::string::npos);
}

TEST(Gate, TableNamesMetricBaselineNewAndTolerance) {
  const Tolerances tol = parse_tolerances_yaml(kRules, "rules.yaml");
  const GateResult r = evaluate_gate({{"efficiency/a/k/tasc/inputs_mean", 100.0}},
                                     {{"efficiency/a/k/tasc/inputs_mean", 125.0}}, tol, "base.csv");
  const std::string table = format_gate_table(r);
  for (const char* s : {"efficiency/a/k/tasc/inputs_mean", "100", "125", "+25", "rel 10 %",
                        "lower is better", "REGRESSED"})
    EXPECT_NE(table.find(s), std::string::npos) << s << "\n" << table;
}

TEST(Gate, FirstMatchingRuleWinsAndUnmatchedMetricsAreErrors) {
  const Tolerances tol = parse_tolerances_yaml(
      "rules:\n  - {metric: 'a/*', direction: lower}\n  - {metric: 'a/b', direction: higher}\n",
      "r.yaml");
  EXPECT_EQ(tol.find("a/b")->direction, GateDirection::kLower);
  EXPECT_EQ(tol.find("zzz"), nullptr);
  EXPECT_THROW(evaluate_gate({{"zzz", 1.0}}, {{"zzz", 1.0}}, tol, "base.csv"), InputError);
}

TEST(Gate, BadYamlAndBaselineAreInputErrors) {
  auto field = [](const std::string& yaml) {
    try {
      parse_tolerances_yaml(yaml, "r.yaml");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("no error");
  };
  EXPECT_EQ(field("rules: [\n"), "line 2, column 1");  // unterminated flow sequence
  EXPECT_EQ(field("rules: []\n"), "rules");
  EXPECT_NE(field("rules:\n  - {metric: a, direction: up}\n").find("rules[0].direction"),
            std::string::npos);
  EXPECT_NE(field("rules:\n  - {metric: a, direction: lower, abs: -1}\n").find("rules[0].abs"),
            std::string::npos);
  EXPECT_NE(field("rules:\n  - {metric: a, direction: lower, tol: 1}\n").find("rules[0].tol"),
            std::string::npos);
  EXPECT_EQ(field("rules:\n  - {direction: lower}\n"), "rules[0]");
  EXPECT_NE(field("rule:\n  - {metric: a, direction: lower}\n").find("rule"), std::string::npos);

  EXPECT_EQ(parse_baseline_csv("metric,value\na,1.5\nb,2\n", "b.csv").at("a"), 1.5);
  try {
    parse_baseline_csv("metric,value\na,1\na,2\n", "b.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "line 3, column 'metric'");
  }
  EXPECT_THROW(parse_baseline_csv("metric,value\na,x\n", "b.csv"), InputError);
  EXPECT_THROW(parse_baseline_csv("name,value\na,1\n", "b.csv"), InputError);
  // Written baselines read back exactly (shortest round-trip numbers).
  const std::map<std::string, double> m = {{"x/y", 0.1 + 0.2}, {"z", 1e-300}};
  EXPECT_EQ(parse_baseline_csv(baseline_csv_text(m), "b.csv"), m);
}

// The committed configs/regression.yaml: TASC's metrics are directional, a baseline method's
// fail on a move beyond tolerance either way ("changed"), e.g. made 20 % worse or 20 % better.
TEST(Gate, BaselineMethodsFailOnAChangeEitherWayTascOnlyWhenWorse) {
  const Tolerances tol =
      read_tolerances(std::filesystem::path(TASC_SOURCE_DIR) / "configs/regression.yaml");
  for (const std::string method : {"teleop", "tasc-minus", "vosa", "maxent-ioc"}) {
    for (const std::string metric :
         {"inputs_mean", "completion_time_s_mean", "presses_all_mean", "rotation_inputs_mean"}) {
      const std::string key = "efficiency/hammer-peg/keyboard/" + method + "/" + metric;
      for (const double factor : {1.2, 0.8}) {
        const GateResult r = evaluate_gate({{key, 100.0}}, {{key, 100.0 * factor}}, tol, "ci.csv");
        EXPECT_FALSE(r.passed()) << key << " x " << factor;
        EXPECT_EQ(verdict_of(r, key), GateVerdict::kChanged) << key << " x " << factor;
        EXPECT_NE(format_gate_table(r).find("CHANGED"), std::string::npos);
      }
      // Within tolerance either way: passes.
      EXPECT_TRUE(evaluate_gate({{key, 100.0}}, {{key, 103.0}}, tol, "ci.csv").passed()) << key;
    }
    const std::string sr = "efficiency/hammer-peg/keyboard/" + method + "/success_rate";
    EXPECT_EQ(verdict_of(evaluate_gate({{sr, 0.8}}, {{sr, 0.96}}, tol, "ci.csv"), sr),
              GateVerdict::kChanged);
  }
  const std::string tasc = "efficiency/hammer-peg/keyboard/tasc/inputs_mean";
  EXPECT_EQ(verdict_of(evaluate_gate({{tasc, 100.0}}, {{tasc, 120.0}}, tol, "ci.csv"), tasc),
            GateVerdict::kRegressed);
  EXPECT_TRUE(evaluate_gate({{tasc, 100.0}}, {{tasc, 80.0}}, tol, "ci.csv").passed());
  const std::string graph = "robustness/10/aff_sr";
  EXPECT_TRUE(evaluate_gate({{graph, 0.8}}, {{graph, 1.0}}, tol, "ci.csv").passed());
  EXPECT_EQ(verdict_of(evaluate_gate({{graph, 0.8}}, {{graph, 0.6}}, tol, "ci.csv"), graph),
            GateVerdict::kRegressed);
}

}  // namespace
}  // namespace tasc
