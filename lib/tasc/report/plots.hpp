#pragma once
// Plots of `tasc score` (docs/report.md "Plots"), drawn by gnuplot (Debian gnuplot-nox):
//   posterior_<trial>: goal probability over time as stacked areas (one band per node, summing
//     to 1), with the ticks where the predicted goal was the true one marked by a dark band on top
//     and a white hatched overlay (the paper's Fig. 5);
//   robustness: Rel-SR, Aff-SR and Rel-RR (mean +- std) per object count (Fig. 7);
//   bars_<metric>_<user_model>: per task, one bar per method, mean +- std (Tables I, II).
// The .dat and .gp files are always written; gnuplot draws <stem>.png (pngcairo) and
// <stem>.svg from the .gp file when it is available. Scripts use relative file names, so a
// plots folder can be moved and re-rendered with `gnuplot <stem>.gp` inside it.
#include <filesystem>
#include <string>
#include <vector>

#include "tasc/report/score_inputs.hpp"
#include "tasc/report/score_tables.hpp"

namespace tasc {

// Writes every plot's .dat and .gp into `folder` (created if needed) through AtomicFileWriter and
// returns the stems, in a fixed order.
std::vector<std::string> write_plot_sources(const std::filesystem::path& folder,
                                            const ScoreTables& tables, const ScoreInputs& inputs);

// The gnuplot to run: `option` "auto" searches $PATH (empty result when absent), "none" gives
// empty, anything else is a path that must be an executable file (UsageError("--gnuplot")).
std::string find_gnuplot(const std::string& option);

// Runs `gnuplot <stem>.gp` in `folder` for each stem, then checks that <stem>.png is a complete
// PNG (signature, IHDR first, IEND last) and <stem>.svg exists. Throws Error (exit 1) naming the
// script and quoting gnuplot's first stderr line when gnuplot fails or the images are bad.
void render_plots(const std::filesystem::path& folder, const std::vector<std::string>& stems,
                  const std::string& gnuplot);

// True when the file is a structurally complete PNG (signature, IHDR, chunk chain to IEND).
bool is_complete_png(const std::filesystem::path& path);

}  // namespace tasc
