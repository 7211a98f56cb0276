// tasc score end to end on hand-made CSVs: statistics in comparisons.csv against values computed
// here and table values, shard merging, the regression gate's exit codes and table, plots, and
// bad input (exit 3, nothing written).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "support/test_support.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/formats.hpp"

namespace tasc::test {
namespace {

namespace fs = std::filesystem;

const std::string kHeader = csv_header_line(kTrialsColumns) + "\n";

// Ten paired trials on marker-mug. Inputs: tasc = teleop + d with d = (+1, -2, ..., +7, ..., -10):
// no ties, W+ = 1 + 7 = 8, the two-sided 5 % critical value of the signed-rank tables for n = 10
// (exact p = 2 * 25 / 1024). Completion time: d = 0.754 +- 1 alternating, so that
// t = 0.754 / (sqrt(10/9) / sqrt(10)) = 2.262, the 5 % critical value of t with df = 9.
struct Study {
  std::vector<std::string> teleop, tasc;
  std::vector<double> d_inputs, d_time;
  Study() {
    for (int i = 1; i <= 10; ++i) {
      const int di = (i == 1 || i == 7) ? i : -i;
      const double dt = 0.754 + (i % 2 ? 1.0 : -1.0);
      const int base_inputs = 100 + 3 * i;
      const double base_time = 30.0 + 0.5 * i;
      d_inputs.push_back(di);
      d_time.push_back((base_time + dt) - base_time);
      std::ostringstream a, b;
      a.precision(17);
      b.precision(17);
      a << "marker-mug,teleop,mm-0" << i % 3 << "," << i << ",keyboard,1,," << base_time << ",2.5,"
        << base_inputs << ",40,0,\n";
      b << "marker-mug,tasc,mm-0" << i % 3 << "," << i << ",keyboard,1,," << base_time + dt
        << ",2.0," << base_inputs + di << ",20,0.6,0.8\n";
      teleop.push_back(a.str());
      tasc.push_back(b.str());
    }
  }
};

struct Files {
  TempDir dir;
  fs::path shard0, shard1, all, relations, posterior;
  Files() {
    const Study s;
    std::string a = kHeader, b = kHeader, all_rows = kHeader;
    for (std::size_t i = 0; i < 10; ++i) {
      (i < 5 ? a : b) += s.teleop[i] + s.tasc[i];
      all_rows += s.teleop[i] + s.tasc[i];
    }
    shard0 = dir / "study/shard0/trials.csv";
    shard1 = dir / "study/shard1/trials.csv";
    all = dir / "single/trials.csv";
    spit(shard0, a);
    spit(shard1, b);
    spit(all, all_rows);
    relations = dir / "graphs/relations.csv";
    spit(relations, csv_header_line(kRelationsColumns) + "\n" +
                        "scene,r,n03-00,3,1,0.8333333333333334,1,1,0,\nscene,r,n03-01,3,2,0."
                        "6666666666666667,1,0,0.3,\n"
                        "scene,r,n06-00,6,3,0.9,0,0,0,a-place-b\n");
    posterior = dir / "infer/trial-1/posterior.csv";
    std::string p = "t_s,phase,grasped,p_mug,p_marker,argmax,true_goal,correct\n";
    for (int i = 0; i < 40; ++i) {
      const double pm = i < 10 ? 0.4 : 0.8;
      std::ostringstream row;
      row.precision(17);
      row << 0.05 * i << ",grasp,," << pm << "," << 1.0 - pm << "," << (pm > 0.5 ? "mug" : "marker")
          << ",mug," << (pm > 0.5 ? 1 : 0) << "\n";
      p += row.str();
    }
    spit(posterior, p);
  }
};

const CsvRecord& row_of(const CsvTable& t, const std::string& method, const std::string& metric) {
  for (const auto& r : t.rows)
    if (r.fields[t.column("method")] == method && r.fields[t.column("metric")] == metric) return r;
  throw std::runtime_error("no row " + method + " " + metric);
}

bool looks_like_png(const fs::path& p) {
  const std::string b = slurp(p);
  return b.size() > 20 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 &&
         b.compare(b.size() - 8, 4, "IEND") == 0;
}

TEST(CliScore, ComparisonsMatchIndependentStatisticsAndTables) {
  Files f;
  const fs::path out = f.dir / "report";
  const RunResult r = run_tasc({"score", "--in", (f.dir / "study").string(), f.relations.string(),
                                "--out", out.string(), "--gnuplot", "none"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name :
       {"efficiency.csv", "robustness.csv", "comparisons.csv", "summary.md", "metrics.csv"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  const CsvTable c = read_csv_file(out / "comparisons.csv");
  const Study s;
  {
    const CsvRecord& in = row_of(c, "tasc", "inputs");
    EXPECT_EQ(in.fields[c.column("n_pairs")], "10");
    double sum = 0, sum_sq = 0;
    for (double d : s.d_inputs) {
      sum += d;
      sum_sq += d * d;
    }
    const double mean = sum / 10, sd = std::sqrt((sum_sq - 10 * mean * mean) / 9),
                 t = mean / (sd / std::sqrt(10.0));
    EXPECT_NEAR(c.number(in, c.column("mean_diff")), mean, 1e-9);
    EXPECT_NEAR(c.number(in, c.column("std_diff")), sd, 1e-9);
    EXPECT_NEAR(c.number(in, c.column("t")), t, 1e-9);
    EXPECT_NEAR(c.number(in, c.column("cohen_dz")), mean / sd, 1e-9);
    EXPECT_EQ(in.fields[c.column("wilcoxon_w_plus")], "8");
    EXPECT_EQ(in.fields[c.column("wilcoxon_method")], "exact");
    EXPECT_NEAR(c.number(in, c.column("p_wilcoxon")), 0.0488, 1e-4);  // table: 2 x 0.0244
    EXPECT_NEAR(c.number(in, c.column("p_wilcoxon")), 50.0 / 1024.0, 1e-12);
  }
  {
    const CsvRecord& tm = row_of(c, "tasc", "completion_time_s");
    double mean = 0;
    for (double d : s.d_time) mean += d / 10;
    EXPECT_NEAR(c.number(tm, c.column("mean_diff")), 0.754, 1e-9);
    EXPECT_NEAR(c.number(tm, c.column("t")), 2.262, 1e-9);
    EXPECT_NEAR(c.number(tm, c.column("p_t")), 0.05, 1e-4);  // t table, df = 9
    EXPECT_EQ(tm.fields[c.column("df")], "9");
    // 95 % CI: mean +- 2.262157 (t_{0.975,9}, table 2.262) * se, with se = mean / t.
    const double se = 0.754 / 2.262;
    EXPECT_NEAR(c.number(tm, c.column("ci95_low")), 0.754 - 2.2621571628 * se, 1e-6);
    EXPECT_NEAR(c.number(tm, c.column("ci95_high")), 0.754 + 2.2621571628 * se, 1e-6);
  }
  const CsvTable e = read_csv_file(out / "efficiency.csv");
  ASSERT_EQ(e.rows.size(), 2u);
  double teleop_inputs = 0;
  for (int i = 1; i <= 10; ++i) teleop_inputs += (100 + 3 * i) / 10.0;
  EXPECT_NEAR(e.number(e.rows[1], e.column("inputs_mean")), teleop_inputs, 1e-9);
  EXPECT_NEAR(e.number(e.rows[1], e.column("inputs_std")), 3.0 * std::sqrt(10.0 * 11.0 / 12.0),
              1e-9);
  const CsvTable rb = read_csv_file(out / "robustness.csv");
  ASSERT_EQ(rb.rows.size(), 2u);
  EXPECT_NEAR(rb.number(rb.rows[0], rb.column("aff_sr")), 0.5, 1e-15);
  EXPECT_NEAR(rb.number(rb.rows[0], rb.column("rel_rr_mean")), 0.75, 1e-12);
  const std::string md = slurp(out / "summary.md");
  for (const char* text :
       {"tasc score --in", "tool: tasc ", "reference methods: teleop",
        "| marker-mug | keyboard | tasc |", "## Paired comparisons", "## Graph robustness"})
    EXPECT_NE(md.find(text), std::string::npos) << text;
}

TEST(CliScore, ShardsMergeToTheSameTablesAsOneFile) {
  Files f;
  const RunResult a = run_tasc({"score", "--in", f.shard1.string(), f.shard0.string(), "--out",
                                (f.dir / "a").string(), "--gnuplot", "none"});
  const RunResult b = run_tasc(
      {"score", "--in", f.all.string(), "--out", (f.dir / "b").string(), "--gnuplot", "none"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  for (const char* name : {"efficiency.csv", "comparisons.csv", "metrics.csv"})
    EXPECT_EQ(slurp(f.dir / "a" / name), slurp(f.dir / "b" / name)) << name;
}

TEST(CliScore, GateExitCodesAndTable) {
  Files f;
  const fs::path tol = fs::path(TASC_SOURCE_DIR) / "configs/regression.yaml";
  const fs::path base = f.dir / "baseline.csv";
  const std::vector<std::string> in = {
      "score", "--in", (f.dir / "study").string(), f.relations.string(), "--gnuplot", "none"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = in;
    args.insert(args.end(), extra.begin(), extra.end());
    return run_tasc(args);
  };
  RunResult r = with({"--out", (f.dir / "r0").string(), "--write-baseline", base.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(base));
  EXPECT_EQ(slurp(base), slurp(f.dir / "r0/metrics.csv"));
  // Same results: pass, nothing moved.
  r = with({"--out", (f.dir / "r1").string(), "--baseline", base.string(), "--tolerances",
            tol.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("no metric moved"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PASS"), std::string::npos);

  // Edit the baseline: tasc's inputs_mean (lower is better, rel 8 %) was 10 % lower before, so
  // the new value is a regression; a 5 % difference is within tolerance; a better value passes.
  const CsvTable m = read_csv_file(base);
  const std::string key = "efficiency/marker-mug/keyboard/tasc/inputs_mean";
  double now = 0;
  for (const auto& row : m.rows)
    if (row.fields[0] == key) now = m.number(row, 1);
  ASSERT_GT(now, 0.0);
  auto baseline_with = [&](double v, const std::string& extra_line) {
    std::string text = "metric,value\n";
    for (const auto& row : m.rows) {
      std::ostringstream line;
      line.precision(17);
      line << row.fields[0] << "," << (row.fields[0] == key ? v : m.number(row, 1)) << "\n";
      text += line.str();
    }
    spit(f.dir / "edited.csv", text + extra_line);
    return (f.dir / "edited.csv").string();
  };
  r = with({"--out", (f.dir / "r2").string(), "--baseline", baseline_with(now / 1.10, ""),
            "--tolerances", tol.string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  for (const std::string& s :
       std::vector<std::string>{key, "REGRESSED", "rel 8 %", "lower is better", "FAIL"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  EXPECT_NE(r.err.find("regression gate failed"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(f.dir / "r2/gate.csv"));  // the report is still written
  r = with({"--out", (f.dir / "r3").string(), "--baseline", baseline_with(now / 1.05, ""),
            "--tolerances", tol.string()});
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("worse, within tolerance"), std::string::npos) << r.out;
  r = with({"--out", (f.dir / "r4").string(), "--baseline", baseline_with(now * 1.5, ""),
            "--tolerances", tol.string()});
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("better"), std::string::npos) << r.out;
  // A baseline metric the new results lack is a regression.
  r = with({"--out", (f.dir / "r5").string(), "--baseline",
            baseline_with(now, "efficiency/hammer-peg/keyboard/tasc/inputs_mean,50\n"),
            "--tolerances", tol.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("MISSING"), std::string::npos) << r.out;
  // --baseline without --tolerances is a usage error.
  r = with({"--out", (f.dir / "r6").string(), "--baseline", base.string()});
  EXPECT_EQ(r.exit_code, 2);
}

TEST(CliScore, CorruptOrMismatchedInputWritesNothing) {
  Files f;
  const fs::path out = f.dir / "report", base = f.dir / "new-baseline.csv";
  auto expect_exit3 = [&](const std::vector<std::string>& inputs, const std::string& needle) {
    std::vector<std::string> args = {"score", "--in"};
    args.insert(args.end(), inputs.begin(), inputs.end());
    args.insert(args.end(),
                {"--out", out.string(), "--write-baseline", base.string(), "--gnuplot", "none"});
    const RunResult r = run_tasc(args);
    EXPECT_EQ(r.exit_code, 3) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty());
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(base));
    std::size_t entries = 0;
    for (const auto& e : fs::directory_iterator(f.dir.path()))
      entries += e.path().filename().string().rfind(".report", 0) == 0;
    EXPECT_EQ(entries, 0u);  // no staging folder left behind
  };
  const fs::path bad = f.dir / "bad/trials.csv";
  spit(bad, kHeader + "marker-mug,tasc,mm-00,77,keyboard,1,,12.x,1,1,0,0,\n");
  expect_exit3({f.shard0.string(), bad.string()},
               bad.string() + ": line 2, column 'completion_time_s'");
  spit(bad, "task,method,scene,seed,user_model\nmm,tasc,s,1,keyboard\n");
  expect_exit3({bad.string()}, "missing column");
  spit(bad, "foo,bar\n1,2\n");
  expect_exit3({bad.string()}, "header");
  // The same trial in two shards names both files.
  expect_exit3({(f.dir / "study").string(), f.all.string()}, f.all.string());
  expect_exit3({(f.dir / "study").string(), f.all.string()}, "already in " + f.shard0.string());
  spit(f.dir / "tol.yaml", "rules:\n  - {metric: '*', direction: sideways}\n");
  std::vector<std::string> args = {
      "score",           "--in",         f.shard0.string(),
      "--out",           out.string(),   "--baseline",
      f.shard0.string(), "--tolerances", (f.dir / "tol.yaml").string()};
  const RunResult r = run_tasc(args);
  EXPECT_EQ(r.exit_code, 3) << r.err;  // the baseline is not metric,value
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliScore, PlotsArePngAndSvgWithTheirScripts) {
  Files f;
  const fs::path out = f.dir / "report";
  const std::vector<std::string> in = {"score", "--in", (f.dir / "study").string(),
                                       f.relations.string(), f.posterior.string()};
  auto args = in;
  args.insert(args.end(), {"--out", out.string(), "--gnuplot", "none"});
  RunResult r = run_tasc(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* stem : {"posterior_trial_1", "robustness", "bars_inputs_keyboard",
                           "bars_completion_time_s_keyboard"}) {
    EXPECT_TRUE(fs::exists(out / "plots" / (std::string(stem) + ".gp"))) << stem;
    EXPECT_TRUE(fs::exists(out / "plots" / (std::string(stem) + ".dat"))) << stem;
    EXPECT_FALSE(fs::exists(out / "plots" / (std::string(stem) + ".png"))) << stem;
  }
  // The stacked areas: per tick, c0 = 0, c1 = p_mug, c2 = p_mug + p_marker = 1 (this test's data).
  {
    std::istringstream dat(slurp(out / "plots/posterior_trial_1.dat"));
    int rows = 0;
    for (std::string line; std::getline(dat, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      double t, dt, c0, c1, c2;
      std::string correct;
      ls >> t >> dt >> c0 >> c1 >> c2 >> correct;
      const double p_mug = rows < 10 ? 0.4 : 0.8;
      EXPECT_NEAR(t, 0.05 * rows, 1e-12);
      EXPECT_EQ(c0, 0.0);
      EXPECT_NEAR(c1, p_mug, 1e-12);
      EXPECT_EQ(c2, 1.0);
      EXPECT_EQ(correct, rows < 10 ? "0" : "1");
      ++rows;
    }
    EXPECT_EQ(rows, 40);
  }
  // gnuplot that fails: a clear error, exit 1, no report.
  args = in;
  args.insert(args.end(), {"--out", (f.dir / "r-false").string(), "--gnuplot", "/bin/false"});
  r = run_tasc(args);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("gnuplot (/bin/false) failed on"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(f.dir / "r-false"));
  args = in;
  args.insert(args.end(), {"--out", (f.dir / "r-x").string(), "--gnuplot", "/no/such/gnuplot"});
  EXPECT_EQ(run_tasc(args).exit_code, 2);

  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot not installed";
  args = in;
  args.insert(args.end(), {"--out", (f.dir / "r-png").string(), "--gnuplot", "/usr/bin/gnuplot"});
  r = run_tasc(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* stem :
       {"posterior_trial_1", "robustness", "bars_inputs_keyboard", "bars_path_length_m_keyboard"}) {
    EXPECT_TRUE(looks_like_png(f.dir / "r-png/plots" / (std::string(stem) + ".png"))) << stem;
    EXPECT_NE(slurp(f.dir / "r-png/plots" / (std::string(stem) + ".svg")).find("<svg"),
              std::string::npos)
        << stem;
  }
  EXPECT_NE(slurp(f.dir / "r-png/summary.md").find("![robustness](plots/robustness.png)"),
            std::string::npos);
}

}  // namespace
}  // namespace tasc::test
