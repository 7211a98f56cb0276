#include "tasc/report/score_summary.hpp"

#include <cmath>
#include <sstream>

#include "tasc/core/number_format.hpp"

namespace tasc {

std::string summary_markdown(const ScoreProvenance& p, const ScoreInputs& in, const ScoreTables& t,
                             const GateResult* gate, const std::vector<std::string>& plots,
                             bool rendered) {
  std::ostringstream md;
  md << "# tasc score report\n\n"
     << "- command: `" << p.command << "`\n"
     << "- tool: " << p.tool << "\n";
  for (const auto& [k, v] : p.config) md << "- " << k << ": " << v << "\n";
  md << "\n## Inputs\n\n| file | kind | rows |\n| --- | --- | ---: |\n";
  for (const auto& f : in.files)
    md << "| `" << f.path << "` | " << to_string(f.kind) << " | " << f.rows << " |\n";
  md << "\n" << tables_markdown(t);
  if (!t.comparisons.empty()) md << paper_disagreements_markdown(t);
  if (gate) {
    md << "## Regression gate: " << (gate->passed() ? "PASS" : "FAIL") << "\n\n"
       << gate->regressed << " regressed, " << gate->changed << " changed, " << gate->missing
       << " missing; moved metrics:\n\n"
       << "| metric | baseline | new | tolerance | direction | verdict |\n| --- | ---: | ---: | "
          "--- | --- | --- |\n";
    std::size_t listed = 0;
    for (const auto& r : gate->rows) {
      if (r.verdict == GateVerdict::kUnchanged) continue;
      ++listed;
      md << "| " << r.metric << " | " << (std::isnan(r.baseline) ? "–" : format_double(r.baseline))
         << " | " << (std::isnan(r.value) ? "–" : format_double(r.value)) << " | "
         << (r.tolerance.empty() ? "–" : r.tolerance) << " | " << to_string(r.direction) << " | "
         << to_string(r.verdict) << " |\n";
    }
    if (listed == 0) md << "| (none moved) | | | | | |\n";
    md << "\n";
  }
  if (!plots.empty()) {
    md << "## Plots\n\n";
    for (const auto& s : plots) {
      if (rendered)
        md << "![" << s << "](plots/" << s << ".png)\n\n";
      else
        md << "- `plots/" << s << ".gp` (gnuplot was not run: render with `gnuplot " << s
           << ".gp` in plots/)\n";
    }
  }
  return md.str();
}

}  // namespace tasc
