#include "run/data_paths.hpp"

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
  const bool looks_like_name =
      scenario.find('/') == std::string::npos && fs::path(scenario).extension() != ".toml";
  if (looks_like_name) {
    for (const auto& dir :
         SearchDirs("INTMAN_SCENARIO_DIR", INTMAN_SOURCE_SCENARIO_DIR, "scenarios")) {
      const auto p = dir / (scenario + ".toml");
      if (fs::is_regular_file(p)) return p.string();
    }
    ThrowInputError(scenario,
                    "no such scenario file or preset (presets: default, sim-1 ... sim-9)");
  }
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
