#include "scenario/fault_spec.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "scenario/fault_toml.hpp"
#include "util/input_error.hpp"

namespace intman {

std::string_view to_string(FaultKind kind) {
  switch (kind) {
    case FaultKind::kStall:
      return "stall";
    case FaultKind::kLag:
      return "lag";
    case FaultKind::kClosure:
      return "closure";
    case FaultKind::kRandom:
      return "random";
  }
  return "?";
}

std::string FaultSpec::Field(std::string_view key) const {
  return fmt::format("faults[{}].{}", index, key);
}

bool FaultSpec::SameFault(const FaultSpec& o) const {
  return kind == o.kind && target == o.target && at_s == o.at_s && at_m == o.at_m &&
         duration_s == o.duration_s && fraction == o.fraction && lanes == o.lanes &&
         lane == o.lane && from_m == o.from_m && to_m == o.to_m && start_s == o.start_s &&
         end_s == o.end_s && announce_s == o.announce_s && stall_rate == o.stall_rate &&
         stall_duration_s == o.stall_duration_s && lag_rate == o.lag_rate &&
         lag_duration_s == o.lag_duration_s && lag_fraction == o.lag_fraction;
}

bool FaultList::operator==(const FaultList& o) const {
  return seed == o.seed && faults.size() == o.faults.size() &&
         std::equal(faults.begin(), faults.end(), o.faults.begin(),
                    [](const FaultSpec& a, const FaultSpec& b) { return a.SameFault(b); });
}

namespace {

// One [[faults]] table read: every error names the source, the line and
// faults[I].KEY.
class FaultReader {
 public:
  FaultReader(const toml::table& t, FaultSpec& f, bool report_lines)
      : t_(t), f_(f), report_lines_(report_lines) {}

  [[noreturn]] void Fail(const toml::node* where, std::string_view key,
                         const std::string& problem) const {
    const int line = where && report_lines_ ? static_cast<int>(where->source().begin.line) : 0;
    const std::string file = line > 0 ? fmt::format("{}:{}", f_.source, line) : f_.source;
    ThrowInputError(file, fmt::format("{}: {}", f_.Field(key), problem));
  }
  void Keys(std::initializer_list<std::string_view> known) const {
    for (auto&& [key, node] : t_)
      if (key.str() != "kind" && std::find(known.begin(), known.end(), key.str()) == known.end())
        Fail(&node, key.str(),
             fmt::format("unknown key for a {} fault (known keys: kind, {})", to_string(f_.kind),
                         fmt::join(known, ", ")));
  }
  const toml::node* Get(std::string_view key) const { return t_.get(key); }
  std::optional<double> Number(std::string_view key) const {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    double v = 0.0;
    if (n->is_floating_point()) {
      v = n->as_floating_point()->get();
    } else if (n->is_integer()) {
      v = static_cast<double>(n->as_integer()->get());
    } else {
      Fail(n, key, "expected a number");
    }
    if (!std::isfinite(v)) Fail(n, key, fmt::format("must be a finite number, got {}", v));
    return v;
  }
  std::optional<double> NonNegative(std::string_view key) const {
    auto v = Number(key);
    if (v && *v < 0) Fail(Get(key), key, fmt::format("must be >= 0, got {}", *v));
    return v;
  }
  std::optional<double> Positive(std::string_view key) const {
    auto v = Number(key);
    if (v && !(*v > 0)) Fail(Get(key), key, fmt::format("must be > 0, got {}", *v));
    return v;
  }
  std::optional<int> Integer(std::string_view key, int min) const {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) Fail(n, key, "expected an integer");
    const int64_t v = n->as_integer()->get();
    if (v < min || v > std::numeric_limits<int>::max())
      Fail(n, key, fmt::format("must be an integer >= {}, got {}", min, v));
    return static_cast<int>(v);
  }
  // A fraction of (0, 1].
  void Fraction(std::string_view key, double v) const {
    if (!(v > 0 && v <= 1)) Fail(Get(key), key, fmt::format("must be in (0, 1], got {}", v));
  }
  // [lo, hi] with 0 < lo <= hi (and hi <= 1 for a fraction).
  void Range(std::string_view key, std::vector<double>& out, bool fraction) const {
    const toml::node* n = Get(key);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number())
      Fail(n, key, "expected [lo, hi], two numbers");
    out = {(*a)[0].value_or(0.0), (*a)[1].value_or(0.0)};
    if (!(out[0] > 0 && out[0] <= out[1] && std::isfinite(out[1])))
      Fail(n, key, fmt::format("must have 0 < lo <= hi, got [{}, {}]", out[0], out[1]));
    if (fraction && out[1] > 1) Fail(n, key, fmt::format("must be in (0, 1], got {}", out[1]));
  }

  void Robot();
  void Closure();
  void Random();
  void Interval();

 private:
  const toml::table& t_;
  FaultSpec& f_;
  bool report_lines_;
};

// Stall and lag: whose, when, how long (and how much).
void FaultReader::Robot() {
  if (f_.kind == FaultKind::kLag)
    Keys({"robot", "lane", "nth", "at_s", "at_m", "duration_s", "fraction"});
  else
    Keys({"robot", "lane", "nth", "lab_robot", "at_s", "at_m", "duration_s"});
  f_.target.robot = Integer("robot", 0);
  f_.target.lane = Integer("lane", 1);
  if (auto n = Integer("nth", 1)) {
    if (!f_.target.lane) Fail(Get("nth"), "nth", "needs lane (the nth robot to reach it)");
    f_.target.nth = *n;
  }
  f_.target.lab_robot = Integer("lab_robot", 1);
  const int whose = static_cast<int>(f_.target.robot.has_value()) +
                    static_cast<int>(f_.target.lane.has_value()) +
                    static_cast<int>(f_.target.lab_robot.has_value());
  if (whose != 1)
    Fail(Get(f_.target.lab_robot ? "lab_robot" : "lane"),
         f_.target.lab_robot ? "lab_robot"
         : f_.target.robot   ? "lane"
                             : "robot",
         f_.kind == FaultKind::kLag
             ? "a lag needs exactly one of robot (an id) and lane (with nth)"
             : "a stall needs exactly one of robot (an id), lane (with nth) and lab_robot");
  f_.at_s = NonNegative("at_s");
  f_.at_m = Number("at_m");
  if (f_.at_s && f_.at_m) Fail(Get("at_m"), "at_m", "give at_s or at_m, not both");
  if (f_.target.lab_robot && !f_.at_s)
    Fail(Get("lab_robot"), "at_s", "a stall of a lab robot needs at_s (it may be anywhere)");
  f_.duration_s = Positive("duration_s");
  if (f_.kind == FaultKind::kLag) {
    const toml::node* n = Get("fraction");
    if (!n) Fail(nullptr, "fraction", "a lag needs a fraction in (0, 1]");
    f_.fraction = *Number("fraction");
    Fraction("fraction", f_.fraction);
  }
}

// start_s, end_s of a closure or a random fault.
void FaultReader::Interval() {
  f_.start_s = NonNegative("start_s").value_or(0.0);
  f_.end_s = NonNegative("end_s");
  if (f_.end_s && !(*f_.end_s > f_.start_s))
    Fail(Get("end_s"), "end_s",
         fmt::format("must be > start_s = {}, got {}", f_.start_s, *f_.end_s));
}

// Closure: the region, the interval, the announcement.
void FaultReader::Closure() {
  Keys({"lanes", "lane", "from_m", "to_m", "start_s", "end_s", "announce_s"});
  if (const toml::node* n = Get("lanes")) {
    const toml::array* a = n->as_array();
    if (!a || a->empty()) Fail(n, "lanes", "expected a non-empty array of lane ids");
    for (const toml::node& e : *a) {
      if (!e.is_integer()) Fail(n, "lanes", "expected lane ids (positive integers)");
      const int64_t v = e.as_integer()->get();
      // As Integer: a lane id past int's range is refused, not narrowed.
      if (v < 1 || v > std::numeric_limits<int>::max())
        Fail(n, "lanes", fmt::format("must be an integer >= 1, got {}", v));
      f_.lanes.push_back(static_cast<int>(v));
    }
  }
  f_.lane = Integer("lane", 1);
  if (f_.lanes.empty() == !f_.lane)
    Fail(
        Get("lane"), f_.lane ? "lane" : "lanes",
        "a closure needs exactly one of lanes (their conflict zones) and lane (with from_m, to_m)");
  if (f_.lane) {
    auto from = Number("from_m"), to = Number("to_m");
    if (!from || !to)
      Fail(nullptr, from ? "to_m" : "from_m", "a stretch of a lane needs from_m and to_m");
    if (!(*to > *from))
      Fail(Get("to_m"), "to_m", fmt::format("must be > from_m = {}, got {}", *from, *to));
    f_.from_m = *from;
    f_.to_m = *to;
  } else {
    for (const char* k : {"from_m", "to_m"})
      if (Get(k)) Fail(Get(k), k, "only with lane (a stretch of one lane)");
  }
  Interval();
  f_.announce_s = NonNegative("announce_s");
}

// Random: rates per robot-second, the ranges drawn from, the interval.
void FaultReader::Random() {
  Keys({"stall_rate", "stall_duration_s", "lag_rate", "lag_duration_s", "lag_fraction", "start_s",
        "end_s"});
  f_.stall_rate = NonNegative("stall_rate").value_or(0.0);
  f_.lag_rate = NonNegative("lag_rate").value_or(0.0);
  if (!(f_.stall_rate > 0 || f_.lag_rate > 0))
    Fail(Get("stall_rate"), "stall_rate", "a random fault needs stall_rate or lag_rate > 0");
  Range("stall_duration_s", f_.stall_duration_s, false);
  Range("lag_duration_s", f_.lag_duration_s, false);
  Range("lag_fraction", f_.lag_fraction, true);
  Interval();
}

FaultSpec ReadFault(const toml::node& node, const std::string& source, int index,
                    bool report_lines) {
  FaultSpec f;
  f.source = source;
  f.index = index;
  const toml::table* t = node.as_table();
  const toml::node* kind = t ? t->get("kind") : nullptr;
  const std::string file =
      report_lines ? fmt::format("{}:{}", source, (kind ? kind : &node)->source().begin.line)
                   : source;
  if (!t) ThrowInputError(file, fmt::format("faults[{}]: expected a table", index));
  if (!kind || !kind->is_string())
    ThrowInputError(
        file, fmt::format("faults[{}].kind: expected one of stall, lag, closure, random", index));
  const std::string k = kind->as_string()->get();
  const std::optional<FaultKind> parsed = k == "stall"     ? std::optional(FaultKind::kStall)
                                          : k == "lag"     ? std::optional(FaultKind::kLag)
                                          : k == "closure" ? std::optional(FaultKind::kClosure)
                                          : k == "random"  ? std::optional(FaultKind::kRandom)
                                                           : std::nullopt;
  if (!parsed)
    ThrowInputError(file, fmt::format("faults[{}].kind: unknown kind '{}' (expected stall, lag, "
                                      "closure or random)",
                                      index, k));
  f.kind = *parsed;
  FaultReader rd(*t, f, report_lines);
  if (f.kind == FaultKind::kClosure)
    rd.Closure();
  else if (f.kind == FaultKind::kRandom)
    rd.Random();
  else
    rd.Robot();
  return f;
}

}  // namespace

FaultList ReadFaultList(const toml::table& doc, const std::string& source, bool report_lines) {
  FaultList list;
  auto where = [&](const toml::node& n) {
    return report_lines ? fmt::format("{}:{}", source, n.source().begin.line) : source;
  };
  if (const toml::node* n = doc.get("faults")) {
    const toml::array* a = n->as_array();
    if (!a) ThrowInputError(where(*n), "faults: expected an array of tables ([[faults]])");
    for (size_t i = 0; i < a->size(); ++i)
      list.faults.push_back(ReadFault((*a)[i], source, static_cast<int>(i), report_lines));
  }
  if (const toml::node* n = doc.get("fault_seed")) {
    // As the scenario's seed: an integer, or a string for seeds past 2^63.
    if (n->is_integer() && n->as_integer()->get() >= 0) {
      list.seed = static_cast<uint64_t>(n->as_integer()->get());
    } else if (n->is_string()) {
      const std::string s = n->as_string()->get();
      try {
        size_t used = 0;
        list.seed = std::stoull(s, &used);
        if (used != s.size() || s.front() == '-') throw std::invalid_argument(s);
      } catch (const std::exception&) {
        ThrowInputError(where(*n), "fault_seed: expected an integer in [0, 2^64 - 1]");
      }
    } else {
      ThrowInputError(where(*n), "fault_seed: expected an integer in [0, 2^64 - 1]");
    }
  }
  return list;
}

FaultList LoadFaultFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    ThrowInputError(path, std::filesystem::exists(path, ec) ? "faults file is not a regular file"
                                                            : "faults file does not exist");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) ThrowInputError(path, "cannot read faults file");
  toml::table doc;
  try {
    doc = toml::parse(text.str(), path);
  } catch (const toml::parse_error& e) {
    ThrowInputError(fmt::format("{}:{}:{}", path, e.source().begin.line, e.source().begin.column),
                    fmt::format("TOML syntax error: {}", e.description()));
  }
  for (auto&& [key, node] : doc)
    if (key.str() != "faults" && key.str() != "fault_seed")
      ThrowInputError(fmt::format("{}:{}", path, key.source().begin.line),
                      fmt::format("unknown key '{}' (a faults file holds [[faults]] tables and "
                                  "fault_seed)",
                                  key.str()));
  return ReadFaultList(doc, path);
}

FaultList MergeFaults(FaultList base, const FaultList& extra) {
  base.faults.insert(base.faults.end(), extra.faults.begin(), extra.faults.end());
  if (extra.seed) base.seed = extra.seed;
  return base;
}

uint64_t FaultSeed(const FaultList& list, uint64_t run_seed) {
  if (list.seed) return *list.seed;
  // SplitMix64 of the run's seed: a stream of its own, not the demand's.
  uint64_t z = run_seed + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

namespace {

// The keys a fault was given with, as JSON (the same keys as its TOML table).
nlohmann::json FaultJson(const FaultSpec& f) {
  nlohmann::json j = {{"kind", std::string(to_string(f.kind))}};
  auto opt = [&j](const char* key, const auto& v) {
    if (v) j[key] = *v;
  };
  switch (f.kind) {
    case FaultKind::kStall:
    case FaultKind::kLag:
      opt("robot", f.target.robot);
      opt("lane", f.target.lane);
      if (f.target.lane) j["nth"] = f.target.nth;
      opt("lab_robot", f.target.lab_robot);
      opt("at_s", f.at_s);
      opt("at_m", f.at_m);
      opt("duration_s", f.duration_s);
      if (f.kind == FaultKind::kLag) j["fraction"] = f.fraction;
      break;
    case FaultKind::kClosure:
      if (!f.lanes.empty()) j["lanes"] = f.lanes;
      if (f.lane) j.update({{"lane", *f.lane}, {"from_m", f.from_m}, {"to_m", f.to_m}});
      j["start_s"] = f.start_s;
      opt("end_s", f.end_s);
      opt("announce_s", f.announce_s);
      break;
    case FaultKind::kRandom:
      j.update({{"stall_rate", f.stall_rate},
                {"stall_duration_s", f.stall_duration_s},
                {"lag_rate", f.lag_rate},
                {"lag_duration_s", f.lag_duration_s},
                {"lag_fraction", f.lag_fraction},
                {"start_s", f.start_s}});
      opt("end_s", f.end_s);
      break;
  }
  return j;
}

// A JSON scalar or array of numbers as TOML (floats keep a decimal point).
std::string TomlValue(const nlohmann::json& v) {
  if (v.is_string()) return v.dump();
  if (v.is_number_float()) {
    std::string s = fmt::format("{}", v.get<double>());
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
    return s;
  }
  if (v.is_array()) {
    std::vector<std::string> items;
    for (const auto& e : v) items.push_back(TomlValue(e));
    return fmt::format("[{}]", fmt::join(items, ", "));
  }
  return v.dump();
}

}  // namespace

nlohmann::json FaultsToJson(const FaultList& list) {
  nlohmann::json a = nlohmann::json::array();
  for (const FaultSpec& f : list.faults) a.push_back(FaultJson(f));
  return a;
}

std::string FaultsToToml(const FaultList& list) {
  std::string out;
  for (const FaultSpec& f : list.faults) {
    out += "\n[[faults]]\n";
    const nlohmann::json j = FaultJson(f);
    out += fmt::format("kind = {}\n", TomlValue(j["kind"]));
    for (const auto& [key, value] : j.items())
      if (key != "kind") out += fmt::format("{} = {}\n", key, TomlValue(value));
  }
  return out;
}

}  // namespace intman
