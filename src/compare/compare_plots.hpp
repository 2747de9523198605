#pragma once
// intman compare, its plots (PNG, drawn by gnuplot; paper Figs. 6-8, 10-13):
//   <scenario>_E_vs_rate.png    E(p) against the base policy [%], one line per
//                               policy, 95 % intervals as error bars
//   <scenario>_ttc_vs_rate.png  weighted TTC [s], the same
//   precedence_time.png         box plot per policy of the precedence decision
//                               time per coordinated phase (stream means) [s]
//   solve_time.png              box plot per rate of the trajectory solve time
//                               per robot [s]
//   <scenario>_junctions_ttc_<rate>.png  on a network of several junctions:
//                               the weighted TTC at each junction [s], one
//                               line per policy (junction_tables.csv)
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "compare/compare_jobs.hpp"

namespace intman {

// Writes the plots of the comparison in `dir` (its streams.csv and
// timings.csv) next to them. Returns why it could not (gnuplot missing or
// failing), or nullopt.
std::optional<std::string> WritePlots(const std::filesystem::path& dir,
                                      const CompareSettings& settings);

// What every plot of intman shares: the PNG terminal, a gnuplot string
// literal, and running a script (its files in `work`, which must exist);
// RunGnuplot returns why it failed, or nullopt.
extern const char* const kGnuplotTerminal;
std::string GnuplotQuoted(const std::string& text);
std::optional<std::string> RunGnuplot(const std::string& script, const std::filesystem::path& work);

}  // namespace intman
