#pragma once
// Descriptive statistics and paired two-sample tests for `tasc score`.
//
// Definitions (docs/report.md "Statistics"):
//   mean, sample standard deviation sd = sqrt(sum (x - mean)^2 / (n - 1)) (two-pass);
//   paired differences d_i = x_i - y_i (method minus reference);
//   t = mean(d) / (sd(d) / sqrt(n)), df = n - 1, two-sided p = 2 P(T_df > |t|);
//   95 % CI of the mean difference = mean(d) +- t_{0.975, n-1} sd(d) / sqrt(n);
//   Cohen's d_z = mean(d) / sd(d);
//   Wilcoxon signed-rank: zero differences dropped (Wilcoxon's convention), |d| ranked with
//   mid-ranks for ties, W+ = sum of ranks of positive d. Exact p (the permutation distribution of
//   W+ given the tie pattern, by dynamic programming over doubled ranks) when the number of
//   non-zero differences is <= kWilcoxonExactMaxN, else the normal approximation with the tie
//   correction of the variance and a continuity correction of 0.5.
//   Wilson score interval of a proportion k / n at confidence c: with z = Phi^-1((1 + c) / 2),
//   centre (k + z^2 / 2) / (n + z^2), half-width z sqrt(k (n - k) / n + z^2 / 4) / (n + z^2).
// Undefined values (n too small, zero spread) are NaN; they are written as empty cells.
#include <cstddef>
#include <string>
#include <vector>

namespace tasc {

struct SampleStats {
  std::size_t n = 0;
  double mean = 0.0;  // NaN when n == 0
  double sd = 0.0;    // sample standard deviation (n - 1); NaN when n < 2
};
SampleStats describe(const std::vector<double>& x);

// Two-sided p of Student's t with df degrees of freedom (df > 0). NaN for a NaN t.
double students_t_two_sided_p(double t, double df);
// The p-quantile of Student's t (0 < p < 1, df > 0).
double students_t_quantile(double p, double df);

struct PairedTTest {
  std::size_t n = 0;
  double mean_diff = 0.0, sd_diff = 0.0;
  double ci_low = 0.0, ci_high = 0.0;  // 95 % CI of the mean difference; NaN when n < 2
  double t = 0.0, df = 0.0, p = 0.0;   // NaN when n < 2 or sd_diff == 0
  double cohen_dz = 0.0;               // NaN when n < 2 or sd_diff == 0
};
// Paired t-test on differences d (method - reference).
PairedTTest paired_t_test(const std::vector<double>& d);

struct ProportionInterval {
  double low = 0.0, high = 0.0;  // NaN when n == 0
};
// Wilson score interval of k successes in n trials (k <= n), default 95 %.
ProportionInterval wilson_interval(std::size_t k, std::size_t n, double confidence = 0.95);

inline constexpr std::size_t kWilcoxonExactMaxN = 50;

struct WilcoxonResult {
  std::size_t n_nonzero = 0;  // differences left after dropping zeros
  double w_plus = 0.0;        // sum of the (mid-)ranks of positive differences
  double p = 0.0;             // two-sided; NaN when n_nonzero == 0
  bool exact = true;          // false: normal approximation
  double z = 0.0;             // normal approximation only (NaN when exact)
};
// Wilcoxon signed-rank test on differences d; `exact_max_n` selects exact vs normal.
WilcoxonResult wilcoxon_signed_rank(const std::vector<double>& d,
                                    std::size_t exact_max_n = kWilcoxonExactMaxN);

}  // namespace tasc
