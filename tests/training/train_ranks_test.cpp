// intman-train cml end to end (issue 35 item 5, docs/design.md §8.3): the same
// command twice from nothing gives the same files, byte for byte, and
// `mpirun -np 2` gives those of `-j 2`; a bad -np or a failing rank ends every
// rank with one line.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "collector.hpp"
#include "intman/learned_policy.hpp"
#include "run/prepared_run.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"

namespace intman::training {
namespace {

namespace fs = std::filesystem;

std::string Train() { return std::string("'") + INTMAN_TRAIN_EXE + "' "; }

// mpirun as root, on one host whatever its cores, with shared memory only
// (as tests/compare's); -q: Open MPI's own notice of a non-zero exit left out.
std::string Mpirun(int ranks) {
  return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader "
         "OMPI_MCA_btl_vader_single_copy_mechanism=none mpirun -q --oversubscribe -np " +
         std::to_string(ranks) + " ";
}

// The smallest procedure that has every step: two buffers (collection), two
// policies (learning) and the choice between them (validation), on Sim-2
// with 30 s streams. `--out c` in a directory of its own: the validation
// files name the policies by path.
const char* kCml =
    "cml --scenario ../short.toml --rates 0.12,0.18 --phases 4 --policies 2 --iterations 20 "
    "--validation-streams 1 --reward progress --out c";

fs::path RunDir(const fs::path& dir, const std::string& run) {
  if (!fs::exists(dir / "short.toml")) {
    ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
    sc.timing.duration_s = 30;
    sc.timing.warmup_s = 0;
    std::ofstream(dir / "short.toml") << ScenarioToToml(sc);
  }
  fs::create_directories(dir / run);
  return dir / run;
}

testing::CommandResult RunIn(const fs::path& where, const std::string& command) {
  return testing::RunCommand("cd '" + where.string() + "' && " + command + " 2>&1");
}

// Every file under `dir/c`, by its path there.
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir / "c"))
    if (e.is_regular_file())
      files[fs::relative(e.path(), dir / "c").string()] = testing::Slurp(e.path());
  return files;
}

void ExpectSameFiles(const fs::path& a, const fs::path& b) {
  const auto fa = Files(a), fb = Files(b);
  for (const char* f : {"buffers/rate-0.12.imrb", "buffers/rate-0.18.imrb", "merged.imrb",
                        "policies/seed-1001.policy.json", "policies/seed-1002.policy.json",
                        "validation.csv", "best.policy.json", "train.json"})
    EXPECT_TRUE(fa.count(f) == 1) << f;
  EXPECT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name) == 1) << name;
    EXPECT_TRUE(bytes == fb.at(name)) << name << " differs";
  }
}

long Lines(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }

// The lines of `output` that are not rank 1's progress ("cml: ...", "learn ...").
long OtherLines(const std::string& output) {
  long n = 0;
  size_t at = 0;
  while (at < output.size()) {
    const size_t end = std::min(output.find('\n', at), output.size());
    const std::string line = output.substr(at, end - at);
    if (line.rfind("cml: ", 0) != 0 && line.rfind("learn ", 0) != 0 &&
        line.rfind("collect ", 0) != 0)
      ++n;
    at = end + 1;
  }
  return n;
}

TEST(TrainEndToEnd, TheSameCmlTwiceFromNothingGivesTheSameFiles) {
  const fs::path dir = testing::FreshTempDir("train_twice");
  for (const char* run : {"a", "b"}) {
    const auto r = RunIn(RunDir(dir, run), Train() + kCml + " -j 2");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  ExpectSameFiles(dir / "a", dir / "b");
}

TEST(TrainEndToEnd, MpirunGivesTheFilesOfJobs2AndStopsEveryRankInOneLine) {
  const fs::path dir = testing::FreshTempDir("train_mpi");
  const auto local = RunIn(RunDir(dir, "j2"), Train() + kCml + " -j 2");
  ASSERT_EQ(local.exit_code, 0) << local.output;
  const auto mpi = RunIn(RunDir(dir, "np2"), Mpirun(2) + Train() + kCml);
  ASSERT_EQ(mpi.exit_code, 0) << mpi.output;
  ExpectSameFiles(dir / "j2", dir / "np2");
  // More ranks than any step has tasks: refused in one line, nothing written.
  const auto three = RunIn(RunDir(dir, "np3"), Mpirun(3) + Train() + kCml);
  EXPECT_EQ(three.exit_code, 2) << three.output;
  EXPECT_EQ(Lines(three.output), 1) << three.output;
  EXPECT_NE(three.output.find("mpirun -np 3: more ranks than"), std::string::npos) << three.output;
  EXPECT_FALSE(fs::exists(dir / "np3" / "c"));
  // A rank whose task fails (rank 2 validates seed 1002, whose file is
  // broken): one line naming it, every rank ends; the rest stays to resume.
  for (const char* f : {"seed-1001.policy.json", "seed-1002.policy.json"})
    fs::remove(dir / "np2" / "c" / "validation" / f);
  fs::remove(dir / "np2" / "c" / "validation.csv");
  std::ofstream(dir / "np2" / "c" / "policies" / "seed-1002.policy.json") << "{broken";
  const auto failed = RunIn(dir / "np2", Mpirun(2) + Train() + kCml);
  EXPECT_EQ(failed.exit_code, 1) << failed.output;
  EXPECT_EQ(OtherLines(failed.output), 1) << failed.output;
  EXPECT_NE(failed.output.find("intman-train: error: MPI rank 2 of 2: "), std::string::npos)
      << failed.output;
  EXPECT_TRUE(fs::exists(dir / "np2" / "c" / "validation" / "seed-1001.policy.json"));
  EXPECT_FALSE(fs::exists(dir / "np2" / "c" / "validation.csv"));
}

// The junction features (docs/design.md §8.1): a policy learnt on Sim-2's
// junction names its layout and runs on a junction it never saw, a T of
// eight lane paths, in a run the independent checker passes; train.json
// records the layout, so that a resume with the other one is refused.
TEST(TrainEndToEnd, JunctionFeaturesGiveAPolicyThatRunsOnAnotherJunction) {
  const fs::path dir = testing::FreshTempDir("train_junction");
  const fs::path run = RunDir(dir, "j");
  const auto trained = RunIn(run, Train() + kCml + " --features junction -j 2");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  const std::string policy = testing::Slurp(run / "c" / "best.policy.json");
  EXPECT_NE(policy.find("\"feature_layout\": \"junction-v1\""), std::string::npos);
  EXPECT_NE(testing::Slurp(run / "c" / "train.json").find("\"features\": \"junction-v1\""),
            std::string::npos);
  const auto other = RunIn(run, Train() + kCml + " -j 2");
  EXPECT_EQ(other.exit_code, 2) << other.output;
  const std::string intman = std::string("'") + INTMAN_EXE + "' ";
  const auto tee =
      RunIn(run, intman +
                     "network junction --roads 3 --straight-lanes 2 --turns left,right "
                     "--approach-length 9 --quiet --out tee");
  ASSERT_EQ(tee.exit_code, 0) << tee.output;
  const auto ran =
      RunIn(run, intman +
                     "run --quiet --scenario sim-3 --network tee/tee.net.xml --backend "
                     "kinematic --duration 120 --policy cml:file=c/best.policy.json "
                     "--out r");
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  const auto check = RunIn(run, std::string("'") + INTMAN_CHECK_EXE + "' r");
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("result: OK, no violations"), std::string::npos) << check.output;
}

// A family (docs/design.md §8.3): two junctions of `intman network junction`
// in one procedure, a buffer per junction and rate, the joint state of the
// larger junction's N_r, every policy validated on both; mpirun -np 2 gives
// the files of -j 2.
TEST(TrainEndToEnd, AFamilyOfJunctionsIsLearntAndValidatedTogether) {
  const fs::path dir = testing::FreshTempDir("train_family");
  const std::string intman = std::string("'") + INTMAN_EXE + "' ";
  const char* family =
      "cml --scenarios ../tee.toml,../wide.toml --features junction --rates 0.12,0.18 --phases 4 "
      "--policies 2 --iterations 20 --validation-streams 1 --reward progress --out c";
  const std::vector<std::pair<std::string, std::string>> junctions = {
      {"tee", "--roads 3 --straight-lanes 2 --turns left,right --approach-length 9"},
      {"wide", "--turns left,right --lane-width 0.8 --exit-length 5"}};
  int n_r = 0;
  NetworkCache networks;
  for (const auto& [name, options] : junctions) {
    ASSERT_EQ(
        RunIn(dir, intman + "network junction --quiet " + options + " --out " + name).exit_code, 0);
    ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
    sc.name = name;
    sc.network = (dir / name / (name + ".net.xml")).string();
    sc.robots.lane_vmax_mps.clear();
    sc.timing.duration_s = 30;
    sc.timing.warmup_s = 0;
    std::ofstream(dir / (name + ".toml")) << ScenarioToToml(sc);
    n_r = std::max(n_r, LayoutOf(LoadScenario((dir / (name + ".toml")).string()), networks,
                                 RewardKind::kProgress, FeatureLayout::kJunction)
                            .n_r);
  }
  for (const std::string& run : {"j2", "np2"}) fs::create_directories(dir / run);
  const auto local = RunIn(dir / "j2", Train() + family + " -j 2");
  ASSERT_EQ(local.exit_code, 0) << local.output;
  const auto mpi = RunIn(dir / "np2", Mpirun(2) + Train() + family);
  ASSERT_EQ(mpi.exit_code, 0) << mpi.output;
  const auto a = Files(dir / "j2"), b = Files(dir / "np2");
  for (const char* f :
       {"buffers/tee-rate-0.12.imrb", "buffers/tee-rate-0.18.imrb", "buffers/wide-rate-0.12.imrb",
        "buffers/wide-rate-0.18.imrb", "merged.imrb", "validation.csv", "best.policy.json"})
    EXPECT_EQ(a.count(f), 1u) << f;
  EXPECT_EQ(a, b);
  const std::string csv = a.count("validation.csv") ? a.at("validation.csv") : "";
  EXPECT_EQ(csv.rfind("policy,scenario,rate,mean_J\n", 0), 0u) << csv;
  EXPECT_EQ(Lines(csv), 1 + 2 * 2 * 2) << csv;  // 2 policies x 2 junctions x 2 rates
  EXPECT_NE(csv.find(",tee,0.18,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",wide,0.12,"), std::string::npos) << csv;
  const LearnedPolicyModel best =
      ParseLearnedPolicy(a.count("best.policy.json") ? a.at("best.policy.json") : "", "best");
  EXPECT_EQ(best.n_r, n_r);
  EXPECT_EQ(best.scales.layout, FeatureLayout::kJunction);
  EXPECT_NE(best.metadata_json.find("\"scenario\":\"tee+wide\""), std::string::npos)
      << best.metadata_json;
}

// A scenario grid in --scenarios stands for its members: the grid of two
// rates and two speed bounds is two scenarios (the rates are the
// procedure's), each collected at --rates with its route file left aside.
TEST(TrainEndToEnd, AScenarioGridIsAFamilyOfItsSettings) {
  const fs::path dir = testing::FreshTempDir("train_grid_family");
  const std::string intman = std::string("'") + INTMAN_EXE + "' ";
  ASSERT_EQ(RunIn(dir, intman + "network junction --quiet --roads 3 --out tee").exit_code, 0);
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.name = "tee";
  sc.network = (dir / "tee" / "tee.net.xml").string();
  sc.robots.lane_vmax_mps.clear();
  sc.timing.duration_s = 30;
  sc.timing.warmup_s = 0;
  std::ofstream(dir / "tee.toml") << ScenarioToToml(sc);
  const auto grid = RunIn(dir, intman +
                                   "scenario generate --quiet --scenario tee.toml --rates 0.1,0.2 "
                                   "--set robots.vmax_mps=1.0,1.5 --out grid");
  ASSERT_EQ(grid.exit_code, 0) << grid.output;
  const std::string cml = Train() +
                          "cml --scenarios grid/manifest.json --features junction --rates "
                          "0.12 --phases 4 --policies 1 --iterations 20 "
                          "--validation-streams 1 --reward progress --out c";
  const auto r = RunIn(dir, cml);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The same command resumes (nothing to do); once the grid is made again with
  // other robots it is another family, and refused.
  const auto resumed = RunIn(dir, cml);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  ASSERT_EQ(RunIn(dir, intman + "scenario generate --quiet --scenario tee.toml --rates 0.1,0.2 "
                                "--set robots.umax_mps2=1.5,2.5 --out grid")
                .exit_code,
            0);
  const auto other = RunIn(dir, cml);
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("other settings"), std::string::npos) << other.output;
  std::set<std::string> buffers;
  for (const auto& e : fs::directory_iterator(dir / "c" / "buffers"))
    buffers.insert(e.path().filename().string());
  EXPECT_EQ(buffers, (std::set<std::string>{"tee_rate0.1_vmax_mps-1.0-rate-0.12.imrb",
                                            "tee_rate0.1_vmax_mps-1.5-rate-0.12.imrb"}));
  const std::string csv = testing::Slurp(dir / "c" / "validation.csv");
  ASSERT_EQ(Lines(csv), 1 + 2) << csv;  // 1 policy x 2 members x 1 rate
  // The members' robots differ: two speed bounds give two mean J.
  std::vector<std::string> mean_j;
  std::istringstream rows(csv);
  for (std::string row; std::getline(rows, row);) mean_j.push_back(row.substr(row.rfind(',') + 1));
  EXPECT_NE(mean_j[1], mean_j[2]) << csv;
  const LearnedPolicyModel best =
      ParseLearnedPolicy(testing::Slurp(dir / "c" / "best.policy.json"), "best");
  EXPECT_NE(
      best.metadata_json.find("\"scenario\":\"tee_rate0.1_vmax_mps-1.0+tee_rate0.1_vmax_mps-1.5\""),
      std::string::npos)
      << best.metadata_json;
}

}  // namespace
}  // namespace intman::training
