// The run library knows only the Backend contract and the world registry
// (issue 30, item 1): no folder of src/ that src/run includes from or links
// is a concrete world (kinematic, sumo, lab), the fleet emulator or the
// composition root, and the folders' includes and links hold no cycle
// (tools/include_graph.sh, whose own smoke test is tools.include_graph).
#include <gtest/gtest.h>

#include <string>

#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::RunCommand;
using testing::SourceDir;

std::string Graph(const std::string& options) {
  return "bash " + (SourceDir() / "tools" / "include_graph.sh").string() + options +
         " --forbid run:lab,fleet,sumo,kinematic,app --forbid world:run,lab,fleet,sumo,kinematic " +
         SourceDir().string();
}

TEST(FolderGraph, RunDependsOnNoConcreteWorldAndNoFolderCycleIsIncluded) {
  const auto r = RunCommand(Graph(""));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("run -> world"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("app -> lab"), std::string::npos) << r.output;
}

TEST(FolderGraph, RunLinksNoConcreteWorldAndNoFolderCycleIsLinked) {
  const auto r = RunCommand(Graph(" --cmake"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("run -> world"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("app -> sumo"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace intman
