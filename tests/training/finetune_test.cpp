// intman-train finetune (issue 35, transfer; docs/design.md §8.5): a policy
// of the junction features learnt on Sim-2's junction, adapted to a T it never
// saw beside the same training from scratch; the fine-tuned curve starts at
// the given policy's own J, the heuristics' J is on the same streams, and bad
// input is refused in one line with nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "bad_input.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"

namespace intman::training {
namespace {

namespace fs = std::filesystem;

std::string Train() { return std::string("'") + INTMAN_TRAIN_EXE + "' "; }

testing::CommandResult RunIn(const fs::path& where, const std::string& command) {
  return testing::RunCommand("cd '" + where.string() + "' && " + command + " 2>&1");
}

// Sim-2's scenario with 30 s streams, on `network` (its own when empty).
void WriteScenario(const fs::path& file, const std::string& name, const std::string& network) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.name = name;
  if (!network.empty()) {
    sc.network = network;
    sc.robots.lane_vmax_mps.clear();
  }
  sc.timing.duration_s = 30;
  sc.timing.warmup_s = 0;
  std::ofstream(file) << ScenarioToToml(sc);
}

// A tiny junction policy of Sim-2 (cml --features junction), a T of eight
// lane paths and its scenario, in `dir`.
void Prepare(const fs::path& dir) {
  WriteScenario(dir / "short.toml", "short", "");
  const auto cml = RunIn(dir, Train() +
                                  "cml --scenario short.toml --features junction --rates 0.12,0.18 "
                                  "--phases 4 --policies 1 --iterations 20 --validation-streams 1 "
                                  "--reward progress --out c");
  ASSERT_EQ(cml.exit_code, 0) << cml.output;
  const auto tee = RunIn(dir, std::string("'") + INTMAN_EXE +
                                  "' network junction --roads 3 --straight-lanes 2 --turns "
                                  "left,right --approach-length 9 --quiet --out tee");
  ASSERT_EQ(tee.exit_code, 0) << tee.output;
  WriteScenario(dir / "tee.toml", "tee", (dir / "tee" / "tee.net.xml").string());
}

const char* kFinetune =
    "finetune --policy c/best.policy.json --scenario tee.toml --rates 0.12 --phases 4 "
    "--iterations 20 --evaluate-every 10 --validation-streams 1 --reward progress";

TEST(Finetune, AdaptsAPolicyBesideTrainingFromScratch) {
  const fs::path dir = testing::FreshTempDir("finetune");
  Prepare(dir);
  const auto r = RunIn(dir, Train() + kFinetune + " --out f");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"finetune.policy.json", "scratch.policy.json", "curve.csv",
                        "heuristics.csv", "summary.json", "curve.png"})
    EXPECT_TRUE(fs::exists(dir / "f" / f)) << f;
  // Two starts, three points each (0, 10, 20 iterations).
  std::ifstream curve(dir / "f" / "curve.csv");
  std::string line;
  std::getline(curve, line);
  EXPECT_EQ(line, "start,iterations,training_s,collection_s,learning_s,mean_J_0.12,mean_J");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(curve, line)) {
    std::vector<std::string> cells;
    std::stringstream cells_in(line);
    for (std::string c; std::getline(cells_in, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0][0], "finetune");
  EXPECT_EQ(rows[0][1], "0");
  EXPECT_EQ(rows[2][1], "20");
  EXPECT_EQ(rows[3][0], "scratch");
  // Before any learning the fine-tuned actor is the given policy: its J is
  // the policy's own on the same validation streams.
  const auto own = RunIn(dir, Train() +
                                  "evaluate --scenario tee.toml --policy "
                                  "cml:file=c/best.policy.json --rates 0.12 --streams 1");
  ASSERT_EQ(own.exit_code, 0) << own.output;
  const size_t at = own.output.find("0.12,");
  ASSERT_NE(at, std::string::npos) << own.output;
  EXPECT_NEAR(std::stod(own.output.substr(at + 5)), std::stod(rows[0][5]), 1e-5);
  // The five heuristics, and the summary's times against them.
  std::ifstream heuristics(dir / "f" / "heuristics.csv");
  int n = 0;
  while (std::getline(heuristics, line)) ++n;
  EXPECT_EQ(n, 6);
  const auto summary = nlohmann::json::parse(testing::Slurp(dir / "f" / "summary.json"));
  EXPECT_TRUE(summary.at("best_heuristic").contains("policy"));
  EXPECT_TRUE(summary.at("finetune").contains("seconds_to_best_heuristic"));
  EXPECT_NEAR(summary.at("scratch").at("mean_J").get<double>(), std::stod(rows[5][6]), 1e-5);
  const std::string adapted = testing::Slurp(dir / "f" / "finetune.policy.json");
  EXPECT_NE(adapted.find("\"feature_layout\": \"junction-v1\""), std::string::npos);
}

TEST(FinetuneBadInput, RefusesInOneLineAndWritesNothing) {
  const fs::path dir = testing::FreshTempDir("finetune_bad");
  Prepare(dir);
  // A policy of Remark 6's features (scaled by its own junction).
  const auto remark6 =
      RunIn(dir, Train() +
                     "cml --scenario short.toml --rates 0.12 --phases 4 "
                     "--policies 1 --iterations 5 --validation-streams 1 --out r6");
  ASSERT_EQ(remark6.exit_code, 0) << remark6.output;
  const std::string finetune = Train() +
                               "finetune --scenario tee.toml --rates 0.12 --phases 4 "
                               "--iterations 20 --validation-streams 1 ";
  for (const auto& [options, says] : std::vector<std::pair<std::string, std::string>>{
           {"--policy r6/best.policy.json --out f", "junction-v1"},
           {"--policy nosuch.json --out f", "--policy nosuch.json"},
           {"--policy c/best.policy.json --iterations 0 --out f", "--iterations"},
           {"--policy c/best.policy.json --evaluate-every 0 --out f", "--evaluate-every"},
           {"--policy c/best.policy.json --rates 0.12,0.12 --out f",
            "--rates: 0.12 is given twice"},
           {"--policy c/best.policy.json --out tee", "tee"},
       }) {
    SCOPED_TRACE(options);
    const auto before = testing::Tree(dir);
    const auto r = RunIn(dir, finetune + options);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_TRUE(testing::Tree(dir) == before) << "it wrote something";
  }
}

}  // namespace
}  // namespace intman::training
