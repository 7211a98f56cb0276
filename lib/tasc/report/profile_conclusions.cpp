#include "tasc/report/profile_conclusions.hpp"

#include <cmath>
#include <map>
#include <sstream>

#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/report/statistics.hpp"

namespace tasc {
namespace {

// The metrics compared, as trials.csv names them (success as 0/1 per trial).
const char* const kMetrics[] = {"completion_time_s", "path_length_m", "inputs", "success"};

// (task, method) -> (scene, seed) -> metric values
using PairKey = std::pair<std::string, std::string>;

std::map<PairKey, std::map<PairKey, std::vector<double>>> read_study(const ProfileStudy& s) {
  const CsvTable t = read_csv_file(s.trials_csv);
  const std::size_t task = t.column("task"), method = t.column("method"), scene = t.column("scene"),
                    seed = t.column("seed");
  std::vector<std::size_t> cols;
  for (const char* m : kMetrics) cols.push_back(t.column(m));
  std::map<PairKey, std::map<PairKey, std::vector<double>>> out;
  for (const CsvRecord& r : t.rows) {
    std::vector<double> v;
    for (std::size_t c : cols) v.push_back(t.number(r, c));
    out[{r.fields[task], r.fields[method]}][{r.fields[scene], r.fields[seed]}] = v;
  }
  return out;
}

std::string sign_text(const ProfileCell& c) {
  if (c.pairs == 0) return "n/a";
  const std::string s = c.sign > 0 ? "+" : c.sign < 0 ? "-" : "0";
  const std::string star = std::isfinite(c.p) && c.p < 0.05 ? "*" : "";
  return s + star + " (" +
         (std::isfinite(c.ratio) ? format_fixed(c.ratio, 2) : std::string("n/a")) + ")";
}

}  // namespace

ProfileStudy parse_profile_study(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw UsageError("--profile-study", "expected NAME=TRIALS.csv; got '" + text + "'");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::vector<ProfileConclusion> profile_conclusions(const std::vector<ProfileStudy>& studies,
                                                   const std::string& reference) {
  std::vector<std::map<PairKey, std::map<PairKey, std::vector<double>>>> data;
  for (const ProfileStudy& s : studies) data.push_back(read_study(s));
  // Every (task, method != reference) of any study, sorted.
  std::map<PairKey, bool> cells;
  for (const auto& d : data)
    for (const auto& [tm, rows] : d)
      if (tm.second != reference) cells[tm] = true;
  std::vector<ProfileConclusion> out;
  for (const auto& [tm, unused] : cells) {
    (void)unused;
    for (std::size_t m = 0; m < std::size(kMetrics); ++m) {
      ProfileConclusion c{tm.first, tm.second, kMetrics[m], {}, true, ""};
      int common = 0;
      bool plus = false, minus = false;
      for (const auto& d : data) {
        ProfileCell cell;
        const auto mi = d.find(tm), ri = d.find({tm.first, reference});
        if (mi != d.end() && ri != d.end()) {
          std::vector<double> diff;
          double sm = 0.0, sr = 0.0;
          for (const auto& [key, v] : mi->second) {
            const auto r = ri->second.find(key);
            if (r == ri->second.end()) continue;
            diff.push_back(v[m] - r->second[m]);
            sm += v[m];
            sr += r->second[m];
          }
          cell.pairs = diff.size();
          if (!diff.empty()) {
            const PairedTTest t = paired_t_test(diff);
            cell.mean_diff = t.mean_diff;
            cell.p = t.p;
            cell.ratio = sr != 0.0 ? sm / sr : std::nan("");
            cell.sign = t.mean_diff > 0.0 ? 1 : t.mean_diff < 0.0 ? -1 : 0;
          }
        }
        plus = plus || cell.sign > 0;
        minus = minus || cell.sign < 0;
        if (cell.pairs == 0 || cell.sign == 0) c.holds = false;
        if (common == 0) common = cell.sign;
        if (cell.sign != common) c.holds = false;
        c.cells.push_back(cell);
      }
      c.verdict = c.holds         ? "holds"
                  : plus && minus ? "flips"
                  : plus || minus ? "vanishes"
                                  : "no difference";
      out.push_back(std::move(c));
    }
  }
  return out;
}

std::string profile_conclusions_markdown(const std::vector<ProfileStudy>& studies,
                                         const std::vector<ProfileConclusion>& conclusions) {
  std::ostringstream os;
  os << "## Conclusions under every user profile\n\n"
     << "The same study under " << studies.size()
     << " simulated-user profiles. Each cell: the sign of the mean "
     << "paired difference method - teleop (pairs: same scene and seed; * = paired t p < 0.05) "
        "and, in brackets, "
     << "the ratio of the means method / teleop. A conclusion **holds** when its sign is the same "
        "under every "
     << "profile, **flips** when both signs occur, *vanishes* when it is zero under some "
        "profile.\n\n";
  std::map<std::string, std::size_t> count;
  for (const ProfileConclusion& c : conclusions) ++count[c.verdict];
  os << "Of " << conclusions.size() << " conclusions, " << count["holds"]
     << " hold under every profile, " << count["flips"] << " flip, " << count["vanishes"]
     << " vanish under some profile (a zero difference there) and " << count["no difference"]
     << " show no difference under any.\n\n| task | method | metric |";
  for (const ProfileStudy& s : studies) os << " " << s.name << " |";
  os << " verdict |\n| --- | --- | --- |";
  for (std::size_t i = 0; i < studies.size(); ++i) os << " ---: |";
  os << " --- |\n";
  for (const ProfileConclusion& c : conclusions) {
    os << "| " << c.task << " | " << c.method << " | " << c.metric << " |";
    for (const ProfileCell& cell : c.cells) os << " " << sign_text(cell) << " |";
    os << " " << (c.verdict == "flips" ? "**flips**" : c.verdict) << " |\n";
  }
  os << "\nProfiles:\n\n";
  for (const ProfileStudy& s : studies)
    os << "- " << s.name << ": `" << s.trials_csv.string() << "`\n";
  return os.str();
}

std::string profile_conclusions_csv(const std::vector<ProfileStudy>& studies,
                                    const std::vector<ProfileConclusion>& conclusions) {
  std::ostringstream os;
  CsvWriter w(os, {"task", "method", "metric", "profile", "pairs", "mean_diff", "p", "ratio",
                   "sign", "verdict"});
  for (const ProfileConclusion& c : conclusions)
    for (std::size_t i = 0; i < c.cells.size(); ++i) {
      const ProfileCell& cell = c.cells[i];
      w.cell(c.task)
          .cell(c.method)
          .cell(c.metric)
          .cell(studies[i].name)
          .cell(cell.pairs)
          .cell(cell.mean_diff);
      if (std::isfinite(cell.p))
        w.cell(cell.p);
      else
        w.cell("");
      if (std::isfinite(cell.ratio))
        w.cell(cell.ratio);
      else
        w.cell("");
      w.cell(std::to_string(cell.sign)).cell(c.verdict);
      w.end_row();
    }
  return os.str();
}

}  // namespace tasc
