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

}  // namespace

std::optional<std::string> WritePlots(const fs::path& dir, const CompareSettings& settings) {
  const std::vector<StreamRow> rows = ReadRows(dir / "streams.csv");
  const std::vector<TableRow> tables = Tabulate(rows, settings.base_policy);
  std::map<long, std::pair<double, double>> timing;  // index -> precedence mean, solve total
  {
    std::ifstream in(dir / "timings.csv");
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
  }
  // Of this process alone (mkdtemp): removed whole after, with nothing else.
  const fs::path work = MakeHiddenDirectory(dir, "plot");
  std::error_code ec;
  std::string script;
  int n_data = 0;
  auto data = [&](const std::string& text) {
    const fs::path f = work / fmt::format("d{}.csv", n_data++);
    WriteTextFile(f, text);
    return Quoted(f.string());
  };
  const std::string streams = fmt::format("{} streams per {}", settings.streams,
                                          settings.rates.empty() ? "policy" : "policy and rate");
  // Lines against the rate, per scenario.
  if (!settings.rates.empty()) {
    for (const std::string& scenario : settings.scenarios) {
      for (const bool e : {true, false}) {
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
                              plot.empty() ? "plot " : ", \\\n     ", data(text),
                              LineType(settings.policies, policy), Quoted(PlotLabel(policy)));
        }
        if (plot.empty()) continue;
        const std::string what = e ? fmt::format("E(p) against {}", settings.base_policy)
                                   : std::string("weighted time to cross");
        script += kGnuplotTerminal;
        script += fmt::format(
            "set output {}\n",
            Quoted((dir / fmt::format("{}_{}_vs_rate.png", PlotName(scenario), e ? "E" : "ttc"))
                       .string()));
        script += fmt::format("set title {} noenhanced\n",
                              Quoted(fmt::format("{}: {}, {} ({} backend; bars: 95 % interval)",
                                                 scenario, what, streams, settings.backend)));
        script += "set xlabel 'arrival rate [robots/lane/s]'\n";
        script +=
            e ? fmt::format(
                    "set ylabel {} noenhanced\n",
                    Quoted(fmt::format("E(p) = (J_{0} - J_p) / J_p [%]", settings.base_policy)))
              : "set ylabel 'weighted TTC [s]'\n";
        // Padding, so that the bars at the first and last rate show.
        script += "unset logscale\nset xtics autofreq\nset offsets graph 0.04, graph 0.04, 0, 0\n" +
                  plot + "\nset offsets 0, 0, 0, 0\n";
      }
    }
  }
  // Box plots of the timings, on a log axis with 1-2-5 ticks labelled with SI
  // prefixes ("200 µs"). Per policy in the policies' colours; per rate in one
  // colour, since the rates are one quantity.
  auto boxes = [&](const std::string& file, const std::string& title, const std::string& xlabel,
                   const std::string& ylabel,
                   const std::map<std::string, std::vector<double>>& groups,
                   const std::vector<std::string>& order, bool coloured) {
    std::string plot, tics;
    double lo = std::numeric_limits<double>::infinity(), hi = 0;  // over the values (all > 0)
    int x = 0;
    for (const std::string& g : order) {
      const auto it = groups.find(g);
      if (it == groups.end() || it->second.empty()) continue;
      ++x;
      std::string text;
      for (const double v : it->second) {
        text += fmt::format("{}\n", v);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      tics += fmt::format("{}{} {}", tics.empty() ? "" : ", ", Quoted(PlotLabel(g)), x);
      plot += fmt::format("{}{} using ({}):1 with boxplot lw 1.5 lt {} notitle",
                          plot.empty() ? "plot " : ", \\\n     ", data(text), x,
                          coloured ? LineType(order, g) : 3);
    }
    if (plot.empty()) return;
    std::string ytics;
    for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10)
      for (const double m : {1.0, 2.0, 5.0})
        if (m * decade >= lo / 2.5 && m * decade <= hi * 2.5)
          ytics += fmt::format("{}{:.0e}", ytics.empty() ? "" : ", ", m * decade);
    script += kGnuplotTerminal;
    script += fmt::format("set output {}\n", Quoted((dir / file).string()));
    script += fmt::format("set title {} noenhanced\n", Quoted(title));
    script += fmt::format("set xlabel {}\nset ylabel {}\n", Quoted(xlabel), Quoted(ylabel));
    script += fmt::format("set xtics ({}) noenhanced\nset xrange [0.3:{}.7]\n", tics, x);
    script += fmt::format("set logscale y\nset ytics ({})\nset format y '%.0s %cs'\n", ytics);
    script += "set style boxplot outliers pointtype 7\nset style fill solid 0.3\n";
    script += plot + "\nunset logscale\nunset xrange\nset ytics autofreq\nset format y '% h'\n";
  };
  std::map<std::string, std::vector<double>> precedence, solve;
  std::vector<std::string> rate_names;
  std::set<std::string> seen_rates;
  for (const StreamRow& r : rows) {
    const auto it = timing.find(r.index);
    if (r.status != "ok" || it == timing.end()) continue;
    if (it->second.first > 0) precedence[r.policy].push_back(it->second.first);
    const std::string rate = r.rate >= 0 ? fmt::format("{}", r.rate) : std::string("own");
    if (seen_rates.insert(rate).second) rate_names.push_back(rate);
    if (r.robots_admitted > 0 && it->second.second > 0)
      solve[rate].push_back(it->second.second / r.robots_admitted);
  }
  // The scenarios the boxes pool, by name (a generated grid: by count).
  std::string pooled;
  if (settings.scenarios.size() <= 3) {
    for (const std::string& sc : settings.scenarios)
      pooled += (pooled.empty() ? "" : ", ") + PlotName(sc);
  } else {
    pooled = fmt::format("{} scenarios", settings.scenarios.size());
  }
  pooled += fmt::format(" ({} backend)", settings.backend);
  // fcfs decides no order (each robot plans on arrival): it has no box.
  boxes("precedence_time.png",
        fmt::format("{}: precedence decision per coordinated phase (mean of each stream), {}",
                    pooled, streams),
        "policy", "time per phase", precedence, settings.policies, true);
  boxes("solve_time.png",
        fmt::format("{}: trajectory solves per robot (each stream's mean, policies pooled), {}",
                    pooled, streams),
        "arrival rate [robots/lane/s]", "solve time per robot", solve, rate_names, false);

  std::optional<std::string> problem = RunGnuplot(script, work);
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
