#pragma once
// summary.md of `tasc score`: provenance (command, tool version, effective config), the inputs
// merged, every table in Markdown, the gate's verdicts and the plots.
#include <string>
#include <utility>
#include <vector>

#include "tasc/report/regression_gate.hpp"
#include "tasc/report/score_inputs.hpp"
#include "tasc/report/score_tables.hpp"

namespace tasc {

struct ScoreProvenance {
  std::string command;                                      // the command line, re-quoted
  std::string tool;                                         // "tasc <version> (git <rev>)"
  std::vector<std::pair<std::string, std::string>> config;  // effective options, in order
};

// `gate` may be null (no --baseline). `plots` are stems under plots/ (PNG linked when rendered).
std::string summary_markdown(const ScoreProvenance& provenance, const ScoreInputs& inputs,
                             const ScoreTables& tables, const GateResult* gate,
                             const std::vector<std::string>& plots, bool plots_rendered);

}  // namespace tasc
