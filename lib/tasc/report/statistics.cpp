#include "tasc/report/statistics.hpp"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <numeric>

namespace tasc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

SampleStats describe(const std::vector<double>& x) {
  SampleStats s;
  s.n = x.size();
  if (x.empty()) {
    s.mean = s.sd = kNaN;
    return s;
  }
  // Two passes: the mean first, then squared deviations from it (no cancellation of large sums).
  double sum = 0.0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(s.n);
  if (s.n < 2) {
    s.sd = kNaN;
    return s;
  }
  double ss = 0.0;
  for (double v : x) ss += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  return s;
}

double students_t_two_sided_p(double t, double df) {
  if (std::isnan(t) || !(df > 0.0)) return kNaN;
  if (std::isinf(t)) return 0.0;
  const boost::math::students_t dist(df);
  // The complement keeps precision for large |t| (1 - cdf would round to 0 early).
  return std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(dist, std::fabs(t))));
}

double students_t_quantile(double p, double df) {
  const boost::math::students_t dist(df);
  return boost::math::quantile(dist, p);
}

PairedTTest paired_t_test(const std::vector<double>& d) {
  PairedTTest r;
  const SampleStats s = describe(d);
  r.n = s.n;
  r.mean_diff = s.mean;
  r.sd_diff = s.sd;
  r.ci_low = r.ci_high = r.t = r.df = r.p = r.cohen_dz = kNaN;
  if (s.n < 2) return r;
  r.df = static_cast<double>(s.n - 1);
  const double se = s.sd / std::sqrt(static_cast<double>(s.n));
  const double half = students_t_quantile(0.975, r.df) * se;
  r.ci_low = s.mean - half;
  r.ci_high = s.mean + half;
  if (s.sd > 0.0) {
    r.t = s.mean / se;
    r.p = students_t_two_sided_p(r.t, r.df);
    r.cohen_dz = s.mean / s.sd;
  }
  return r;
}

WilcoxonResult wilcoxon_signed_rank(const std::vector<double>& d, std::size_t exact_max_n) {
  WilcoxonResult r;
  std::vector<double> nz;
  for (double v : d)
    if (v != 0.0) nz.push_back(v);
  const std::size_t n = nz.size();
  r.n_nonzero = n;
  r.z = kNaN;
  if (n == 0) {
    r.p = kNaN;
    return r;
  }
  // Mid-ranks of |d|, kept doubled (2 * rank) so that they are integers even with ties.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::fabs(nz[a]) < std::fabs(nz[b]);
  });
  std::vector<long long> rank2(n);
  double tie_term = 0.0;  // sum over tie groups of (t^3 - t)
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && std::fabs(nz[order[j + 1]]) == std::fabs(nz[order[i]])) ++j;
    // positions i..j (0-based) share ranks i+1..j+1: doubled mid-rank = (i + 1) + (j + 1)
    const long long r2 = static_cast<long long>(i + j + 2);
    for (std::size_t k = i; k <= j; ++k) rank2[order[k]] = r2;
    const double t = static_cast<double>(j - i + 1);
    tie_term += t * t * t - t;
    i = j + 1;
  }
  long long w2_plus = 0, total2 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    total2 += rank2[k];
    if (nz[k] > 0.0) w2_plus += rank2[k];
  }
  r.w_plus = static_cast<double>(w2_plus) / 2.0;

  if (n <= exact_max_n) {
    r.exact = true;
    // Under H0 each rank carries a + sign with probability 1/2, independently:
    // prob[s] = P(sum of doubled positive ranks == s), built one rank at a time.
    std::vector<double> prob(static_cast<std::size_t>(total2) + 1, 0.0);
    prob[0] = 1.0;
    long long reach = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const long long a = rank2[k];
      for (long long s = reach; s >= 0; --s) {
        const double p = prob[static_cast<std::size_t>(s)];
        prob[static_cast<std::size_t>(s)] = 0.5 * p;
        prob[static_cast<std::size_t>(s + a)] += 0.5 * p;
      }
      reach += a;
    }
    double lower = 0.0, upper = 0.0;
    for (long long s = 0; s <= total2; ++s) {
      if (s <= w2_plus) lower += prob[static_cast<std::size_t>(s)];
      if (s >= w2_plus) upper += prob[static_cast<std::size_t>(s)];
    }
    r.p = std::min(1.0, 2.0 * std::min(lower, upper));
    return r;
  }
  r.exact = false;
  const double nd = static_cast<double>(n);
  const double mean = nd * (nd + 1.0) / 4.0;
  const double var = nd * (nd + 1.0) * (2.0 * nd + 1.0) / 24.0 - tie_term / 48.0;
  const double dev = r.w_plus - mean;
  const double corrected = std::max(std::fabs(dev) - 0.5, 0.0);
  r.z = (dev < 0.0 ? -corrected : corrected) / std::sqrt(var);
  const boost::math::normal unit;
  r.p = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(unit, std::fabs(r.z))));
  return r;
}

ProportionInterval wilson_interval(std::size_t k, std::size_t n, double confidence) {
  if (n == 0) return {std::nan(""), std::nan("")};
  const double z = boost::math::quantile(boost::math::normal(), 0.5 * (1.0 + confidence));
  const double nd = static_cast<double>(n), kd = static_cast<double>(std::min(k, n)), z2 = z * z;
  const double centre = (kd + z2 / 2.0) / (nd + z2);
  const double half = z * std::sqrt(kd * (nd - kd) / nd + z2 / 4.0) / (nd + z2);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace tasc
