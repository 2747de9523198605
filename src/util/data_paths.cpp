#include "util/data_paths.hpp"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "util/input_error.hpp"

namespace intman {
namespace {

std::vector<std::filesystem::path> SearchDirs(const char* env, const char* build_dir,
                                              const std::string& install_sub) {
  std::vector<std::filesystem::path> dirs;
  if (const char* e = std::getenv(env); e && *e) dirs.emplace_back(e);
  dirs.emplace_back(build_dir);
  dirs.emplace_back(std::filesystem::path(INTMAN_INSTALL_DATA_DIR) / install_sub);
  return dirs;
}

// A name as a message shows it: one line, and not a page long.
std::string Shown(const std::string& name) {
  std::string s = name.size() > 200 ? name.substr(0, 200) + "..." : name;
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  return s;
}

}  // namespace

std::string ResolveScenarioPath(const std::string& scenario) {
  namespace fs = std::filesystem;
  // The error_code forms: a name the system refuses (too long, say) is a
  // scenario that is not there, not a filesystem_error.
  std::error_code ec;
  const auto is_file = [&ec](const fs::path& p) { return fs::is_regular_file(p, ec); };
  const auto is_dir = [&ec](const fs::path& p) { return fs::is_directory(p, ec); };
  if (is_file(scenario)) return scenario;
  // A scenario directory (as `intman scenario generate` writes them) holds its
  // scenario in scenario.toml.
  const fs::path in_dir = fs::path(scenario) / "scenario.toml";
  if (is_dir(scenario) && is_file(in_dir)) return in_dir.string();
  const bool looks_like_name =
      scenario.find('/') == std::string::npos && fs::path(scenario).extension() != ".toml";
  // A preset name wins over a directory of that name without scenario.toml,
  // so that `--scenario sim-2` keeps working beside a grid written to sim-2/.
  if (looks_like_name) {
    for (const auto& dir :
         SearchDirs("INTMAN_SCENARIO_DIR", INTMAN_SOURCE_SCENARIO_DIR, "scenarios")) {
      const auto p = dir / (scenario + ".toml");
      if (is_file(p)) return p.string();
    }
    if (!is_dir(scenario))
      ThrowInputError(
          Shown(scenario),
          "no such scenario file or preset (presets: default, sim-1 ... sim-9, lab, "
          "long-approach, grid3x3, grid3x3-heterogeneous, grid3x3-hotspot, grid3x3-staggered)");
  }
  if (is_dir(scenario))
    ThrowInputError(scenario,
                    "is a directory without scenario.toml (not a scenario directory written by "
                    "'intman scenario generate')");
  ThrowInputError(Shown(scenario), "scenario file not found");
}

std::string GeneralPolicyPath() {
  for (const auto& dir :
       SearchDirs("INTMAN_SCENARIO_DIR", INTMAN_SOURCE_SCENARIO_DIR, "scenarios")) {
    const auto p = dir / "policies" / "general.policy.json";
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p.string();
  }
  return "";
}

std::string ResolveNetworkPath(const std::string& network) {
  namespace fs = std::filesystem;
  if (network.empty() || network[0] != '@') return network;
  const std::string name = network.substr(1);
  for (const auto& dir : SearchDirs("INTMAN_NETWORK_DIR", INTMAN_BUILD_NET_DIR, "networks")) {
    // A network of plain XML sources (sumo_net/NAME.net.xml), or one the
    // build made with its sources beside it (sumo_net/NAME/NAME.net.xml: the grids).
    for (const auto& p : {dir / (name + ".net.xml"), dir / name / (name + ".net.xml")}) {
      std::error_code ec;
      if (fs::is_regular_file(p, ec)) return p.string();
    }
  }
  ThrowInputError(network, "built-in network not found (was the project built and installed?)");
}

}  // namespace intman
