#include "compare/compare_jobs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "intman/policy_registry.hpp"
#include "run/world_registry.hpp"
#include "scenario/baseline_policies.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

template <class T>
void RefuseRepeats(const std::vector<T>& items, const char* option) {
  std::set<T> seen;
  for (const T& i : items)
    if (!seen.insert(i).second) throw InputError(fmt::format("{}: {} is listed twice", option, i));
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

template <class T>
T Number(const std::string& text) {
  T v{};
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw std::invalid_argument("'" + text + "' is not a number");
  return v;
}

// Shortest text that reads back to the same double ("0.15", not "0.15000000000000002").
std::string Exact(double v) { return fmt::format("{}", v); }

// A whole number of compare.json within [lo, hi]; nlohmann's get<int> would
// cast 1e10 or 2.5 silently (undefined for the first).
long WholeNumber(const nlohmann::json& j, const char* key, long lo, long hi) {
  const nlohmann::json& v = j.at(key);
  if (v.is_number_unsigned()) {
    const auto n = v.get<unsigned long long>();
    if (n <= static_cast<unsigned long long>(hi) && static_cast<long long>(n) >= lo)
      return static_cast<long>(n);
  } else if (v.is_number_integer()) {
    const auto n = v.get<long long>();
    if (n >= lo && n <= hi) return static_cast<long>(n);
  }
  throw std::invalid_argument(key);
}

}  // namespace

uint64_t ParseSeedOption(const std::string& text, const char* option) {
  uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw InputError(fmt::format("{}: '{}' is not a seed (an integer from 0 to {})", option, text,
                                 std::numeric_limits<uint64_t>::max()));
  return v;
}

std::string SeedRangeProblem(uint64_t first_seed, long streams) {
  const uint64_t last_first =
      std::numeric_limits<uint64_t>::max() - static_cast<uint64_t>(std::max(streams, 1L) - 1);
  if (first_seed <= last_first) return "";
  return fmt::format(
      "--first-seed {} with --streams {}: stream i has seed first seed + i, which passes the "
      "largest seed {} (at most {} with {} streams)",
      first_seed, streams, std::numeric_limits<uint64_t>::max(), last_first, streams);
}

std::vector<std::string> ExpandScenarioManifests(const std::vector<std::string>& scenarios) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  for (const std::string& s : scenarios) {
    fs::path manifest;
    std::error_code ec;  // a name the file system refuses (too long, a loop) is no manifest
    if (fs::is_regular_file(s, ec) && fs::path(s).filename() == "manifest.json")
      manifest = s;
    else if (fs::is_directory(s, ec) && !fs::exists(fs::path(s) / "scenario.toml", ec) &&
             fs::is_regular_file(fs::path(s) / "manifest.json", ec))
      manifest = fs::path(s) / "manifest.json";
    if (manifest.empty()) {
      out.push_back(s);
      continue;
    }
    nlohmann::json records;
    try {
      std::ifstream in(manifest);
      records = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(fmt::format("{}: not a manifest of intman scenario generate: {}",
                                   manifest.string(), e.what()));
    }
    if (!records.is_array() || records.empty())
      throw InputError(fmt::format(
          "{}: not a manifest of intman scenario generate (an array of its scenario directories)",
          manifest.string()));
    for (size_t i = 0; i < records.size(); ++i) {
      const nlohmann::json& r = records[i];
      if (!r.is_object() || !r.contains("path") || !r["path"].is_string())
        throw InputError(fmt::format("{}: entry {} has no \"path\" of a scenario directory",
                                     manifest.string(), i + 1));
      const fs::path dir = manifest.parent_path() / r["path"].get<std::string>();
      if (!fs::is_regular_file(dir / "scenario.toml", ec))
        throw InputError(fmt::format("{}: entry {}: {} holds no scenario.toml", manifest.string(),
                                     i + 1, dir.string()));
      out.push_back(dir.lexically_normal().string());
    }
  }
  return out;
}

std::string RegistrySpecText(std::string policy) {
  std::replace(policy.begin(), policy.end(), ';', ',');
  return policy;
}

const WorldRegistry& CompareSettings::Worlds() const {
  if (!worlds) throw std::logic_error("CompareSettings::worlds is not set");
  return *worlds;
}

void CompareSettings::Validate() const {
  if (scenarios.empty()) throw InputError("--scenario: give at least one scenario");
  if (policies.empty()) throw InputError("--policies: give at least one policy");
  RefuseRepeats(scenarios, "--scenario");
  RefuseRepeats(policies, "--policies");
  RefuseRepeats(rates, "--rates");
  for (const std::string& s : scenarios)
    if (s.empty() || s.find_first_of(",\n\"") != std::string::npos)
      throw InputError(fmt::format("--scenario '{}': a scenario name with no comma or quote", s));
  const PolicyRegistry registry = BuiltinPolicies();
  for (const std::string& p : policies) {
    if (p.find_first_of("\n\"") != std::string::npos)
      throw InputError(fmt::format("--policies '{}': a policy with no quote", p));
    if (Worlds().IsWorldDriven(p)) {
      if (auto why = Worlds().WorldDrivenProblem(p, backend))
        throw InputError("--policies " + *why);
      continue;
    }
    if (auto why = PolicyProblem(RegistrySpecText(p))) throw InputError("--policies: " + *why);
    try {
      const PolicySpec spec = PolicySpec::Parse(RegistrySpecText(p));
      // A learned policy without file= takes each scenario's policy_file: it
      // is made per scenario when the comparison directory is prepared.
      if (registry.Find(spec.name)->needs_file && !spec.parameters.count("file")) continue;
      registry.MakeStrategy(spec, {first_seed, {}});  // refuses bad parameter values
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("--policies: ") + e.what());
    } catch (const InputError& e) {  // a plug-in's (a Python policy's): kept nested, for its cause
      std::throw_with_nested(InputError(std::string("--policies: ") + e.what()));
    }
  }
  for (const double r : rates)
    if (!(std::isfinite(r) && r >= 0))
      throw InputError(fmt::format("--rates: {} is not a rate >= 0", r));
  if (streams < 1) throw InputError(fmt::format("--streams {}: at least 1", streams));
  if (streams > kMaxStreams)
    throw InputError(fmt::format("--streams {}: at most {}", streams, kMaxStreams));
  // Before PlanJobs lists them: a comparison of 10^7 streams is refused, not
  // run out of memory.
  const double jobs = static_cast<double>(scenarios.size()) *
                      static_cast<double>(std::max<size_t>(rates.size(), 1)) *
                      static_cast<double>(policies.size()) * streams;
  if (jobs > static_cast<double>(kMaxJobs))
    throw InputError(fmt::format(
        "--streams {}: {} scenarios x {} rates x {} policies x {} streams is {:.0f} streams; at "
        "most {} in one comparison (shard it into comparisons of its scenarios or rates)",
        streams, scenarios.size(), std::max<size_t>(rates.size(), 1), policies.size(), streams,
        jobs, kMaxJobs));
  if (const std::string why = SeedRangeProblem(first_seed, streams); !why.empty())
    throw InputError(why);
  if (auto why = Worlds().BatchProblem(backend)) throw InputError(*why);
  if (shard_count < 1 || shard_index < 1 || shard_index > shard_count)
    throw InputError(fmt::format("--shard {}/{}: K/N with 1 <= K <= N", shard_index, shard_count));
  bool base_listed = false;
  for (const std::string& p : policies) base_listed |= p == base_policy;
  if (!base_listed)
    throw InputError(fmt::format("--base {}: not among --policies (E(p) and B(p) need its streams)",
                                 base_policy));
}

nlohmann::json CompareSettings::ToJson() const {
  nlohmann::json j = {{"program", "intman compare"}, {"scenarios", scenarios},
                      {"policies", policies},        {"rates", rates},
                      {"streams", streams},          {"first_seed", first_seed},
                      {"backend", backend},          {"base_policy", base_policy}};
  if (shard_count > 1) j["shard"] = fmt::format("{}/{}", shard_index, shard_count);
  return j;
}

CompareSettings CompareSettings::FromJson(const nlohmann::json& j, const std::string& file,
                                          const WorldRegistry& worlds) {
  CompareSettings s;
  s.worlds = &worlds;
  try {
    if (j.at("program").get<std::string>() != "intman compare") throw std::invalid_argument("");
    s.scenarios = j.at("scenarios").get<std::vector<std::string>>();
    s.policies = j.at("policies").get<std::vector<std::string>>();
    s.rates = j.at("rates").get<std::vector<double>>();
    s.streams = static_cast<int>(WholeNumber(j, "streams", 1, kMaxStreams));
    if (!j.at("first_seed").is_number_unsigned()) throw std::invalid_argument("first_seed");
    s.first_seed = j.at("first_seed").get<uint64_t>();
    s.backend = j.at("backend").get<std::string>();
    s.base_policy = j.at("base_policy").get<std::string>();
    if (j.contains("shard")) {
      const std::string shard = j["shard"].get<std::string>();
      const size_t slash = shard.find('/');
      if (slash == std::string::npos) throw std::invalid_argument("");
      s.shard_index = Number<int>(shard.substr(0, slash));
      s.shard_count = Number<int>(shard.substr(slash + 1));
    }
  } catch (const std::exception&) {
    throw InputError(fmt::format("{}: not the settings of intman compare", file));
  }
  try {
    s.Validate();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: not the settings of intman compare ({})", file, e.what()));
  }
  return s;
}

std::string CompareJob::Command(const std::string& backend) const {
  return fmt::format("intman run --scenario {} --policy {} --backend {}{} --seed {} --out OUT",
                     scenario, RegistrySpecText(policy), backend,
                     rate >= 0 ? " --rate " + Exact(rate) : std::string(), seed);
}

std::vector<CompareJob> PlanJobs(const CompareSettings& s) {
  std::vector<CompareJob> jobs;
  const std::vector<double> rates = s.rates.empty() ? std::vector<double>{-1.0} : s.rates;
  for (const std::string& scenario : s.scenarios)
    for (const double rate : rates)
      for (int i = 0; i < s.streams; ++i)
        for (const std::string& policy : s.policies) {
          CompareJob j;
          j.index = static_cast<long>(jobs.size());
          j.scenario = scenario;
          j.policy = policy;
          j.rate = rate;
          j.stream = i;
          j.seed = s.first_seed + static_cast<uint64_t>(i);
          jobs.push_back(j);
        }
  return jobs;
}

StreamRow StreamRow::Of(const CompareJob& job) {
  StreamRow r;
  r.index = job.index;
  r.scenario = job.scenario;
  r.policy = job.policy;
  r.rate = job.rate;
  r.stream = job.stream;
  r.seed = job.seed;
  return r;
}

std::string DoubledQuoted(const std::string& text, char quote) {
  std::string q(1, quote);
  for (const char c : text) {
    if (c == quote) q += quote;
    q += c;
  }
  return q + quote;
}

std::string StreamRow::CsvHeader() {
  return "index,scenario,policy,rate,stream,seed,status,objective,ttc_weighted,throughput,"
         "counted_robots,counted_exited,robots_admitted,completed,monitor_violations,"
         "check_violations,world_collisions,solver_failures";
}

std::string StreamRow::ToCsv() const {
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}", index, scenario,
                     policy, rate >= 0 ? Exact(rate) : std::string(), stream, seed, status,
                     Exact(objective), Exact(ttc_weighted), Exact(throughput), counted_robots,
                     counted_exited, robots_admitted, completed ? 1 : 0, monitor_violations,
                     check_violations, world_collisions, solver_failures);
}

StreamRow StreamRow::FromCsv(const std::string& line) {
  const std::vector<std::string> f = Split(line);
  if (f.size() != 18) throw std::invalid_argument(fmt::format("{} fields, not 18", f.size()));
  StreamRow r;
  r.index = Number<long>(f[0]);
  r.scenario = f[1];
  r.policy = f[2];
  r.rate = f[3].empty() ? -1.0 : Number<double>(f[3]);
  r.stream = Number<int>(f[4]);
  r.seed = Number<uint64_t>(f[5]);
  r.status = f[6];
  r.objective = Number<double>(f[7]);
  r.ttc_weighted = Number<double>(f[8]);
  r.throughput = Number<double>(f[9]);
  r.counted_robots = Number<int>(f[10]);
  r.counted_exited = Number<int>(f[11]);
  r.robots_admitted = Number<int>(f[12]);
  r.completed = Number<int>(f[13]) != 0;
  r.monitor_violations = Number<long>(f[14]);
  r.check_violations = Number<long>(f[15]);
  r.world_collisions = Number<long>(f[16]);
  r.solver_failures = Number<long>(f[17]);
  return r;
}

std::string JunctionStreamRow::CsvHeader() {
  return "index,scenario,policy,rate,stream,seed,junction,objective,ttc_weighted,throughput,"
         "counted_robots,counted_exited";
}

std::string JunctionStreamRow::ToCsv() const {
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}", index, scenario, policy,
                     rate >= 0 ? Exact(rate) : std::string(), stream, seed, junction,
                     Exact(objective), Exact(ttc_weighted), Exact(throughput), counted_robots,
                     counted_exited);
}

JunctionStreamRow JunctionStreamRow::FromCsv(const std::string& line) {
  const std::vector<std::string> f = Split(line);
  if (f.size() != 12) throw std::invalid_argument(fmt::format("{} fields, not 12", f.size()));
  JunctionStreamRow r;
  r.index = Number<long>(f[0]);
  r.scenario = f[1];
  r.policy = f[2];
  r.rate = f[3].empty() ? -1.0 : Number<double>(f[3]);
  r.stream = Number<int>(f[4]);
  r.seed = Number<uint64_t>(f[5]);
  r.junction = f[6];
  r.objective = Number<double>(f[7]);
  r.ttc_weighted = Number<double>(f[8]);
  r.throughput = Number<double>(f[9]);
  r.counted_robots = Number<int>(f[10]);
  r.counted_exited = Number<int>(f[11]);
  return r;
}

std::string StreamTimings::CsvHeader() {
  return "index,wall_s,phases,precedence_mean_s,precedence_max_s,solve_s";
}

std::string StreamTimings::ToCsv() const {
  return fmt::format("{},{:.6f},{},{:.9f},{:.9f},{:.6f}", index, wall_s, phases, precedence_mean_s,
                     precedence_max_s, solve_s);
}

}  // namespace intman
