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

}  // namespace

std::string ResolveScenarioPath(const std::string& scenario) {
  namespace fs = std::filesystem;
  if (fs::is_regular_file(scenario)) return scenario;
  // A scenario directory (as `intman scenario generate` writes them) holds its
  // scenario in scenario.toml.
  const fs::path in_dir = fs::path(scenario) / "scenario.toml";
  if (fs::is_directory(scenario) && fs::is_regular_file(in_dir)) return in_dir.string();
  const bool looks_like_name =
      scenario.find('/') == std::string::npos && fs::path(scenario).extension() != ".toml";
  // A preset name wins over a directory of that name without scenario.toml,
  // so that `--scenario sim-2` keeps working beside a grid written to sim-2/.
  if (looks_like_name) {
    for (const auto& dir :
         SearchDirs("INTMAN_SCENARIO_DIR", INTMAN_SOURCE_SCENARIO_DIR, "scenarios")) {
      const auto p = dir / (scenario + ".toml");
      if (fs::is_regular_file(p)) return p.string();
    }
    if (!fs::is_directory(scenario))
      ThrowInputError(scenario,
                      "no such scenario file or preset (presets: default, sim-1 ... sim-9, lab, "
                      "long-approach)");
  }
  if (fs::is_directory(scenario))
    ThrowInputError(scenario,
                    "is a directory without scenario.toml (not a scenario directory written by "
                    "'intman scenario generate')");
  ThrowInputError(scenario, "scenario file not found");
}

std::string ResolveNetworkPath(const std::string& network) {
  namespace fs = std::filesystem;
  if (network.empty() || network[0] != '@') return network;
  const std::string name = network.substr(1);
  for (const auto& dir : SearchDirs("INTMAN_NETWORK_DIR", INTMAN_BUILD_NET_DIR, "networks")) {
    const auto p = dir / (name + ".net.xml");
    if (fs::is_regular_file(p)) return p.string();
  }
  ThrowInputError(network, "built-in network not found (was the project built and installed?)");
}

}  // namespace intman
