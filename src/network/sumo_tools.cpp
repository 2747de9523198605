#include "network/sumo_tools.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"
#include "util/subprocess.hpp"

namespace intman {

namespace fs = std::filesystem;

void RunSumoTool(const std::vector<std::string>& argv, const fs::path& dir, const std::string& log,
                 const volatile std::sig_atomic_t* interrupted) {
  const ProgramEnd end = RunProgram(argv, dir, log, interrupted);
  ThrowIfInterrupted(interrupted);
  if (end.spawn_errno != 0)
    throw InputError(fmt::format("{}: cannot be started: {} (is SUMO installed?)", argv[0],
                                 std::strerror(end.spawn_errno)));
  if (end.signal == SIGINT || end.signal == SIGTERM) throw Interrupted(end.signal);
  if (!end.ok()) {
    const std::string said = ErrorLineOf(dir / log);
    throw InputError(fmt::format("{} failed ({} {}){}{}", argv[0], end.signal ? "signal" : "exit",
                                 end.signal ? end.signal : end.exit_code, said.empty() ? "" : ": ",
                                 said));
  }
}

std::string PlainNumber(double v) { return fmt::format("{:.3f}", std::abs(v) < 5e-4 ? 0.0 : v); }

void CheckSpecRange(const char* field, double value, double low, double high, const char* unit) {
  if (!(value >= low && value <= high && std::isfinite(value)))
    throw InputError(
        fmt::format("{}: must be in [{}, {}] {}, got {}", field, low, high, unit, value));
}

namespace {

void DropNetconvertHeader(const fs::path& file, const std::string& name) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  in.close();
  std::string xml = text.str();
  const size_t begin = xml.find("<!-- generated on ");
  const size_t end = begin == std::string::npos ? begin : xml.find("-->", begin);
  if (end == std::string::npos)
    throw std::runtime_error(file.string() + ": no netconvert header to replace");
  xml.replace(begin, end + 3 - begin,
              fmt::format("<!-- built by netconvert from {}.netccfg -->", name));
  WriteTextFile(file, xml);
}

std::string NetconvertConfigXml(const std::string& name, const std::string& what) {
  return fmt::format(R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- netconvert options for {1}:
     netconvert -c {0}.netccfg -o {0}.net.xml -->
<configuration>
  <input>
    <node-files value="{0}.nod.xml"/>
    <edge-files value="{0}.edg.xml"/>
    <connection-files value="{0}.con.xml"/>
  </input>
  <processing>
    <offset.disable-normalization value="true"/>
    <no-turnarounds value="true"/>
  </processing>
  <output>
    <precision value="3"/>
  </output>
  <report>
    <xml-validation value="never"/>
  </report>
</configuration>
)",
                     name, what);
}

}  // namespace

void BuildWithNetconvert(const fs::path& dir, const std::string& name, const PlainNetwork& plain,
                         const std::string& what, const std::string& log,
                         const volatile std::sig_atomic_t* interrupted) {
  WriteTextFile(dir / (name + ".nod.xml"), plain.nodes);
  WriteTextFile(dir / (name + ".edg.xml"), plain.edges);
  WriteTextFile(dir / (name + ".con.xml"), plain.connections);
  WriteTextFile(dir / (name + ".netccfg"), NetconvertConfigXml(name, what));
  RunSumoTool(
      {"netconvert", "--configuration-file", name + ".netccfg", "--output-file", name + ".net.xml"},
      dir, log, interrupted);
  DropNetconvertHeader(dir / (name + ".net.xml"), name);
}

}  // namespace intman
