#include "tasc/inference/prediction_summary.hpp"

namespace tasc {

PhaseSummary summarise_phase(const std::vector<PredictionTick>& ticks, Phase phase) {
  PhaseSummary s;
  std::size_t correct = 0;
  double t0 = 0.0;
  bool have_t0 = false;
  std::string previous;
  bool have_previous = false;
  double settled_since = std::numeric_limits<double>::quiet_NaN();
  for (const auto& t : ticks) {
    if (t.phase != phase) continue;
    if (have_previous && t.argmax != previous) ++s.switches;
    previous = t.argmax;
    have_previous = true;
    if (t.true_goal.empty()) continue;
    if (!have_t0) {
      t0 = t.t_s;
      have_t0 = true;
    }
    ++s.ticks;
    const bool ok = t.argmax == t.true_goal;
    if (ok) {
      ++correct;
      if (std::isnan(s.first_correct_s)) s.first_correct_s = t.t_s - t0;
      if (std::isnan(settled_since)) settled_since = t.t_s - t0;
    } else {
      settled_since = std::numeric_limits<double>::quiet_NaN();
    }
  }
  if (s.ticks > 0) s.accuracy = static_cast<double>(correct) / static_cast<double>(s.ticks);
  s.convergence_s = settled_since;
  return s;
}

}  // namespace tasc
