#include "tasc/inference/belief.hpp"

#include <cmath>
#include <limits>

#include "tasc/core/error.hpp"

namespace tasc {

double GoalValueModel::value(double d) const {
  if (d <= delta_m) return 0.5 * k() * d * d + slope_c * d;
  return linear_scale * (L() * d - S());
}

double GoalValueModel::action_cost(double d) const {
  if (d > delta_m) return tau_s * L();
  return tau_s * (k() * d + slope_c);
}

BeliefOptions BeliefOptions::ours() { return BeliefOptions{}; }

BeliefOptions BeliefOptions::reference() {
  BeliefOptions o;
  o.value.linear_scale = 0.6;
  o.rationality = 1.0;
  o.decay = 0.95;
  o.cap = 0.99;
  o.input_threshold = 1e-4;
  o.prior_scale_per_m = 1.0;
  return o;
}

double log_sum_exp(const Eigen::VectorXd& x) {
  if (x.size() == 0) return -std::numeric_limits<double>::infinity();
  const double m = x.maxCoeff();
  if (!std::isfinite(m)) return m;
  return m + std::log((x.array() - m).exp().sum());
}

BeliefFilter::BeliefFilter(BeliefOptions options) : options_(options) {}

void BeliefFilter::reset(const std::vector<Eigen::Vector3d>& goals, const Eigen::Vector3d& eef) {
  goals_ = goals;
  log_belief_.resize(static_cast<Eigen::Index>(goals_.size()));
  for (std::size_t g = 0; g < goals_.size(); ++g) {
    log_belief_(static_cast<Eigen::Index>(g)) =
        -options_.prior_scale_per_m * (eef - goals_[g]).norm();
  }
  normalise();
}

bool BeliefFilter::update(const Eigen::Vector3d& eef, const Eigen::VectorXd& user_action) {
  if (goals_.empty() || user_action.size() < 3) return false;
  if (!(user_action.cwiseAbs().maxCoeff() > options_.input_threshold)) return false;
  const Eigen::Vector3d next = eef + options_.value.tau_s * user_action.head<3>();
  for (std::size_t g = 0; g < goals_.size(); ++g) {
    const double d = (eef - goals_[g]).norm();
    const double q =
        options_.value.action_cost(d) + options_.value.value((next - goals_[g]).norm());
    auto& l = log_belief_(static_cast<Eigen::Index>(g));
    l = options_.decay * l + options_.rationality * (options_.value.value(d) - q);
  }
  normalise();
  apply_cap();
  return true;
}

void BeliefFilter::normalise() {
  if (log_belief_.size() == 0) return;
  log_belief_.array() -= log_sum_exp(log_belief_);
}

void BeliefFilter::apply_cap() {
  const Eigen::Index n = log_belief_.size();
  if (n < 2 || options_.cap >= 1.0) return;
  Eigen::Index imax = 0;
  const double pmax = std::exp(log_belief_.maxCoeff(&imax));
  if (pmax <= options_.cap) return;
  // As the authors do: give every entry an equal share of the excess, then pin the maximum.
  const double per = (pmax - options_.cap) / static_cast<double>(n - 1);
  for (Eigen::Index i = 0; i < n; ++i) log_belief_(i) += std::log1p(per / std::exp(log_belief_(i)));
  log_belief_(imax) = std::log(options_.cap);
}

Eigen::VectorXd BeliefFilter::probabilities() const { return log_belief_.array().exp(); }

int BeliefFilter::argmax() const {
  if (log_belief_.size() == 0) return -1;
  Eigen::Index best = 0;
  for (Eigen::Index i = 1; i < log_belief_.size(); ++i)
    if (log_belief_(i) > log_belief_(best)) best = i;
  return static_cast<int>(best);
}

}  // namespace tasc
