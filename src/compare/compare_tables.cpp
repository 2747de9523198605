#include "compare/compare_tables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>

#include "util/output_directory.hpp"

namespace intman {
namespace {

// Student's t, 0.975 quantile, for 1 ... 30 degrees of freedom; beyond,
// linear in 1/df through 40, 60, 120 and infinity (exact to 1e-3).
double StudentT975(int df) {
  static constexpr std::array<double, 30> kTable = {
      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df <= 30) return kTable[static_cast<size_t>(std::max(df, 1) - 1)];
  static constexpr std::array<std::pair<double, double>, 4> kTail = {
      {{30, 2.042}, {40, 2.021}, {60, 2.000}, {120, 1.980}}};
  const double inv = 1.0 / df;
  for (size_t i = 0; i + 1 < kTail.size(); ++i)
    if (df <= kTail[i + 1].first) {
      const double a = 1.0 / kTail[i].first, b = 1.0 / kTail[i + 1].first;
      return kTail[i].second + (kTail[i + 1].second - kTail[i].second) * (inv - a) / (b - a);
    }
  return 1.960 + (1.980 - 1.960) * inv / (1.0 / 120.0);
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

std::string Exact(double v) { return fmt::format("{}", v); }

}  // namespace

double ConfidenceHalfWidth95(const std::vector<double>& values) {
  const size_t n = values.size();
  if (n < 2) return 0.0;
  const double m = Mean(values);
  double ss = 0;
  for (const double v : values) ss += (v - m) * (v - m);
  const double sd = std::sqrt(ss / static_cast<double>(n - 1));
  return StudentT975(static_cast<int>(n - 1)) * sd / std::sqrt(static_cast<double>(n));
}

std::vector<TableRow> Tabulate(const std::vector<StreamRow>& rows, const std::string& base_policy,
                               const ScenarioCapacityMap& capacity) {
  using Cell = std::tuple<std::string, double, std::string>;  // scenario, rate, policy
  std::map<Cell, std::vector<const StreamRow*>> cells;
  std::map<std::tuple<std::string, double, int>, const StreamRow*> base;  // scenario, rate, stream
  std::vector<Cell> order;  // first appearance: the comparison's own order
  for (const StreamRow& r : rows) {
    const Cell key{r.scenario, r.rate, r.policy};
    if (!cells.count(key)) order.push_back(key);
    cells[key].push_back(&r);
    if (r.policy == base_policy && r.status == "ok") base[{r.scenario, r.rate, r.stream}] = &r;
  }
  std::vector<TableRow> out;
  for (const Cell& key : order) {
    TableRow t;
    std::tie(t.scenario, t.rate, t.policy) = key;
    std::vector<double> j, ttc, thr, e, b;
    for (const StreamRow* r : cells[key]) {
      t.check_violations += r->check_violations;
      t.world_collisions += r->world_collisions;
      t.solver_failures += r->solver_failures;
      if (r->status != "ok") {
        ++t.failed;
        continue;
      }
      ++t.streams;
      j.push_back(r->objective);
      ttc.push_back(r->ttc_weighted);
      thr.push_back(r->throughput);
      const auto it = base.find({r->scenario, r->rate, r->stream});
      if (it != base.end() && r->objective > 0 && r->ttc_weighted > 0) {
        e.push_back(100.0 * (it->second->objective - r->objective) / r->objective);
        b.push_back(100.0 * (it->second->ttc_weighted - r->ttc_weighted) / r->ttc_weighted);
      }
    }
    t.objective_mean = Mean(j);
    t.objective_ci95 = ConfidenceHalfWidth95(j);
    t.ttc_mean = Mean(ttc);
    t.ttc_ci95 = ConfidenceHalfWidth95(ttc);
    t.throughput_mean = Mean(thr);
    t.throughput_ci95 = ConfidenceHalfWidth95(thr);
    t.paired = static_cast<int>(e.size());
    t.e_mean = Mean(e);
    t.e_ci95 = ConfidenceHalfWidth95(e);
    t.b_mean = Mean(b);
    t.b_ci95 = ConfidenceHalfWidth95(b);
    if (const auto c = capacity.find(t.scenario); c != capacity.end()) {
      t.capacity = c->second.capacity;
      t.throughput_fraction_of_capacity = t.throughput_mean / t.capacity;
      t.equal_flow_capacity = c->second.equal_flow_capacity;
      t.throughput_fraction_of_equal_flow_capacity = t.throughput_mean / t.equal_flow_capacity;
    }
    out.push_back(t);
  }
  return out;
}

std::string TablesCsvHeader() {
  return "scenario,policy,rate,streams,failed,objective_mean,objective_ci95,ttc_weighted_mean,"
         "ttc_weighted_ci95,throughput_mean,throughput_ci95,paired_streams,E_percent_mean,"
         "E_percent_ci95,B_percent_mean,B_percent_ci95,check_violations,world_collisions,"
         "solver_failures,capacity,throughput_fraction_of_capacity,equal_flow_capacity,"
         "throughput_fraction_of_equal_flow_capacity";
}

std::string ToCsv(const TableRow& t) {
  const auto known = [](double v) { return v >= 0 ? Exact(v) : std::string(); };
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                     t.scenario, t.policy, t.rate >= 0 ? Exact(t.rate) : std::string(), t.streams,
                     t.failed, Exact(t.objective_mean), Exact(t.objective_ci95), Exact(t.ttc_mean),
                     Exact(t.ttc_ci95), Exact(t.throughput_mean), Exact(t.throughput_ci95),
                     t.paired, Exact(t.e_mean), Exact(t.e_ci95), Exact(t.b_mean), Exact(t.b_ci95),
                     t.check_violations, t.world_collisions, t.solver_failures, known(t.capacity),
                     known(t.throughput_fraction_of_capacity), known(t.equal_flow_capacity),
                     known(t.throughput_fraction_of_equal_flow_capacity));
}

namespace {
void WriteRenamed(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path partial =
      file.parent_path() / fmt::format(".{}.partial", file.filename().string());
  WriteTextFile(partial, text);
  std::filesystem::rename(partial, file);
}
}  // namespace

void WriteTables(const std::vector<StreamRow>& rows, const std::string& base_policy,
                 const std::filesystem::path& file, const ScenarioCapacityMap& capacity) {
  std::string text = TablesCsvHeader() + "\n";
  for (const TableRow& t : Tabulate(rows, base_policy, capacity)) text += ToCsv(t) + "\n";
  WriteRenamed(file, text);
}

std::vector<JunctionTableRow> TabulateJunctions(const std::vector<JunctionStreamRow>& rows,
                                                const std::string& base_policy) {
  // Each junction's figures as a stream's, tabulated as the streams are.
  std::vector<std::string> order;
  std::map<std::string, std::vector<StreamRow>> by_junction;
  for (const JunctionStreamRow& j : rows) {
    if (!by_junction.count(j.junction)) order.push_back(j.junction);
    StreamRow& r = by_junction[j.junction].emplace_back();
    r.index = j.index;
    r.scenario = j.scenario;
    r.policy = j.policy;
    r.rate = j.rate;
    r.stream = j.stream;
    r.seed = j.seed;
    r.objective = j.objective;
    r.ttc_weighted = j.ttc_weighted;
    r.throughput = j.throughput;
    r.counted_robots = j.counted_robots;
    r.counted_exited = j.counted_exited;
  }
  std::vector<JunctionTableRow> out;
  for (const std::string& junction : order)
    for (const TableRow& t : Tabulate(by_junction[junction], base_policy))
      out.push_back({junction, t});
  std::stable_sort(out.begin(), out.end(),
                   [](const JunctionTableRow& a, const JunctionTableRow& b) {
                     return a.table.scenario < b.table.scenario;
                   });
  return out;
}

void WriteJunctionTables(const std::vector<JunctionStreamRow>& rows, const std::string& base_policy,
                         const std::filesystem::path& file) {
  std::string text =
      "scenario,junction,policy,rate,streams,objective_mean,objective_ci95,ttc_weighted_mean,"
      "ttc_weighted_ci95,throughput_mean,throughput_ci95,paired_streams,E_percent_mean,"
      "E_percent_ci95,B_percent_mean,B_percent_ci95\n";
  for (const JunctionTableRow& j : TabulateJunctions(rows, base_policy)) {
    const TableRow& t = j.table;
    text +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", t.scenario, j.junction,
                    t.policy, t.rate >= 0 ? Exact(t.rate) : std::string(), t.streams,
                    Exact(t.objective_mean), Exact(t.objective_ci95), Exact(t.ttc_mean),
                    Exact(t.ttc_ci95), Exact(t.throughput_mean), Exact(t.throughput_ci95), t.paired,
                    Exact(t.e_mean), Exact(t.e_ci95), Exact(t.b_mean), Exact(t.b_ci95));
  }
  WriteRenamed(file, text);
}

}  // namespace intman
