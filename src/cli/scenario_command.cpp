#include "cli/scenario_command.hpp"

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "demand/route_file.hpp"
#include "demand/stream_generator.hpp"
#include "network/grid_network.hpp"
#include "network/sumo_network.hpp"
#include "run/network_routes.hpp"
#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;

// A grid of more points than this is a typo in --seeds, not a plan.
constexpr size_t kMaxGridPoints = 10000;

struct GenerateOptions {
  std::string scenario = "default";
  std::string form = "vehicles";
  std::optional<std::string> rates;  // given but empty is an error, not "not given"
  std::optional<std::string> seeds;
  std::vector<std::string> sets;
  std::optional<std::string> grid_sizes, link_lengths;  // warehouse grids of the network dimension
  std::string out;
  bool quiet = false;
};

std::string Num(double v) { return fmt::format("{}", v); }

// Splits at commas that are not inside brackets, braces or quotes, so that a
// --set value may be a TOML array or table.
std::vector<std::string> SplitTopLevel(const std::string& text) {
  std::vector<std::string> items;
  std::string current;
  int depth = 0;
  char quote = 0;
  for (char ch : text) {
    if (quote) {
      if (ch == quote) quote = 0;
    } else if (ch == '"' || ch == '\'') {
      quote = ch;
    } else if (ch == '[' || ch == '{') {
      ++depth;
    } else if (ch == ']' || ch == '}') {
      --depth;
    } else if (ch == ',' && depth == 0) {
      items.push_back(current);
      current.clear();
      continue;
    }
    current += ch;
  }
  items.push_back(current);
  return items;
}

std::vector<double> ParseRates(const std::string& text) {
  std::vector<double> rates;
  for (const std::string& item : SplitTopLevel(text)) {
    double v = 0.0;
    auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (ec != std::errc() || ptr != item.data() + item.size() || item.empty() ||
        !std::isfinite(v) || v < 0)
      throw InputError(fmt::format(
          "--rates: '{}' is not a rate >= 0 [robots/lane/s] (expected e.g. 0.05,0.1,0.15)", item));
    if (std::find(rates.begin(), rates.end(), v) != rates.end())
      throw InputError(fmt::format("--rates: rate {} is given twice", Num(v)));
    rates.push_back(v);
  }
  return rates;
}

std::vector<uint64_t> ParseSeeds(const std::string& text) {
  auto parse = [](std::string_view s, const std::string& item) {
    uint64_t v = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || ptr != s.data() + s.size() || s.empty())
      throw InputError(fmt::format(
          "--seeds: '{}' is not a seed >= 0 or a range A-B (expected e.g. 1-10 or 1,5,9)", item));
    return v;
  };
  std::vector<uint64_t> seeds;
  std::set<uint64_t> seen;
  for (const std::string& item : SplitTopLevel(text)) {
    const size_t dash = item.find('-');
    uint64_t first = 0, last = 0;
    if (dash == std::string::npos) {
      first = last = parse(item, item);
    } else {
      first = parse(std::string_view(item).substr(0, dash), item);
      last = parse(std::string_view(item).substr(dash + 1), item);
      if (last < first) throw InputError(fmt::format("--seeds: range '{}' is empty", item));
    }
    if (last - first >= kMaxGridPoints)
      throw InputError(
          fmt::format("--seeds: range '{}' has more than {} seeds", item, kMaxGridPoints));
    for (uint64_t s = first;; ++s) {
      if (!seen.insert(s).second)
        throw InputError(fmt::format("--seeds: seed {} is given twice", s));
      seeds.push_back(s);
      if (s == last) break;
    }
  }
  return seeds;
}

// One --set KEY=V1[,V2...]: a grid dimension when it has several values.
struct SetDimension {
  std::string key;
  std::vector<std::string> values;
  // What names and the manifest show of each value (empty: the values).
  std::vector<std::string> labels;
  const std::string& Label(size_t i) const { return labels.empty() ? values[i] : labels[i]; }
};

std::vector<SetDimension> ParseSets(const std::vector<std::string>& sets) {
  std::vector<SetDimension> dims;
  for (const std::string& s : sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(fmt::format("--set: expected KEY=VALUE[,VALUE...], got '{}'", s));
    SetDimension d{s.substr(0, eq), SplitTopLevel(s.substr(eq + 1))};
    for (const auto& other : dims)
      if (other.key == d.key) throw InputError(fmt::format("--set {}: given twice", d.key));
    std::set<std::string> seen;
    for (const auto& v : d.values)
      if (!seen.insert(v).second)
        throw InputError(fmt::format("--set {}: value '{}' is given twice", d.key, v));
    dims.push_back(std::move(d));
  }
  return dims;
}

// A file-name-safe piece of a directory name.
std::string Sanitize(std::string_view text) {
  std::string out;
  for (char ch : text) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '.' || ch == '-' || ch == '+' || ch == '_';
    out += ok ? ch : '_';
  }
  if (out.empty() || out == "." || out == "..") out = "scenario";
  return out;
}

struct GridPoint {
  std::string name;
  std::optional<double> rate;
  std::optional<uint64_t> seed;
  std::vector<ScenarioOverride> overrides;
  ScenarioConfig config;
  // On a network of several junctions: its robots (vehicles form) and how
  // many it expects.
  std::shared_ptr<const PreparedNetwork> network;
  std::vector<TentativeRobot> robots;
  double expected_robots = 0.0;
};

// The mean specified arrival rate over the lanes and the arrival window [robots/lane/s].
double MeanSpecifiedRate(const ScenarioConfig& sc, const Geometry& geometry) {
  if (sc.traffic.mode == TrafficMode::kHomogeneous) return sc.traffic.rate_per_lane;
  double sum = 0.0;
  for (const auto& lane : geometry.lanes())
    sum += MeanRate(sc.traffic, lane.id, 0.0, sc.timing.duration_s);
  return geometry.lanes().empty() ? 0.0 : sum / static_cast<double>(geometry.lanes().size());
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) ThrowInputError(path.string(), "cannot write");
}

// What the options ask for: the demand form and the grid's dimensions.
struct GridRequest {
  DemandForm form = DemandForm::kVehicles;
  std::optional<std::vector<double>> rates;
  std::optional<std::vector<uint64_t>> seeds;
  std::vector<SetDimension> sets;
  size_t total = 1;  // grid points (capped just above kMaxGridPoints)
};

GridRequest ParseGridRequest(const GenerateOptions& o) {
  GridRequest g;
  try {
    g.form = ParseDemandForm(o.form);
  } catch (const InputError& e) {
    throw InputError(std::string("--form: ") + e.what());
  }
  if (o.rates) g.rates = ParseRates(*o.rates);
  if (o.seeds) g.seeds = ParseSeeds(*o.seeds);
  g.sets = ParseSets(o.sets);
  for (const auto& d : g.sets) {
    if (g.rates && (d.key == "traffic.mode" || d.key == "traffic.rate_per_lane"))
      throw InputError(
          fmt::format("--set {}: --rates already sets homogeneous traffic at each "
                      "rate; give one or the other",
                      d.key));
    if (g.seeds && d.key == "seed")
      throw InputError("--set seed: --seeds already sets the seed; give one or the other");
  }
  g.total = (g.rates ? g.rates->size() : 1) * (g.seeds ? g.seeds->size() : 1);
  for (const auto& d : g.sets) {
    g.total *= d.values.size();
    if (g.total > kMaxGridPoints) break;
  }
  return g;
}

// The n-th grid point's choices: a mixed-radix counter over (rate, seed, set
// dimensions...), the last fastest.
GridPoint GridPointChoices(const GridRequest& g, size_t n) {
  std::vector<size_t> index(g.sets.size(), 0);
  size_t rest = n;
  for (size_t d = g.sets.size(); d-- > 0;) {
    index[d] = rest % g.sets[d].values.size();
    rest /= g.sets[d].values.size();
  }
  GridPoint p;
  const size_t n_seeds = g.seeds ? g.seeds->size() : 1;
  if (g.seeds) p.seed = (*g.seeds)[rest % n_seeds];
  if (g.rates) p.rate = (*g.rates)[rest / n_seeds];
  for (size_t d = 0; d < g.sets.size(); ++d)
    p.overrides.push_back({g.sets[d].key, g.sets[d].values[index[d]]});
  return p;
}

// The point's directory name: the scenario's, then each varying choice.
std::string GridPointName(const GridRequest& g, const GridPoint& p, const ScenarioConfig& sc) {
  std::string name = Sanitize(sc.name);
  if (p.rate) name += "_rate" + Num(*p.rate);
  if (p.seed) name += fmt::format("_seed{}", *p.seed);
  for (size_t d = 0; d < g.sets.size(); ++d) {
    if (g.sets[d].values.size() < 2 || g.sets[d].key == "name") continue;
    const std::string& key = g.sets[d].key;
    const size_t i = static_cast<size_t>(
        std::find(g.sets[d].values.begin(), g.sets[d].values.end(), p.overrides[d].value) -
        g.sets[d].values.begin());
    name += "_" + Sanitize(key.substr(key.rfind('.') + 1)) + "-" + Sanitize(g.sets[d].Label(i));
  }
  return name;
}

// A scenario whose robots come from a route file has one demand: refuse a
// grid that varies it.
void CheckRoutesDemandFixed(const GridRequest& g, const GridPoint& p, const ScenarioConfig& sc) {
  if (sc.routes.empty()) return;
  const bool demand_varies =
      p.rate || p.seed || std::any_of(g.sets.begin(), g.sets.end(), [](const SetDimension& d) {
        return d.key.starts_with("traffic.") || d.key.starts_with("robots.") ||
               d.key == "traffic" || d.key == "robots" || d.key == "seed" ||
               d.key == "parameter_mode";
      });
  if (demand_varies)
    throw InputError(
        fmt::format("{}: routes: the robots come from '{}', which --rates, --seeds and --set of "
                    "traffic, robots, seed or parameter_mode do not change; use a scenario without "
                    "routes",
                    sc.source_path, sc.routes));
}

// The n-th grid point's scenario, validated against its network and lanes.
GridPoint MakeGridPoint(const GridRequest& g, const ScenarioConfig& base, size_t n,
                        NetworkCache& networks) {
  GridPoint p = GridPointChoices(g, n);
  ScenarioConfig sc = p.overrides.empty() ? base : ApplyOverrides(base, p.overrides);
  const std::string name = GridPointName(g, p, sc);
  if (p.rate) {
    sc.traffic.mode = TrafficMode::kHomogeneous;
    sc.traffic.rate_per_lane = *p.rate;
  }
  if (p.seed) sc.seed = *p.seed;
  CheckRoutesDemandFixed(g, p, sc);
  sc.name = name;
  if (p.rate || p.seed) sc.source_path += fmt::format(" (grid point {})", name);
  sc.Validate();
  const auto network = networks.Get(sc, /*several_junctions=*/true);
  for (const SumoIntersection& j : network->network.junctions) CheckScenarioLanes(sc, j.geometry);
  if (network->several_junctions()) {
    if (g.form != DemandForm::kVehicles)
      throw InputError(fmt::format(
          "--form {}: {} has {} managed junctions; a network's robots are written as vehicles on "
          "their routes (--form vehicles)",
          to_string(g.form), network->net_file, network->network.junctions.size()));
    p.network = network;
    CheckEntryRatesApply(sc, *network);
    p.robots = sc.routes.empty() ? NetworkStream(sc, network->network, network->links, sc.seed,
                                                 &p.expected_robots)
                                 : LoadStream(sc, network->network);
    if (!sc.routes.empty()) p.expected_robots = static_cast<double>(p.robots.size());
  } else {
    CheckEntryRatesApply(sc, *network);
    const SumoIntersection& net = network->network.junctions.front();
    if (sc.routes.empty()) CheckStreamSize(sc, net.geometry, sc.seed);
    if (!sc.routes.empty() && g.form == DemandForm::kVehicles)
      (void)ReadVehicleRouteFile(sc.routes, net, sc);
  }
  p.name = name;
  p.config = std::move(sc);
  return p;
}

// --grid-sizes and --link-lengths: warehouse grids (`intman network grid`)
// built in a scratch directory of our own, removed when done (each scenario
// directory keeps its copy), as a dimension of the grid over `network`.
class GridNetworks {
 public:
  // Parses and checks the options; builds nothing yet.
  GridNetworks(const GenerateOptions& o, const GridRequest& g) {
    if (!o.grid_sizes && !o.link_lengths) return;
    for (const SetDimension& d : g.sets)
      if (d.key == "network")
        throw InputError("--set network: --grid-sizes and --link-lengths give the networks");
    for (const auto& [columns, rows] : Sizes(o.grid_sizes.value_or("3x3")))
      for (const double link : Lengths(o.link_lengths.value_or("14"))) {
        GridNetworkSpec spec;
        spec.columns = columns;
        spec.rows = rows;
        spec.link_length_m = link;
        try {
          CheckGridNetworkSpec(spec);
        } catch (const InputError& e) {
          throw InputError(fmt::format("--grid-sizes {}x{} --link-lengths {}: {}", columns, rows,
                                       Num(link), e.what()));
        }
        specs_.push_back(spec);
        dimension_.labels.push_back(fmt::format("grid{}x{}-link{}", columns, rows, Num(link)));
      }
    dimension_.key = "network";
    dimension_.values = dimension_.labels;  // the networks' paths once built
  }
  GridNetworks(const GridNetworks&) = delete;
  GridNetworks& operator=(const GridNetworks&) = delete;

  // Builds every network (netgenerate, netconvert) in the scratch directory.
  void Build(const volatile std::sig_atomic_t* interrupted) {
    if (specs_.empty()) return;
    char pattern[] = "/tmp/intman-grids-XXXXXX";
    if (::mkdtemp(pattern) == nullptr)
      throw InputError("--grid-sizes: cannot make a scratch directory in /tmp");
    scratch_.path = pattern;
    for (size_t i = 0; i < specs_.size(); ++i) {
      const std::string& label = dimension_.labels[i];
      const fs::path at = scratch_.path / label;
      fs::create_directories(at);
      WriteGridNetwork(specs_[i], at, label, interrupted);
      dimension_.values[i] = (at / (label + ".net.xml")).string();
    }
  }
  size_t size() const { return specs_.size(); }
  // Adds the built networks to the grid's dimensions.
  void AddTo(GridRequest& g) const {
    if (dimension_.values.empty()) return;
    g.sets.push_back(dimension_);
    g.total *= dimension_.values.size();
  }

 private:
  static std::vector<std::pair<int, int>> Sizes(const std::string& text) {
    std::vector<std::pair<int, int>> out;
    for (const std::string& item : SplitTopLevel(text)) {
      int c = 0, r = 0;
      const size_t x = item.find('x');
      const auto number = [&](std::string_view t, int& v) {
        auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        return ec == std::errc() && end == t.data() + t.size() && v >= 1;
      };
      if (x == std::string::npos || !number(std::string_view(item).substr(0, x), c) ||
          !number(std::string_view(item).substr(x + 1), r))
        throw InputError(
            fmt::format("--grid-sizes: '{}' is not COLUMNSxROWS (expected e.g. 3x3,4x2)", item));
      if (std::find(out.begin(), out.end(), std::make_pair(c, r)) != out.end())
        throw InputError(fmt::format("--grid-sizes: {} is given twice", item));
      out.emplace_back(c, r);
    }
    return out;
  }
  static std::vector<double> Lengths(const std::string& text) {
    std::vector<double> out;
    for (const std::string& item : SplitTopLevel(text)) {
      double v = 0.0;
      auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
      if (item.empty() || ec != std::errc() || end != item.data() + item.size() ||
          !std::isfinite(v) || v <= 0)
        throw InputError(fmt::format(
            "--link-lengths: '{}' is not a length > 0 [m] (expected e.g. 14,20)", item));
      if (std::find(out.begin(), out.end(), v) != out.end())
        throw InputError(fmt::format("--link-lengths: {} is given twice", item));
      out.push_back(v);
    }
    return out;
  }
  // Removed with everything in it when the command ends, however it ends.
  struct Scratch {
    fs::path path;
    ~Scratch() {
      std::error_code ignored;
      if (!path.empty()) fs::remove_all(path, ignored);  // made by mkdtemp: ours alone
    }
  };
  std::vector<GridNetworkSpec> specs_;
  SetDimension dimension_;
  Scratch scratch_;
};

// manifest.csv and manifest.json, row by row.
class Manifest {
 public:
  Manifest(const GridRequest& g, std::string base_scenario)
      : form_(to_string(g.form)), base_scenario_(std::move(base_scenario)), sets_(g.sets) {
    std::vector<std::string> header = {"name",         "path", "base_scenario", "form",
                                       "traffic_mode", "rate", "seed"};
    for (const auto& d : g.sets) header.push_back(d.key);
    for (const char* h : {"robots", "expected_robots", "duration_s"}) header.push_back(h);
    csv_ = fmt::format("{}\n", fmt::join(header, ","));
  }

  void Add(const GridPoint& p, double rate, const ScenarioDirectoryInfo& info, bool vehicles) {
    const ScenarioConfig& sc = p.config;
    nlohmann::ordered_json rec;
    rec["name"] = p.name;
    rec["path"] = p.name;
    rec["base_scenario"] = base_scenario_;
    rec["form"] = form_;
    rec["traffic_mode"] = std::string(to_string(sc.traffic.mode));
    rec["rate"] = rate;
    rec["seed"] = sc.seed;
    std::vector<std::string> row = {CsvField(p.name),
                                    CsvField(p.name),
                                    CsvField(base_scenario_),
                                    form_,
                                    std::string(to_string(sc.traffic.mode)),
                                    Num(rate),
                                    std::to_string(sc.seed)};
    for (size_t d = 0; d < p.overrides.size(); ++d) {
      const SetDimension& dim = sets_[d];
      const size_t i = static_cast<size_t>(
          std::find(dim.values.begin(), dim.values.end(), p.overrides[d].value) -
          dim.values.begin());
      rec[dim.key] = dim.Label(i);
      row.push_back(CsvField(dim.Label(i)));
    }
    // SUMO draws the robots of the flows form itself: none are known here.
    if (vehicles) {
      rec["robots"] = info.robots;
      row.push_back(std::to_string(info.robots));
    } else {
      rec["robots"] = nullptr;
      row.emplace_back();
    }
    rec["expected_robots"] = info.expected_robots;
    rec["duration_s"] = sc.timing.duration_s;
    row.push_back(Num(info.expected_robots));
    row.push_back(Num(sc.timing.duration_s));
    csv_ += fmt::format("{}\n", fmt::join(row, ","));
    records_.push_back(std::move(rec));
  }

  void Write(const OutputDirectory& grid) const {
    WriteFile(grid.File("manifest.csv"), csv_);
    WriteFile(grid.File("manifest.json"), records_.dump(2) + "\n");
  }

 private:
  std::string form_, base_scenario_;
  std::vector<SetDimension> sets_;
  std::string csv_;
  nlohmann::ordered_json records_ = nlohmann::ordered_json::array();
};

int Generate(const GenerateOptions& o, const volatile std::sig_atomic_t* interrupted) {
  GridRequest g = ParseGridRequest(o);
  const ScenarioConfig base = LoadScenario(ResolveScenarioPath(o.scenario));
  // The networks are a dimension: counted before they are built, added after.
  GridNetworks grid_networks(o, g);
  if (g.total * std::max<size_t>(1, grid_networks.size()) > kMaxGridPoints)
    throw InputError(fmt::format("the grid has more than {} points; split it", kMaxGridPoints));
  grid_networks.Build(interrupted);
  grid_networks.AddTo(g);
  if (g.total > kMaxGridPoints)
    throw InputError(fmt::format("the grid has more than {} points; split it", kMaxGridPoints));

  // Every grid point's scenario, checked before anything is written: the
  // overrides, the values, the network and its lanes.
  std::vector<GridPoint> points;
  NetworkCache networks(interrupted);
  std::set<std::string> names;
  for (size_t n = 0; n < g.total; ++n) {
    ThrowIfInterrupted(interrupted);  // a large grid takes a while to check
    GridPoint p = MakeGridPoint(g, base, n, networks);
    if (!names.insert(p.name).second)
      throw InputError(fmt::format("two grid points are both named '{}'", p.name));
    points.push_back(std::move(p));
  }

  // Replaces an earlier grid only, never a directory that is something else.
  OutputDirectory grid(o.out, OutputKind::kScenarioGrid);
  Manifest manifest(g, o.scenario);
  const bool vehicles = g.form == DemandForm::kVehicles;
  for (size_t i = 0; i < points.size(); ++i) {
    ThrowIfInterrupted(interrupted);  // the staging directory goes with the grid
    const GridPoint& p = points[i];
    const ScenarioConfig& sc = p.config;
    const ScenarioDirectoryInfo info =
        p.network ? WriteNetworkScenarioDirectory(grid.File(p.name), sc, p.network->network,
                                                  p.robots, p.expected_robots)
                  : WriteScenarioDirectory(grid.File(p.name), sc, g.form);
    // A network's: the mean over its entry lanes.
    const double rate =
        p.network
            ? p.expected_robots /
                  (static_cast<double>(EntryPaths(p.network->network, p.network->links).size()) *
                   sc.timing.duration_s)
            : MeanSpecifiedRate(sc, networks.Get(sc)->network.junctions.front().geometry);
    manifest.Add(p, rate, info, vehicles);
    if (!o.quiet)
      std::cerr << fmt::format(
          "intman: [{}/{}] {}: {}\n", i + 1, points.size(), p.name,
          vehicles ? fmt::format("{} robots", info.robots)
                   : fmt::format("{:.0f} robots expected (SUMO flows)", info.expected_robots));
  }
  manifest.Write(grid);
  grid.Commit();
  std::cout << fmt::format(
      "{} scenario director{} ({} form) and manifest.csv, manifest.json -> {}\n", points.size(),
      points.size() == 1 ? "y" : "ies", to_string(g.form), grid.target().string());
  return 0;
}

}  // namespace

ScenarioCommand AddScenarioCommand(CLI::App& app, const volatile std::sig_atomic_t* interrupted) {
  auto o = std::make_shared<GenerateOptions>();
  CLI::App* scenario = app.add_subcommand("scenario", "Write SUMO scenario directories");
  scenario->require_subcommand(1);
  CLI::App* generate = scenario->add_subcommand(
      "generate",
      "Write one self-contained SUMO scenario directory (network, robots.rou.xml, "
      "scenario.sumocfg, scenario.toml) per grid point of rates x seeds x --set values, and "
      "manifest.csv / manifest.json");
  generate
      ->add_option("--scenario", o->scenario,
                   "Base scenario: preset name (default, sim-1 ... sim-9, lab, long-approach, "
                   "grid3x3, grid3x3-heterogeneous, grid3x3-hotspot, grid3x3-staggered), "
                   "TOML file or scenario "
                   "directory")
      ->capture_default_str();
  generate
      ->add_option("--form", o->form,
                   "Demand form: vehicles (explicit, every backend) or flows (SUMO-native "
                   "Poisson flows, sumo backend only)")
      ->capture_default_str();
  generate->add_option("--rates", o->rates,
                       "Homogeneous rates of the grid, e.g. 0.05,0.1 [robots/lane/s]");
  generate->add_option("--seeds", o->seeds, "Seeds of the grid, e.g. 1-10 or 1,5,9");
  generate
      ->add_option("--set", o->sets,
                   "Override a scenario key, e.g. timing.plan_step_s=0.1,1.0 or "
                   "traffic.mode=burst; several values make a grid dimension (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  generate->add_option("--grid-sizes", o->grid_sizes,
                       "Warehouse grids of the paper's junction (intman network grid) as a "
                       "dimension of the grid, COLUMNSxROWS, e.g. 3x3,4x2 (default with "
                       "--link-lengths: 3x3)");
  generate->add_option(
      "--link-lengths", o->link_lengths,
      "Link lengths of those grids, e.g. 14,20 [m] (default with --grid-sizes: 14)");
  generate->add_option("--out", o->out, "Grid directory to write (an earlier grid is replaced)")
      ->required();
  generate->add_flag("--quiet", o->quiet, "No progress lines");
  return {scenario,
          [o, generate, interrupted] { return *generate ? Generate(*o, interrupted) : 2; }};
}

}  // namespace intman
