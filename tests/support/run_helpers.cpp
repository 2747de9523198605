#include "run_helpers.hpp"

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <stdexcept>

namespace intman::testing {

std::filesystem::path SourceDir() { return INTMAN_SOURCE_DIR; }
std::filesystem::path BinaryDir() { return INTMAN_BINARY_DIR; }
std::filesystem::path WarehouseNetwork() { return BinaryDir() / "sumo_net" / "warehouse.net.xml"; }
std::string IntmanExe() { return INTMAN_EXE; }
std::string CheckerExe() { return INTMAN_CHECK_EXE; }

std::filesystem::path FreshTempDir(const std::string& name) {
  auto dir = BinaryDir() / "test_tmp" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run: " + command);
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) result.output.append(buf.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace intman::testing
