// Statistics of `tasc score` against independent computations: closed forms, Abramowitz & Stegun
// 26.7.3/26.7.4 for Student's t (a finite series, no incomplete beta), brute-force enumeration of
// the Wilcoxon sign assignments, and published table values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tasc/report/statistics.hpp"

namespace tasc {
namespace {

const double kPi = std::acos(-1.0);

// Two-sided p of Student's t with integer df, A&S 26.7.3 (odd df) / 26.7.4 (even df):
// A(t|v) = P(|T| <= t) as a finite trigonometric series in theta = atan(t / sqrt(v)).
double t_two_sided_p_series(double t, int v) {
  const double th = std::atan(std::fabs(t) / std::sqrt(static_cast<double>(v)));
  const double s = std::sin(th), c = std::cos(th);
  double a = 0.0;
  if (v % 2 == 1) {
    double sum = 0.0, term = c;  // cos, 2/3 cos^3, (2*4)/(3*5) cos^5, ... up to cos^(v-2)
    if (v > 1) {
      sum = term;
      for (int k = 3; k <= v - 2; k += 2) {
        term *= c * c * static_cast<double>(k - 1) / static_cast<double>(k);
        sum += term;
      }
    }
    a = 2.0 / kPi * (th + s * sum);
  } else {
    double sum = 1.0, term = 1.0;  // 1 + 1/2 cos^2 + (1*3)/(2*4) cos^4 + ... up to cos^(v-2)
    for (int k = 2; k <= v - 2; k += 2) {
      term *= c * c * static_cast<double>(k - 1) / static_cast<double>(k);
      sum += term;
    }
    a = s * sum;
  }
  return 1.0 - a;
}

TEST(Describe, MeanAndSampleStdOfOneToNMatchTheClosedForm) {
  for (int n : {2, 3, 10, 101}) {
    std::vector<double> x, shifted;
    for (int i = 1; i <= n; ++i) {
      x.push_back(i);
      shifted.push_back(1e9 + i);  // a large offset: a one-pass sum of squares would lose digits
    }
    const double nd = n;
    const SampleStats s = describe(x);
    EXPECT_EQ(s.n, static_cast<std::size_t>(n));
    EXPECT_NEAR(s.mean, (nd + 1.0) / 2.0, 1e-12);
    EXPECT_NEAR(s.sd, std::sqrt(nd * (nd + 1.0) / 12.0), 1e-12);
    const SampleStats t = describe(shifted);
    EXPECT_NEAR(t.sd, std::sqrt(nd * (nd + 1.0) / 12.0), 1e-9);
  }
}

TEST(Describe, UndefinedValuesAreNaN) {
  EXPECT_TRUE(std::isnan(describe({}).mean));
  const SampleStats one = describe({4.0});
  EXPECT_EQ(one.mean, 4.0);
  EXPECT_TRUE(std::isnan(one.sd));
}

TEST(StudentsT, TwoSidedPMatchesClosedFormsForDf1And2AndTheSeriesForOthers) {
  for (double t : {0.0, 0.3, 1.0, 2.0, 4.5, 12.7, 60.0}) {
    // df = 1 is the Cauchy distribution, df = 2 has an algebraic CDF.
    EXPECT_NEAR(students_t_two_sided_p(t, 1), 1.0 - 2.0 / kPi * std::atan(t), 1e-12) << t;
    EXPECT_NEAR(students_t_two_sided_p(-t, 2), 1.0 - t / std::sqrt(2.0 + t * t), 1e-12) << t;
    for (int v : {3, 4, 5, 9, 10, 29, 30}) {
      EXPECT_NEAR(students_t_two_sided_p(t, v), t_two_sided_p_series(t, v), 1e-12)
          << t << " df " << v;
    }
  }
}

TEST(StudentsT, PublishedTableValues) {
  // Critical values of the two-sided t-test (any textbook table, 3 decimals).
  EXPECT_NEAR(students_t_two_sided_p(2.262, 9), 0.05, 1e-4);
  EXPECT_NEAR(students_t_two_sided_p(2.228, 10), 0.05, 1e-4);
  EXPECT_NEAR(students_t_two_sided_p(3.250, 9), 0.01, 1e-4);
  EXPECT_NEAR(students_t_two_sided_p(1.833, 9), 0.10, 1e-4);
  EXPECT_NEAR(students_t_two_sided_p(12.706, 1), 0.05, 1e-5);
  EXPECT_NEAR(students_t_quantile(0.975, 9), 2.262, 5e-4);
  EXPECT_NEAR(students_t_quantile(0.975, 29), 2.045, 5e-4);
  // Quantiles in closed form: Cauchy tan(pi (p - 1/2)); df = 2: (2p - 1) / sqrt(2 p (1 - p)).
  EXPECT_NEAR(students_t_quantile(0.975, 1), std::tan(kPi * 0.475), 1e-9);
  EXPECT_NEAR(students_t_quantile(0.975, 2), 0.95 / std::sqrt(2.0 * 0.975 * 0.025), 1e-12);
}

TEST(PairedT, TwoPairsDf1) {
  // d = {1, 3}: mean 2, sd sqrt(2), t = 2 / (sqrt(2) / sqrt(2)) = 2.
  const PairedTTest r = paired_t_test({1.0, 3.0});
  EXPECT_EQ(r.n, 2u);
  EXPECT_NEAR(r.mean_diff, 2.0, 1e-15);
  EXPECT_NEAR(r.sd_diff, std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(r.t, 2.0, 1e-12);
  EXPECT_EQ(r.df, 1.0);
  EXPECT_NEAR(r.p, 1.0 - 2.0 / kPi * std::atan(2.0), 1e-12);
  const double half = std::tan(kPi * 0.475) * std::sqrt(2.0) / std::sqrt(2.0);
  EXPECT_NEAR(r.ci_low, 2.0 - half, 1e-9);
  EXPECT_NEAR(r.ci_high, 2.0 + half, 1e-9);
  EXPECT_NEAR(r.cohen_dz, 2.0 / std::sqrt(2.0), 1e-12);
}

TEST(PairedT, ThreePairsDf2) {
  // d = {1, 2, 6}: mean 3, sd sqrt(7), t = 3 sqrt(3) / sqrt(7).
  const PairedTTest r = paired_t_test({1.0, 2.0, 6.0});
  const double t = 3.0 * std::sqrt(3.0) / std::sqrt(7.0);
  EXPECT_NEAR(r.t, t, 1e-12);
  EXPECT_NEAR(r.p, 1.0 - t / std::sqrt(2.0 + t * t), 1e-12);
  const double half = 0.95 / std::sqrt(2.0 * 0.975 * 0.025) * std::sqrt(7.0) / std::sqrt(3.0);
  EXPECT_NEAR(r.ci_low, 3.0 - half, 1e-9);
  EXPECT_NEAR(r.ci_high, 3.0 + half, 1e-9);
  EXPECT_NEAR(r.cohen_dz, 3.0 / std::sqrt(7.0), 1e-12);
}

TEST(PairedT, TenPairsAgainstTheSeriesAndTheTable) {
  // d chosen so that t is near the 5 % critical value of df = 9.
  std::vector<double> d = {0.2, 1.5, -0.4, 2.1, 0.9, 1.1, -0.3, 0.7, 1.8, 0.1};
  double sum = 0.0, sum_sq = 0.0;
  for (double v : d) {
    sum += v;
    sum_sq += v * v;
  }
  // One-pass formulas here (a different route from the code's two passes).
  const double n = 10.0, mean = sum / n, sd = std::sqrt((sum_sq - n * mean * mean) / (n - 1.0));
  const double t = mean / (sd / std::sqrt(n));
  const PairedTTest r = paired_t_test(d);
  EXPECT_NEAR(r.mean_diff, mean, 1e-12);
  EXPECT_NEAR(r.sd_diff, sd, 1e-12);
  EXPECT_NEAR(r.t, t, 1e-12);
  EXPECT_NEAR(r.p, t_two_sided_p_series(t, 9), 1e-12);
}

TEST(PairedT, DegenerateCases) {
  const PairedTTest one = paired_t_test({3.0});
  EXPECT_TRUE(std::isnan(one.t));
  EXPECT_TRUE(std::isnan(one.ci_low));
  const PairedTTest flat = paired_t_test({2.0, 2.0, 2.0});
  EXPECT_EQ(flat.sd_diff, 0.0);
  EXPECT_TRUE(std::isnan(flat.t));
  EXPECT_TRUE(std::isnan(flat.p));
  EXPECT_NEAR(flat.ci_low, 2.0, 1e-15);  // zero spread: the interval collapses
}

// Brute force: every sign assignment of the given (non-zero) |d|, ranks by counting.
double wilcoxon_brute_force_p(const std::vector<double>& d) {
  std::vector<double> a;
  for (double v : d)
    if (v != 0.0) a.push_back(std::fabs(v));
  const std::size_t n = a.size();
  std::vector<double> rank(n);
  for (std::size_t i = 0; i < n; ++i) {
    double less = 0.0, equal = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      less += a[j] < a[i];
      equal += a[j] == a[i];
    }
    rank[i] = less + (equal + 1.0) / 2.0;
  }
  double observed = 0.0;
  std::size_t k = 0;
  for (double v : d) {
    if (v == 0.0) continue;
    if (v > 0.0) observed += rank[k];
    ++k;
  }
  double lower = 0.0, upper = 0.0;
  const std::size_t total = std::size_t{1} << n;
  for (std::size_t mask = 0; mask < total; ++mask) {
    double w = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      if (mask >> i & 1u) w += rank[i];
    lower += w <= observed + 1e-9;
    upper += w >= observed - 1e-9;
  }
  return std::min(1.0, 2.0 * std::min(lower, upper) / static_cast<double>(total));
}

TEST(Wilcoxon, ExactForTenMatchesThePublishedTable) {
  // Ranks 1..10 with + signs on ranks 1 and 7: W+ = 8, the two-sided 5 % critical value for
  // n = 10 in the tables (P(W <= 8) = 0.0244 one-sided; exactly 25 / 1024).
  std::vector<double> d;
  for (int i = 1; i <= 10; ++i) d.push_back((i == 1 || i == 7) ? 0.1 * i : -0.1 * i);
  const WilcoxonResult r = wilcoxon_signed_rank(d);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.n_nonzero, 10u);
  EXPECT_EQ(r.w_plus, 8.0);
  EXPECT_NEAR(r.p, 2.0 * 0.0244, 2e-4);
  EXPECT_NEAR(r.p, 50.0 / 1024.0, 1e-12);
  // W+ = 3: P(W <= 3) = 5 / 1024 (table: 0.0049).
  std::vector<double> e;
  for (int i = 1; i <= 10; ++i) e.push_back(i == 3 ? i : -i);
  EXPECT_NEAR(wilcoxon_signed_rank(e).p, 10.0 / 1024.0, 1e-12);
  // Mirror image: W+ = 55 - 8 gives the same two-sided p.
  for (double& v : d) v = -v;
  EXPECT_NEAR(wilcoxon_signed_rank(d).p, 50.0 / 1024.0, 1e-12);
}

TEST(Wilcoxon, ExactWithTiesAndZerosMatchesBruteForce) {
  const std::vector<std::vector<double>> cases = {
      {1.0, -2.0, 2.0, 3.0, -3.0, 3.0, 0.0, 5.0, 6.0, -1.0, 4.0},  // ties and a zero
      {0.5, 0.5, 0.5, 0.5, -0.5, 1.5, 2.0, 2.0},
      {-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.0, -8.0, -9.0, -10.0, -11.0, -12.0},
      {3.0, 0.0, 0.0, -1.0},
      {7.0}};
  for (const auto& d : cases) {
    const WilcoxonResult r = wilcoxon_signed_rank(d);
    EXPECT_TRUE(r.exact);
    EXPECT_NEAR(r.p, wilcoxon_brute_force_p(d), 1e-12);
  }
  EXPECT_TRUE(std::isnan(wilcoxon_signed_rank({0.0, 0.0}).p));
}

TEST(Wilcoxon, NormalApproximationWithTieAndContinuityCorrection) {
  // 60 differences with ties; z computed here from the textbook formulas and Phi via erfc.
  std::vector<double> d;
  for (int i = 0; i < 60; ++i) d.push_back(((i * 37) % 23 - 8) * 0.25);
  std::vector<double> nz;
  for (double v : d)
    if (v != 0.0) nz.push_back(v);
  const double n = static_cast<double>(nz.size());
  double w_plus = 0.0, ties = 0.0;
  for (double v : nz) {
    double less = 0.0, equal = 0.0;
    for (double u : nz) {
      less += std::fabs(u) < std::fabs(v);
      equal += std::fabs(u) == std::fabs(v);
    }
    if (v > 0.0) w_plus += less + (equal + 1.0) / 2.0;
    ties += (equal * equal * equal - equal) / equal;  // each member adds (t^3 - t) / t
  }
  const double mean = n * (n + 1.0) / 4.0;
  const double var = n * (n + 1.0) * (2.0 * n + 1.0) / 24.0 - ties / 48.0;
  const double dev = w_plus - mean;
  const double z = (dev > 0 ? 1.0 : -1.0) * std::max(std::fabs(dev) - 0.5, 0.0) / std::sqrt(var);
  const double p = std::erfc(std::fabs(z) / std::sqrt(2.0));
  const WilcoxonResult r = wilcoxon_signed_rank(d, 50);
  ASSERT_GT(r.n_nonzero, 50u);
  EXPECT_FALSE(r.exact);
  EXPECT_NEAR(r.w_plus, w_plus, 1e-12);
  EXPECT_NEAR(r.z, z, 1e-12);
  EXPECT_NEAR(r.p, p, 1e-12);
  // The same data with the exact method, for reference: the approximation is close.
  const WilcoxonResult exact = wilcoxon_signed_rank(d, 100);
  EXPECT_TRUE(exact.exact);
  EXPECT_NEAR(exact.p, r.p, 0.01);
}

}  // namespace
}  // namespace tasc

namespace tasc {
namespace {

// Wilson's interval is the set of p with (k/n - p)^2 <= z^2 p (1 - p) / n: its ends are the roots
// of that quadratic, checked here on the equation itself (z for 95 % typed from tables).
TEST(Statistics, WilsonIntervalEndsSolveItsDefiningQuadratic) {
  const double z = 1.959963984540054;
  for (const auto& [k, n] :
       std::vector<std::pair<std::size_t, std::size_t>>{{9, 10}, {43, 50}, {7, 50}, {25, 50}}) {
    const ProportionInterval ci = wilson_interval(k, n);
    const double ph = static_cast<double>(k) / static_cast<double>(n);
    for (const double p : {ci.low, ci.high})
      EXPECT_NEAR((ph - p) * (ph - p), z * z * p * (1.0 - p) / static_cast<double>(n), 1e-12)
          << k << "/" << n;
    EXPECT_LT(ci.low, ph);
    EXPECT_GT(ci.high, ph);
  }
  // 9 of 10: the textbook example, [0.596, 0.982].
  const ProportionInterval a = wilson_interval(9, 10);
  EXPECT_NEAR(a.low, 0.596, 5e-4);
  EXPECT_NEAR(a.high, 0.982, 5e-4);
  // All or none: one end at the boundary, the other z^2 / (n + z^2) inside it.
  const ProportionInterval all = wilson_interval(50, 50), none = wilson_interval(0, 50);
  EXPECT_DOUBLE_EQ(all.high, 1.0);
  EXPECT_NEAR(all.low, 50.0 / (50.0 + z * z), 1e-12);
  EXPECT_DOUBLE_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, z * z / (50.0 + z * z), 1e-12);
  EXPECT_TRUE(std::isnan(wilson_interval(0, 0).low));
}

}  // namespace
}  // namespace tasc
