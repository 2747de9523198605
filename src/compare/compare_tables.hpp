#pragma once
// intman compare, its tables (docs/design.md §11.2): per scenario, policy and rate, the
// mean over streams of J, the weighted TTC and the throughput, and E(p), B(p)
// against the base policy, stream by stream; each with its 95 % confidence
// interval (Student's t over the streams).
#include <filesystem>
#include <string>
#include <vector>

#include "compare/compare_jobs.hpp"

namespace intman {

struct TableRow {
  std::string scenario, policy;
  double rate = -1.0;
  int streams = 0, failed = 0;  // rows ok / failed
  double objective_mean = 0, objective_ci95 = 0;
  double ttc_mean = 0, ttc_ci95 = 0;
  double throughput_mean = 0, throughput_ci95 = 0;
  // E(p) = (J_base - J_p) / J_p and B(p) the same for the weighted TTC, in %,
  // averaged over the streams that both policies finished.
  double e_mean = 0, e_ci95 = 0, b_mean = 0, b_ci95 = 0;
  int paired = 0;
  long check_violations = 0, world_collisions = 0, solver_failures = 0;
};

// The half-width of the 95 % confidence interval of the mean of `values`
// (0 for fewer than two).
double ConfidenceHalfWidth95(const std::vector<double>& values);

std::vector<TableRow> Tabulate(const std::vector<StreamRow>& rows, const std::string& base_policy);

// tables.csv (written under a temporary name, then renamed).
void WriteTables(const std::vector<StreamRow>& rows, const std::string& base_policy,
                 const std::filesystem::path& file);

std::string TablesCsvHeader();
std::string ToCsv(const TableRow& row);

}  // namespace intman
