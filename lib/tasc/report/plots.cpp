#include "tasc/report/plots.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/text.hpp"

namespace fs = std::filesystem;

namespace tasc {

namespace {

// Fixed colours: a method keeps its colour across plots.
std::string method_colour(const std::string& method) {
  static const std::map<MethodId, std::string> c = {{MethodId::kTeleop, "#7f7f7f"},
                                                    {MethodId::kTasc, "#1f5fbf"},
                                                    {MethodId::kTascMinus, "#7fb2e5"},
                                                    {MethodId::kVosa, "#e08a1e"},
                                                    {MethodId::kMaxentIoc, "#3a9e4f"}};
  const std::optional<MethodId> m = method_from_string(method);
  const auto it = m ? c.find(*m) : c.end();
  return it == c.end() ? "#aa3377" : it->second;
}
const char* const kPalette[] = {"#4477aa", "#ee6677", "#228833", "#ccbb44", "#66ccee",
                                "#aa3377", "#bbbbbb", "#332288", "#117733", "#882255"};

// gnuplot's own string quoting: single quotes, a quote doubled.
std::string gq(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}
std::string d(double v) { return std::isnan(v) ? "?" : format_double(v); }

// Header of every script: PNG first, then the same plot again as SVG.
std::string script_head(const std::string& stem, int w, int h) {
  return "# " + stem + ": written by tasc score; render with `gnuplot " + stem +
         ".gp` in this folder\n"
         "set terminal pngcairo size " +
         std::to_string(w) + "," + std::to_string(h) +
         " font 'Sans,10'\n"
         "set output " +
         gq(stem + ".png") +
         "\n"
         "set datafile missing '?'\n"
         "set termoption noenhanced\n";
}
std::string script_tail(const std::string& stem, int w, int h) {
  return "set terminal svg size " + std::to_string(w) + "," + std::to_string(h) +
         " font 'Sans,10'\n"
         "set output " +
         gq(stem + ".svg") + "\nreplot\nunset output\n";
}

void write_pair(const fs::path& folder, const std::string& stem, const std::string& dat,
                const std::string& gp) {
  write_file_atomically(folder / (stem + ".dat"), dat);
  write_file_atomically(folder / (stem + ".gp"), gp);
}

void posterior_plot(const fs::path& folder, const PosteriorSeries& s, const std::string& stem) {
  // Columns: t, dt (to the next tick), then the cumulative sums 0 = c_0 <= c_1 <= ... <= c_k = 1,
  // then the correct flag (1, 0, ? for no true goal).
  const std::size_t k = s.nodes.size();
  std::ostringstream dat;
  dat << "# t_s dt_s";
  for (std::size_t j = 0; j <= k; ++j) dat << " c" << j;
  dat << " correct\n# nodes:";
  for (const auto& n : s.nodes) dat << ' ' << n;
  dat << '\n';
  double typical_dt = 0.05;
  if (s.t_s.size() > 1)
    typical_dt = (s.t_s.back() - s.t_s.front()) / static_cast<double>(s.t_s.size() - 1);
  for (std::size_t i = 0; i < s.t_s.size(); ++i) {
    const double dt = i + 1 < s.t_s.size() ? s.t_s[i + 1] - s.t_s[i] : typical_dt;
    dat << d(s.t_s[i]) << ' ' << d(dt);
    double c = 0.0;
    dat << " 0";
    for (std::size_t j = 0; j < k; ++j) {
      c += s.p[i][j];
      dat << ' ' << d(j + 1 == k ? 1.0 : std::min(c, 1.0));
    }
    dat << ' ' << (s.correct[i] < 0 ? std::string("?") : std::to_string(s.correct[i])) << '\n';
  }
  std::ostringstream gp;
  gp << script_head(stem, 1000, 480);
  gp << "set title " << gq("Goal probability over time: " + s.label) << "\n"
     << "set xlabel 'time (s)'\nset ylabel 'P(goal)'\n"
     << "set xrange [" << d(s.t_s.front()) << ":" << d(s.t_s.back() + typical_dt) << "]\n"
     << "set yrange [0:1.08]\nset ytics 0,0.2,1\nset key outside right top\n"
     << "set style fill solid 0.85 noborder\n";
  // Correct-goal periods: one rectangle per run of ticks whose argmax is the true goal (a tick
  // lasts until the next one): a dark band above 1 and a white hatch over the areas.
  int object = 1;
  for (std::size_t i = 0; i < s.t_s.size();) {
    if (s.correct[i] != 1) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < s.t_s.size() && s.correct[j + 1] == 1) ++j;
    const double t0 = s.t_s[i], t1 = j + 1 < s.t_s.size() ? s.t_s[j + 1] : s.t_s[j] + typical_dt;
    gp << "set object " << object++ << " rect from " << d(t0) << ",1.005 to " << d(t1)
       << ",1.075 front fc rgb '#222222' fs solid 1.0 noborder\n";
    gp << "set object " << object++ << " rect from " << d(t0) << ",0 to " << d(t1)
       << ",1 front fc rgb '#ffffff' fs transparent pattern 4 noborder\n";
    i = j + 1;
  }
  gp << "dat = " << gq(stem + ".dat") << "\n"
     << "plot \\\n";
  for (std::size_t j = 0; j < k; ++j) {
    gp << "  dat using 1:" << j + 3 << ":" << j + 4 << " with filledcurves fc rgb "
       << gq(kPalette[j % 10]) << " title " << gq(s.nodes[j]) << ", \\\n";
  }
  gp << "  NaN with boxes fs solid 1.0 fc rgb '#222222' title 'correct goal (band, hatch)'\n";
  gp << script_tail(stem, 1000, 480);
  write_pair(folder, stem, dat.str(), gp.str());
}

void robustness_plot(const fs::path& folder, const ScoreTables& t) {
  std::ostringstream dat;
  dat << "# n_objects n_scenes rel_sr rel_rr_mean rel_rr_std aff_sr\n";
  for (const auto& r : t.robustness) {
    dat << r.n_objects << ' ' << r.n_scenes << ' ' << d(r.rel_sr) << ' ' << d(r.rel_rr.mean) << ' '
        << (std::isnan(r.rel_rr.sd) ? std::string("0") : d(r.rel_rr.sd)) << ' ' << d(r.aff_sr)
        << '\n';
  }
  std::ostringstream gp;
  gp << script_head("robustness", 800, 480)
     << "set title 'Graph robustness per object count'\nset xlabel 'objects in the scene (graph "
        "nodes)'\n"
     << "set ylabel 'rate'\nset yrange [0:1.05]\nset key bottom left\nset grid ytics\n"
     << "set xtics 1\nset offsets 0.5, 0.5, 0, 0\n"
     << "dat = 'robustness.dat'\n"
     // Rel-SR >= Aff-SR always; the wider line underneath keeps both visible when they agree.
     << "plot dat using 1:3 with linespoints lw 5 pt 7 ps 1.6 lc rgb '#1f5fbf' title 'Rel-SR', \\\n"
     << "  dat using 1:6 with linespoints lw 2 pt 5 lc rgb '#e08a1e' title 'Aff-SR', \\\n"
     << "  dat using 1:4:5 with yerrorlines lw 2 pt 9 lc rgb '#3a9e4f' title 'Rel-RR (mean ± "
        "std)'\n"
     << script_tail("robustness", 800, 480);
  write_pair(folder, "robustness", dat.str(), gp.str());
}

std::vector<std::string> bar_plots(const fs::path& folder, const ScoreTables& t) {
  std::vector<std::string> stems;
  std::set<std::string> user_models;
  for (const auto& e : t.efficiency) user_models.insert(e.user_model);
  struct Metric {
    const char* key;
    const char* label;
    const SampleStats EfficiencyRow::*field;
  };
  const Metric metrics[] = {
      {"inputs", "inputs (successful trials)", &EfficiencyRow::inputs},
      {"completion_time_s", "completion time (s)", &EfficiencyRow::completion_time_s},
      {"path_length_m", "EEF path length (m)", &EfficiencyRow::path_length_m}};
  for (const auto& um : user_models) {
    std::vector<std::string> tasks, methods;
    std::map<std::pair<std::string, std::string>, const EfficiencyRow*> cell;
    for (const auto& e : t.efficiency) {
      if (e.user_model != um) continue;
      if (std::find(tasks.begin(), tasks.end(), e.task) == tasks.end()) tasks.push_back(e.task);
      if (std::find(methods.begin(), methods.end(), e.method) == methods.end())
        methods.push_back(e.method);
      cell[{e.task, e.method}] = &e;
    }
    // Method order: the reference-like teleop first, then the others as in the paper.
    const std::vector<MethodId> order = {MethodId::kTeleop, MethodId::kVosa, MethodId::kMaxentIoc,
                                         MethodId::kTascMinus, MethodId::kTasc};
    const auto rank = [&](const std::string& name) {
      const std::optional<MethodId> m = method_from_string(name);
      return m ? std::find(order.begin(), order.end(), *m) - order.begin()
               : static_cast<std::ptrdiff_t>(order.size());
    };
    std::stable_sort(methods.begin(), methods.end(),
                     [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
    for (const Metric& m : metrics) {
      const std::string stem = std::string("bars_") + m.key + "_" + identifier_from_name(um);
      std::ostringstream dat;
      dat << "# task";
      for (const auto& me : methods) dat << ' ' << me << "_mean " << me << "_std";
      dat << '\n';
      for (const auto& task : tasks) {
        dat << '"' << task << '"';
        for (const auto& me : methods) {
          const auto it = cell.find({task, me});
          const SampleStats* s = it == cell.end() ? nullptr : &(it->second->*m.field);
          dat << ' ' << (s ? d(s->mean) : "?") << ' '
              << (s && !std::isnan(s->sd) ? d(s->sd) : (s ? "0" : "?"));
        }
        dat << '\n';
      }
      std::ostringstream gp;
      gp << script_head(stem, 900, 480) << "set title "
         << gq(std::string(m.label) + " per task and method, " + um + " users, mean ± std")
         << "\nset ylabel " << gq(m.label)
         << "\nset yrange [0:*]\nset grid ytics\nset key top left\n"
         << "set style data histogram\nset style histogram errorbars gap 2 lw 1\n"
         << "set style fill solid 0.85 border -1\nset boxwidth 0.9\n"
         << "dat = " << gq(stem + ".dat") << "\nplot \\\n";
      for (std::size_t j = 0; j < methods.size(); ++j) {
        gp << "  dat using " << 2 * j + 2 << ":" << 2 * j + 3 << (j == 0 ? ":xtic(1)" : "")
           << " lc rgb " << gq(method_colour(methods[j])) << " title " << gq(methods[j])
           << (j + 1 < methods.size() ? ", \\\n" : "\n");
      }
      gp << script_tail(stem, 900, 480);
      write_pair(folder, stem, dat.str(), gp.str());
      stems.push_back(stem);
    }
  }
  return stems;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool is_executable_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

}  // namespace

std::vector<std::string> write_plot_sources(const fs::path& folder, const ScoreTables& tables,
                                            const ScoreInputs& inputs) {
  std::vector<std::string> stems;
  std::set<std::string> used;
  for (const auto& s : inputs.posteriors) {
    // One plot per trial; labels come from folder names and may repeat across inputs.
    const std::string base = "posterior_" + identifier_from_name(s.label);
    std::string stem = base;
    for (int n = 2; used.count(stem); ++n) stem = base + "_" + std::to_string(n);
    used.insert(stem);
    posterior_plot(folder, s, stem);
    stems.push_back(stem);
  }
  if (!tables.robustness.empty()) {
    robustness_plot(folder, tables);
    stems.push_back("robustness");
  }
  const auto bars = bar_plots(folder, tables);
  stems.insert(stems.end(), bars.begin(), bars.end());
  return stems;
}

std::string find_gnuplot(const std::string& option) {
  if (option == "none") return "";
  if (option != "auto") {
    if (!is_executable_file(option))
      throw UsageError("--gnuplot", "'" + option + "' is not an executable file");
    return option;
  }
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string dir; std::getline(ss, dir, ':');) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / "gnuplot";
    if (is_executable_file(candidate)) return candidate.string();
  }
  return "";
}

bool is_complete_png(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string b = ss.str();
  static const char kSig[] = "\x89PNG\r\n\x1a\n";
  if (b.size() < 8 + 25 + 12 || b.compare(0, 8, kSig, 8) != 0) return false;
  std::size_t at = 8;
  bool first = true;
  while (at + 12 <= b.size()) {
    const std::uint32_t len = be32(b, at);
    const std::string type = b.substr(at + 4, 4);
    if (first && (type != "IHDR" || len != 13)) return false;
    first = false;
    if (at + 12 + static_cast<std::size_t>(len) > b.size()) return false;
    at += 12 + len;
    if (type == "IEND") return at == b.size();
  }
  return false;
}

void render_plots(const fs::path& folder, const std::vector<std::string>& stems,
                  const std::string& gnuplot) {
  const fs::path log = temporary_sibling(fs::temp_directory_path() / "tasc-gnuplot.log");
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } cleanup{log};
  for (const auto& stem : stems) {
    const std::string cmd = "cd " + shell_quote(folder.string()) + " && " + shell_quote(gnuplot) +
                            " " + shell_quote(stem + ".gp") + " >/dev/null 2>" +
                            shell_quote(log.string()) + " </dev/null";
    const int status = std::system(cmd.c_str());
    std::string first_line;
    {
      std::ifstream in(log);
      std::string line;
      while (std::getline(in, line))
        if (first_line.empty() && line.find_first_not_of(" \t^") != std::string::npos)
          first_line = line;
    }
    if (status != 0) {
      throw Error("gnuplot (" + gnuplot + ") failed on " + stem + ".gp (status " +
                  std::to_string(status) + ")" + (first_line.empty() ? "" : ": " + first_line));
    }
    if (!is_complete_png(folder / (stem + ".png"))) {
      throw Error("gnuplot (" + gnuplot + ") wrote no complete PNG for " + stem + ".gp" +
                  (first_line.empty() ? "" : ": " + first_line));
    }
    std::error_code ec;
    if (!fs::is_regular_file(folder / (stem + ".svg"), ec) ||
        fs::file_size(folder / (stem + ".svg"), ec) == 0) {
      throw Error("gnuplot (" + gnuplot + ") wrote no SVG for " + stem + ".gp");
    }
  }
}

}  // namespace tasc
