#pragma once
// How well a goal predictor did over one trial, per phase, against the true goal the trace
// states on each tick (ticks without a true goal are not counted):
//   accuracy          share of counted ticks whose argmax is the true goal
//   first_correct_s   time from the phase's first counted tick to the first correct one
//   convergence_s     time from the phase's first counted tick to the tick after which the
//                     argmax stays correct to the end of the phase (NaN when it never settles)
//   switches          how often the argmax changed within the phase
// A phase entered several times (grasp, release, grasp again) is summarised over all its ticks;
// times are measured from its first entry.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tasc/core/formats.hpp"

namespace tasc {

struct PredictionTick {
  double t_s = 0.0;
  Phase phase = Phase::kGrasp;
  std::string argmax;     // "" when there was no candidate
  std::string true_goal;  // "" when unknown
};

struct PhaseSummary {
  std::size_t ticks = 0;  // counted ticks (true goal known)
  double accuracy = std::numeric_limits<double>::quiet_NaN();
  double first_correct_s = std::numeric_limits<double>::quiet_NaN();
  double convergence_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t switches = 0;
};

PhaseSummary summarise_phase(const std::vector<PredictionTick>& ticks, Phase phase);

}  // namespace tasc
