#pragma once
// Goal inference (TASC paper Sec. III-C): a recursive Bayesian belief over candidate goals from
// the user's translational motion alone, with a maximum-entropy inverse-optimal-control (MaxEnt
// IOC) likelihood: actions that reduce a goal's cost-to-go are exponentially more likely.
//
// Per goal g with centre c_g and EEF position p (world, metres), d = |p - c_g|:
//   V(d)  cost-to-go, Huber-shaped: k/2 d^2 + c d for d <= delta, else s (L d - S)
//         (k = m / delta, L = m + c, S = m delta / 2; s = 1 makes V continuous and C^1)
//   C(d)  cost of one action: tau (k d + c) for d <= delta, else tau L      (= tau V'(d))
//   Q     = C(d) + V(|p + tau u - c_g|)  for the user's linear command u (m/s)
//   log-belief update on ticks with input:  l_g <- decay l_g + beta (V(d) - Q);  normalise;
//   cap the largest probability at `cap` (spreading the excess over the others).
// Two parameter sets: `ours` (s = 1, continuous) and `reference`, which reproduces the authors'
// predictor exactly (s = 0.6, so V jumps at delta; beta = 1, decay 0.95, cap 0.99) so that our
// numbers can be compared with theirs. See docs/inference.md.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace tasc {

struct GoalValueModel {
  double delta_m = 0.10;      // quadratic-to-linear switch distance
  double slope_m = 1.5;       // "m"
  double slope_c = 0.1;       // "c"
  double linear_scale = 1.0;  // the authors' code uses 0.6 (a discontinuity at delta)
  double tau_s = 0.05;        // how long the user's action is applied to predict the next position

  double k() const { return slope_m / delta_m; }
  double L() const { return slope_m + slope_c; }
  double S() const { return slope_m * delta_m / 2.0; }
  double value(double d_m) const;        // V(d)
  double action_cost(double d_m) const;  // C(d)
};

struct BeliefOptions {
  GoalValueModel value;
  double rationality = 1.0;  // beta: how strongly the likelihood follows the cost (1/temperature)
  double decay = 0.95;       // forgetting of the log-belief per update (1 = none)
  double cap = 0.99;         // largest probability allowed (applied with 2+ goals); >= 1 disables
  double input_threshold = 1e-4;   // update only on ticks with max |u| above this
  double prior_scale_per_m = 1.0;  // prior p_g ~ exp(-prior_scale * d_g)

  static BeliefOptions ours();       // continuous value function (defaults above)
  static BeliefOptions reference();  // the authors' predictor: linear_scale 0.6
};

class BeliefFilter {
 public:
  explicit BeliefFilter(BeliefOptions options = BeliefOptions::ours());

  // (Re)initialises over the given goal centres with the distance prior from the EEF position.
  // An empty goal list gives an empty belief (every update is a no-op).
  void reset(const std::vector<Eigen::Vector3d>& goal_centres_world,
             const Eigen::Vector3d& eef_world);

  // One control tick: the EEF position before the action and the user's action (the first three
  // entries are the linear command, m/s; the rest only count for the input check).
  // Returns false (belief unchanged) when the tick has no input.
  bool update(const Eigen::Vector3d& eef_world, const Eigen::VectorXd& user_action);

  const Eigen::VectorXd& log_belief() const { return log_belief_; }
  Eigen::VectorXd probabilities() const;
  int argmax() const;  // -1 when there are no goals; ties go to the lowest index
  std::size_t size() const { return goals_.size(); }
  const BeliefOptions& options() const { return options_; }

 private:
  void normalise();
  void apply_cap();
  BeliefOptions options_;
  std::vector<Eigen::Vector3d> goals_;
  Eigen::VectorXd log_belief_;
};

// log(sum(exp(x))) without overflow; -inf for an empty vector.
double log_sum_exp(const Eigen::VectorXd& x);

}  // namespace tasc
