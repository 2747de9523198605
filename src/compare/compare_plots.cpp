#include "compare/compare_plots.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>

#include "compare/compare_tables.hpp"
#include "compare/work_dirs.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

// A gnuplot string literal (single quotes: no escapes but '').
std::string Quoted(const std::string& text) { return DoubledQuoted(text, '\''); }

// A POSIX shell word.
std::string ShellQuoted(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string FileName(std::string text) {
  for (char& c : text)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return text;
}

// A policy in a legend: a learned policy named with its file
// ("cmlcen:file=/a/b/sim-2-central.policy.json") by the file's name alone
// ("cmlcen (sim-2-central.policy.json)"), so that a path does not crowd the plot.
std::string PlotLabel(const std::string& policy) {
  const size_t at = policy.find(":file=");
  if (at == std::string::npos || policy.find(',', at) != std::string::npos) return policy;
  return policy.substr(0, at) + " (" +
         std::filesystem::path(policy.substr(at + 6)).filename().string() + ")";
}

// One colour per policy (or rate) across every plot: its place in the list.
int LineType(const std::vector<std::string>& list, const std::string& item) {
  for (size_t i = 0; i < list.size(); ++i)
    if (list[i] == item) return static_cast<int>(i) + 1;
  return 1;
}

// A scenario's name in a file name: a preset's own, a TOML file's stem
// ("runs/short.toml" -> "short"), a scenario directory's name.
std::string PlotName(const std::string& scenario) {
  const fs::path p(scenario);
  return FileName(p.extension() == ".toml" ? p.stem().string() : p.filename().string());
}

}  // namespace

const char* const kGnuplotTerminal =
    "set terminal pngcairo size 1000,620 font 'DejaVu Sans,11'\n"
    "set encoding utf8\n"
    "set datafile separator ','\n"
    "set grid\n"
    "set key outside right top noenhanced\n";

namespace {

std::vector<StreamRow> ReadRows(const fs::path& file) {
  std::vector<StreamRow> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(StreamRow::FromCsv(line));
  return rows;
}

std::vector<JunctionStreamRow> ReadJunctionRows(const fs::path& file) {
  std::vector<JunctionStreamRow> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(JunctionStreamRow::FromCsv(line));
  return rows;
}

// Each stream's mean precedence time per phase and total solve time [s],
// from timings.csv, by job index.
struct StreamTimes {
  double precedence_mean_s = 0, solve_s = 0;
};
std::map<long, StreamTimes> ReadTimings(const fs::path& file) {
  std::map<long, StreamTimes> timing;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    long index = 0;
    double wall = 0, mean = 0, max = 0, solve = 0;
    int phases = 0;
    if (std::sscanf(line.c_str(), "%ld,%lf,%d,%lf,%lf,%lf", &index, &wall, &phases, &mean, &max,
                    &solve) == 6)
      timing[index] = {mean, solve};
  }
  return timing;
}

// The gnuplot script of a comparison's plots, and the data files it plots
// (in `work`, of this process alone: d0.csv, d1.csv, ... in the order asked).
class PlotScript {
 public:
  explicit PlotScript(fs::path work) : work_(std::move(work)) {}
  // A data file holding `text`, as the script names it.
  std::string Data(const std::string& text) {
    const fs::path f = work_ / fmt::format("d{}.csv", n_data_++);
    WriteTextFile(f, text);
    return Quoted(f.string());
  }
  std::string text;

 private:
  fs::path work_;
  int n_data_ = 0;
};

// "N streams per policy [and rate]", for the titles.
std::string StreamsPer(const CompareSettings& settings) {
  return fmt::format("{} streams per {}", settings.streams,
                     settings.rates.empty() ? "policy" : "policy and rate");
}

// The plot command of one scenario's lines against the rate: E(p) (`e`) or
// the weighted time to cross, one line per policy (E(p): but the base);
// empty when no policy has a row.
std::string RateLines(PlotScript& script, const CompareSettings& settings,
                      const std::vector<TableRow>& tables, const std::string& scenario, bool e) {
  std::string plot;
  for (const std::string& policy : settings.policies) {
    if (e && policy == settings.base_policy) continue;
    std::string text;
    for (const TableRow& t : tables)
      if (t.scenario == scenario && t.policy == policy && t.streams > 0)
        text += e ? fmt::format("{},{},{}\n", t.rate, t.e_mean, t.e_ci95)
                  : fmt::format("{},{},{}\n", t.rate, t.ttc_mean, t.ttc_ci95);
    if (text.empty()) continue;
    plot += fmt::format("{}{} using 1:2:3 with yerrorlines lw 2 pt 7 lt {} title {}",
                        plot.empty() ? "plot " : ", \\\n     ", script.Data(text),
                        LineType(settings.policies, policy), Quoted(PlotLabel(policy)));
  }
  return plot;
}

// SCENARIO_E_vs_rate.png and SCENARIO_ttc_vs_rate.png of every scenario (a
// comparison over rates only).
void AddRatePlots(PlotScript& script, const fs::path& dir, const CompareSettings& settings,
                  const std::vector<TableRow>& tables) {
  if (settings.rates.empty()) return;
  for (const std::string& scenario : settings.scenarios) {
    for (const bool e : {true, false}) {
      const std::string plot = RateLines(script, settings, tables, scenario, e);
      if (plot.empty()) continue;
      const std::string what = e ? fmt::format("E(p) against {}", settings.base_policy)
                                 : std::string("weighted time to cross");
      std::string& s = script.text;
      s += kGnuplotTerminal;
      s += fmt::format(
          "set output {}\n",
          Quoted((dir / fmt::format("{}_{}_vs_rate.png", PlotName(scenario), e ? "E" : "ttc"))
                     .string()));
      s += fmt::format("set title {} noenhanced\n",
                       Quoted(fmt::format("{}: {}, {} ({} backend; bars: 95 % interval)", scenario,
                                          what, StreamsPer(settings), settings.backend)));
      s += "set xlabel 'arrival rate [robots/lane/s]'\n";
      s += e ? fmt::format(
                   "set ylabel {} noenhanced\n",
                   Quoted(fmt::format("E(p) = (J_{0} - J_p) / J_p [%]", settings.base_policy)))
             : "set ylabel 'weighted TTC [s]'\n";
      // Padding, so that the bars at the first and last rate show.
      s += "unset logscale\nset xtics autofreq\nset offsets graph 0.04, graph 0.04, 0, 0\n" + plot +
           "\nset offsets 0, 0, 0, 0\n";
    }
  }
}

// SCENARIO_junctions_ttc_RATE.png (SCENARIO_junctions_ttc.png at the
// scenarios' own traffic) for every scenario on a network of several
// junctions: the weighted time to cross at each junction, one line per
// policy, 95 % intervals as error bars.
void AddJunctionPlots(PlotScript& script, const fs::path& dir, const CompareSettings& settings,
                      const std::vector<JunctionTableRow>& tables) {
  std::vector<double> rates = settings.rates;
  if (rates.empty()) rates = {-1.0};
  for (const std::string& scenario : settings.scenarios)
    for (const double rate : rates) {
      std::vector<std::string> junctions;  // in the tables' order, each once
      for (const JunctionTableRow& j : tables)
        if (j.table.scenario == scenario && j.table.rate == rate &&
            std::find(junctions.begin(), junctions.end(), j.junction) == junctions.end())
          junctions.push_back(j.junction);
      if (junctions.empty()) continue;
      std::string plot, tics;
      for (size_t k = 0; k < junctions.size(); ++k)
        tics += fmt::format("{}{} {}", k == 0 ? "" : ", ", Quoted(junctions[k]), k + 1);
      // The policies side by side at each junction (a junction is a
      // category: no line joins them).
      const double n = static_cast<double>(settings.policies.size());
      for (size_t p = 0; p < settings.policies.size(); ++p) {
        const std::string& policy = settings.policies[p];
        const double shift = 0.6 * ((static_cast<double>(p) + 0.5) / n - 0.5);
        std::string text;
        for (size_t k = 0; k < junctions.size(); ++k)
          for (const JunctionTableRow& j : tables)
            if (j.table.scenario == scenario && j.table.rate == rate && j.table.policy == policy &&
                j.junction == junctions[k] && j.table.streams > 0)
              text += fmt::format("{},{},{}\n", static_cast<double>(k + 1) + shift,
                                  j.table.ttc_mean, j.table.ttc_ci95);
        if (text.empty()) continue;
        plot += fmt::format("{}{} using 1:2:3 with yerrorbars lw 2 pt 7 lt {} title {}",
                            plot.empty() ? "plot " : ", \\\n     ", script.Data(text),
                            LineType(settings.policies, policy), Quoted(PlotLabel(policy)));
      }
      if (plot.empty()) continue;
      const std::string name = rate >= 0
                                   ? fmt::format("{}_junctions_ttc_{}.png", PlotName(scenario),
                                                 FileName(fmt::format("{}", rate)))
                                   : fmt::format("{}_junctions_ttc.png", PlotName(scenario));
      std::string& s = script.text;
      s += kGnuplotTerminal;
      s += fmt::format("set output {}\n", Quoted((dir / name).string()));
      s +=
          fmt::format("set title {} noenhanced\n",
                      Quoted(fmt::format("{}{}: weighted TTC per junction, {} ({}; bars: 95 %)",
                                         PlotName(scenario),
                                         rate >= 0 ? fmt::format(" at {} robots/lane/s", rate) : "",
                                         StreamsPer(settings), settings.backend)));
      s += "set xlabel 'junction'\nset ylabel 'weighted TTC [s]'\n";
      s += fmt::format("set xtics ({}) rotate by 90 right noenhanced\nset xrange [0.5:{}.5]\n",
                       tics, junctions.size());
      s += "unset logscale\n" + plot + "\nunset xrange\nset xtics autofreq norotate autojustify\n";
    }
}

// One box plot of timings: a box per group of `order` that has values.
struct BoxPlot {
  std::string file, title, xlabel, ylabel;
  const std::map<std::string, std::vector<double>>& groups;
  const std::vector<std::string>& order;
  bool coloured;  // each group in its colour (else all in one)
};

// 1-2-5 ticks over [lo, hi] (values > 0), a little beyond either end.
std::string LogTicks(double lo, double hi) {
  std::string ytics;
  for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10)
    for (const double m : {1.0, 2.0, 5.0})
      if (m * decade >= lo / 2.5 && m * decade <= hi * 2.5)
        ytics += fmt::format("{}{:.0e}", ytics.empty() ? "" : ", ", m * decade);
  return ytics;
}

// Box plots of the timings, on a log axis with 1-2-5 ticks labelled with SI
// prefixes ("200 µs"); nothing when no group has a value.
void AddBoxPlot(PlotScript& script, const fs::path& dir, const BoxPlot& b) {
  std::string plot, tics;
  double lo = std::numeric_limits<double>::infinity(), hi = 0;  // over the values (all > 0)
  int x = 0;
  for (const std::string& g : b.order) {
    const auto it = b.groups.find(g);
    if (it == b.groups.end() || it->second.empty()) continue;
    ++x;
    std::string text;
    for (const double v : it->second) {
      text += fmt::format("{}\n", v);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    tics += fmt::format("{}{} {}", tics.empty() ? "" : ", ", Quoted(PlotLabel(g)), x);
    plot += fmt::format("{}{} using ({}):1 with boxplot lw 1.5 lt {} notitle",
                        plot.empty() ? "plot " : ", \\\n     ", script.Data(text), x,
                        b.coloured ? LineType(b.order, g) : 3);
  }
  if (plot.empty()) return;
  std::string& s = script.text;
  s += kGnuplotTerminal;
  s += fmt::format("set output {}\n", Quoted((dir / b.file).string()));
  s += fmt::format("set title {} noenhanced\n", Quoted(b.title));
  s += fmt::format("set xlabel {}\nset ylabel {}\n", Quoted(b.xlabel), Quoted(b.ylabel));
  s += fmt::format("set xtics ({}) noenhanced\nset xrange [0.3:{}.7]\n", tics, x);
  s += fmt::format("set logscale y\nset ytics ({})\nset format y '%.0s %cs'\n", LogTicks(lo, hi));
  s += "set style boxplot outliers pointtype 7\nset style fill solid 0.3\n";
  s += plot + "\nunset logscale\nunset xrange\nset ytics autofreq\nset format y '% h'\n";
}

// The timings of the streams that ran: precedence per policy, solve time per
// robot per rate (the rates in their first stream's order).
struct TimingGroups {
  std::map<std::string, std::vector<double>> precedence, solve;
  std::vector<std::string> rate_names;
};
TimingGroups GroupTimings(const std::vector<StreamRow>& rows,
                          const std::map<long, StreamTimes>& timing) {
  TimingGroups g;
  std::set<std::string> seen_rates;
  for (const StreamRow& r : rows) {
    const auto it = timing.find(r.index);
    if (r.status != "ok" || it == timing.end()) continue;
    if (it->second.precedence_mean_s > 0)
      g.precedence[r.policy].push_back(it->second.precedence_mean_s);
    const std::string rate = r.rate >= 0 ? fmt::format("{}", r.rate) : std::string("own");
    if (seen_rates.insert(rate).second) g.rate_names.push_back(rate);
    if (r.robots_admitted > 0 && it->second.solve_s > 0)
      g.solve[rate].push_back(it->second.solve_s / r.robots_admitted);
  }
  return g;
}

// The scenarios the boxes pool, by name (a generated grid: by count), and the
// backend.
std::string PooledScenarios(const CompareSettings& settings) {
  std::string pooled;
  if (settings.scenarios.size() <= 3) {
    for (const std::string& sc : settings.scenarios)
      pooled += (pooled.empty() ? "" : ", ") + PlotName(sc);
  } else {
    pooled = fmt::format("{} scenarios", settings.scenarios.size());
  }
  return pooled + fmt::format(" ({} backend)", settings.backend);
}

}  // namespace

std::optional<std::string> WritePlots(const fs::path& dir, const CompareSettings& settings) {
  const std::vector<StreamRow> rows = ReadRows(dir / "streams.csv");
  const std::vector<TableRow> tables = Tabulate(rows, settings.base_policy);
  const std::map<long, StreamTimes> timing = ReadTimings(dir / "timings.csv");
  // Of this process alone (mkdtemp): removed whole after, with nothing else.
  const fs::path work = MakeHiddenDirectory(dir, "plot");
  PlotScript script(work);
  AddRatePlots(script, dir, settings, tables);
  if (std::error_code ec; fs::exists(dir / "junction_streams.csv", ec))
    AddJunctionPlots(
        script, dir, settings,
        TabulateJunctions(ReadJunctionRows(dir / "junction_streams.csv"), settings.base_policy));
  const TimingGroups g = GroupTimings(rows, timing);
  const std::string pooled = PooledScenarios(settings);
  const std::string streams = StreamsPer(settings);
  // Per policy in the policies' colours; per rate in one colour, since the
  // rates are one quantity. fcfs decides no order (each robot plans on
  // arrival): it has no box.
  AddBoxPlot(script, dir,
             {"precedence_time.png",
              fmt::format("{}: precedence decision per coordinated phase (mean of each stream), {}",
                          pooled, streams),
              "policy", "time per phase", g.precedence, settings.policies, true});
  AddBoxPlot(
      script, dir,
      {"solve_time.png",
       fmt::format("{}: trajectory solves per robot (each stream's mean, policies pooled), {}",
                   pooled, streams),
       "arrival rate [robots/lane/s]", "solve time per robot", g.solve, g.rate_names, false});
  std::optional<std::string> problem = RunGnuplot(script.text, work);
  std::error_code ec;
  fs::remove_all(work, ec);
  return problem;
}

std::optional<std::string> RunGnuplot(const std::string& script, const fs::path& work) {
  const fs::path script_file = work / "plots.gp";
  WriteTextFile(script_file, script);
  const std::string command = fmt::format("gnuplot {} > {} 2>&1", ShellQuoted(script_file.string()),
                                          ShellQuoted((work / "gnuplot.log").string()));
  const int status = std::system(command.c_str());
  if (status == 0) return std::nullopt;
  // gnuplot's message is its last line (after the script line and a caret).
  std::ifstream log(work / "gnuplot.log");
  std::string last;
  for (std::string line; std::getline(log, line);)
    if (line.find_first_not_of(" \t") != std::string::npos) last = line;
  return WIFEXITED(status) && WEXITSTATUS(status) == 127
             ? std::string("gnuplot is not installed (Debian: gnuplot-nox); no plots")
             : "gnuplot failed: " + last;
}

std::string GnuplotQuoted(const std::string& text) { return Quoted(text); }

}  // namespace intman
