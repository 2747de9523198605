#pragma once
// intman compare, its tables (docs/design.md §11.2): per scenario, policy and rate, the
// mean over streams of J, the weighted TTC and the throughput, and E(p), B(p)
// against the base policy, stream by stream; each with its 95 % confidence
// interval (Student's t over the streams); and the throughput as a fraction of
// the scenario's capacity bound (docs/design.md §11.4).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "compare/compare_jobs.hpp"
#include "intman/capacity_bound.hpp"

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
  // The scenario's capacity bound [robots/s] and throughput_mean over it, and
  // the same for the bound with equal flows on every lane (which a policy
  // that serves some lanes more than others may exceed in an overloaded
  // window); each < 0 when the scenario's bound is not known (empty in tables.csv).
  double capacity = -1.0, throughput_fraction_of_capacity = -1.0;
  double equal_flow_capacity = -1.0, throughput_fraction_of_equal_flow_capacity = -1.0;
};

// The half-width of the 95 % confidence interval of the mean of `values`
// (0 for fewer than two).
double ConfidenceHalfWidth95(const std::vector<double>& values);

// Capacity bounds by scenario name (run/scenario_capacity.hpp).
using ScenarioCapacityMap = std::map<std::string, CapacityBound>;

std::vector<TableRow> Tabulate(const std::vector<StreamRow>& rows, const std::string& base_policy,
                               const ScenarioCapacityMap& capacity = {});

// tables.csv (written under a temporary name, then renamed).
void WriteTables(const std::vector<StreamRow>& rows, const std::string& base_policy,
                 const std::filesystem::path& file, const ScenarioCapacityMap& capacity = {});

std::string TablesCsvHeader();
std::string ToCsv(const TableRow& row);

// On networks of several junctions: the same figures per junction, over each
// stream's figures at that junction (E(p), B(p) paired stream by stream at
// the junction), junctions in their first stream's order.
struct JunctionTableRow {
  std::string junction;
  TableRow table;  // its capacity and failure columns unused
};
std::vector<JunctionTableRow> TabulateJunctions(const std::vector<JunctionStreamRow>& rows,
                                                const std::string& base_policy);
// junction_tables.csv (written under a temporary name, then renamed).
void WriteJunctionTables(const std::vector<JunctionStreamRow>& rows, const std::string& base_policy,
                         const std::filesystem::path& file);

}  // namespace intman
