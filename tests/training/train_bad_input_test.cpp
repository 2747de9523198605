// intman-train's contract with bad input (README "Bad input", issue 31): one
// line "intman-train: error: ...", exit status 2, nothing written and every
// user file kept, before any work starts. One test per rule, each a table
// over the options of every subcommand (collect, merge, learn, evaluate, cml).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "bad_input.hpp"
#include "collector.hpp"
#include "intman/learned_policy.hpp"
#include "maja_ddpg.hpp"
#include "replay_buffer.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"

namespace intman::training {
namespace {

namespace fs = std::filesystem;
using testing::BadInputCase;
using testing::ExpectCleanRefusals;

// A case must answer well within this (a refusal takes under a second); a
// command that starts its work instead is stopped here and fails.
constexpr double kLimitS = 20;

std::string Train() { return std::string("'") + INTMAN_TRAIN_EXE + "' "; }

ScenarioConfig Sim2() { return LoadScenario(ResolveScenarioPath("sim-2")); }

// Sim-2 with 60 s streams: the runs that succeed stay short.
std::string ShortScenario() {
  ScenarioConfig sc = Sim2();
  sc.timing.duration_s = 60;
  sc.timing.warmup_s = 0;
  return ScenarioToToml(sc);
}

// Sim-2's, 60 s, named `name` and coordinating every `period_s`.
std::string FamilyScenario(const std::string& name, double period_s) {
  ScenarioConfig sc = Sim2();
  sc.name = name;
  sc.timing.duration_s = 60;
  sc.timing.warmup_s = 0;
  sc.timing.coordination_period_s = period_s;
  return ScenarioToToml(sc);
}

std::string ScenarioWith(double duration_s, const std::string& routes) {
  ScenarioConfig sc = Sim2();
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 0;
  sc.routes = routes;
  return ScenarioToToml(sc);
}

// A buffer of Sim-2's layout (or another N_r) with made-up tuples, as bytes.
std::string BufferBytes(int tuples, const std::string& reward = "progress", int n_r = 0) {
  NetworkCache networks;
  const ScenarioLayout layout = LayoutOf(Sim2(), networks);
  ReplayBuffer b;
  b.header.scenario = layout.scenario;
  b.header.rates = {0.15};
  b.header.n_r = n_r > 0 ? n_r : layout.n_r;
  b.header.scales = layout.scales;
  b.header.reward = reward;
  b.header.seed = 10;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  const size_t width = static_cast<size_t>(b.header.n_r) * kFeatureCount;
  for (int i = 0; i < tuples; ++i) {
    Transition t;
    for (size_t k = 0; k < width; ++k) t.state.push_back(u(rng));
    for (size_t k = 0; k < width; ++k) t.next_state.push_back(u(rng));
    for (int k = 0; k < b.header.n_r; ++k) t.action.push_back(u(rng));
    t.reward = u(rng);
    t.n_real = static_cast<uint16_t>(1 + i % 2);
    t.n_real_next = t.n_real;
    t.done = i % 3 == 2;
    b.transitions.push_back(std::move(t));
  }
  b.header.count = tuples;
  return SerializeReplayBuffer(b);
}

// A real checkpoint of learning BufferBytes(8) with seed 7, as bytes.
std::string CheckpointBytes() {
  const fs::path dir = testing::FreshTempDir("checkpoint");
  const ReplayBuffer b = ParseReplayBuffer(BufferBytes(8), "b");
  DdpgConfig dc;
  dc.n_r = b.header.n_r;
  dc.seed = 7;
  MajaDdpg learner(dc);
  learner.SetData(b.transitions);
  learner.Update();
  learner.SaveCheckpoint((dir / "c.ckpt").string());
  return testing::Slurp(dir / "c.ckpt");
}

std::string ShippedPolicy() {
  return (testing::SourceDir() / "scenarios/policies/sim-2.policy.json").string();
}

std::string Rates(int n) {
  std::string s;
  for (int i = 1; i <= n; ++i) s += (i > 1 ? "," : "") + std::to_string(0.001 * i);
  return s;
}

// Every case of `table` gets `files` laid out besides its own.
std::vector<BadInputCase> With(std::vector<BadInputCase> table,
                               const std::map<std::string, std::string>& files) {
  for (BadInputCase& c : table) {
    c.files.insert(files.begin(), files.end());
    c.time_limit_s = kLimitS;
  }
  return table;
}

// Rule 1: a number too large, too small or not finite for the work it asks
// for is refused before the work, for every numeric option.
TEST(TrainBadInput, Rule1NumbersOutOfTheirBoundsAreRefusedUpFront) {
  const std::string collect = Train() + "collect --scenario sim-2 --out b2.imrb ";
  const std::string learn = Train() + "learn --buffer b.imrb --out p.json ";
  const std::string evaluate = Train() + "evaluate --scenario sim-2 --policy ttr ";
  const std::string cml = Train() + "cml --scenario sim-2 --out c ";
  ExpectCleanRefusals(
      "intman-train",
      With(
          {
              {collect + "--rate 1e9", "--rate"},
              {collect + "--rate 1e308", "--rate"},
              {collect + "--rate 1e400", "--rate"},
              {collect + "--rate nan", "--rate"},
              {collect + "--rate inf", "--rate"},
              {collect + "--rate -1", "--rate"},
              {collect + "--rate 0", "--rate"},  // no robot: collection would never end
              {collect + "--rate 1e-9", "--rate"},
              {collect + "--rate 0.15 --phases 0", "--phases"},
              {collect + "--rate 0.15 --phases 100001", "--phases"},
              {collect + "--rate 0.15 --phases 1e9", "--phases"},
              {collect + "--rate 0.15 --phases 99999999999999999999", "--phases"},
              {collect + "--rate 0.15 --seed 9", "--seed"},
              {collect + "--rate 0.15 --seed 10000000000001", "--seed"},
              {collect + "--rate 0.15 --seed -1", "--seed"},
              {collect + "--rate 0.15 --seed 18446744073709551616", "--seed"},
              {learn + "--iterations 0", "--iterations"},
              {learn + "--iterations 10000001", "--iterations"},
              {learn + "--iterations -5", "--iterations"},
              {learn + "--iterations 1e9", "--iterations"},
              {learn + "--seed -1", "--seed"},
              {learn + "--seed 18446744073709551616", "--seed"},
              {learn + "--checkpoint c.ckpt --checkpoint-every -1", "--checkpoint-every"},
              {learn + "--checkpoint c.ckpt --checkpoint-every 10000001", "--checkpoint-every"},
              {evaluate + "--rates 1e9", "--rates"},
              {evaluate + "--rates nan", "--rates"},
              {evaluate + "--rates -0.1", "--rates"},
              {evaluate + "--rates 0.1,inf", "--rates"},
              {evaluate + "--rates " + Rates(101), "--rates"},
              {evaluate + "--rates 0.1 --streams 1001", "--streams"},
              {evaluate + "--rates 0.1 --streams -1", "--streams"},
              {evaluate + "--rates 0.1 --first-seed -1", "--first-seed"},
              {evaluate + "--rates 0.1 --first-seed 1000000000000000001", "--first-seed"},
              {cml + "--rates 1e9", "--rates"},
              {cml + "--rates 0", "--rates"},
              {cml + "--rates 0.1,1e-9", "--rates"},
              {cml + "--rates nan", "--rates"},
              {cml + "--rates " + Rates(101), "--rates"},
              {cml + "--rates 0.1 --validation-rates 1e9", "--validation-rates"},
              {cml + "--rates 0.1 --validation-rates nan", "--validation-rates"},
              {cml + "--rates 0.1 --phases 0", "--phases"},
              {cml + "--rates 0.1 --phases 100001", "--phases"},
              {cml + "--rates 0.11,0.12,0.13 --phases 100000", "--phases"},
              {cml + "--rates 0.1 --policies 0", "--policies"},
              {cml + "--rates 0.1 --policies 101", "--policies"},
              {cml + "--rates 0.1 --iterations 0", "--iterations"},
              {cml + "--rates 0.1 --iterations 10000001", "--iterations"},
              {cml + "--rates 0.1 --seed 0", "--seed"},
              {cml + "--rates 0.1 --seed 100000000001", "--seed"},
              {cml + "--rates 0.1 --seed -1", "--seed"},
              {cml + "--rates 0.1 --validation-streams 0", "--validation-streams"},
              {cml + "--rates 0.1 --validation-streams 1001", "--validation-streams"},
              {cml + "--rates 0.1 --jobs 0", "--jobs"},
              {cml + "--rates 0.1 --jobs 257", "--jobs"},
              {cml + "--rates 0.1 -j 1000", "--jobs"},
          },
          {{"b.imrb", BufferBytes(8)}}));
}

// Rule 2: a bad file or spec is an input error (status 2, one line), never a
// failure of the program (status 1) or an exception of a library.
TEST(TrainBadInput, Rule2BadFilesAndSpecsAreInputErrors) {
  const std::string learn = Train() + "learn --out p.json ";
  const std::string evaluate = Train() + "evaluate --rates 0.1 ";
  const std::string cml = Train() + "cml --scenario short.toml --rates 0.15 ";
  ExpectCleanRefusals(
      "intman-train",
      With(
          {
              {learn + "--buffer missing.imrb", "missing.imrb"},
              {learn + "--buffer junk.imrb", "junk.imrb"},
              {learn + "--buffer d", "d"},
              {learn + "--buffer empty.imrb", "no tuple"},
              {learn + "--buffer b.imrb --checkpoint junk.ckpt", "--checkpoint"},
              {learn + "--buffer b.imrb --checkpoint d", "--checkpoint"},
              {Train() + "learn --buffer b.imrb --out b.imrb --overwrite", "--out"},
              {Train() + "learn --buffer b.imrb --checkpoint p.json --out p.json", "--checkpoint"},
              {Train() + "merge missing.imrb --out m.imrb", "missing.imrb"},
              {Train() + "merge b.imrb junk.imrb --out m.imrb", "junk.imrb"},
              {Train() + "merge b.imrb other.imrb --out m.imrb", "other.imrb"},
              {Train() + "merge b.imrb d --out m.imrb", "d"},
              {evaluate + "--scenario sim-2 --policy nosuch", "--policy"},
              {evaluate + "--scenario sim-2 --policy cml:file=missing.json", "--policy"},
              {evaluate + "--scenario sim-2 --policy sumo-native", "--policy"},
              {evaluate + "--scenario nosuch --policy ttr", "nosuch"},
              {evaluate + "--scenario junk.toml --policy ttr", "junk.toml"},
              {evaluate + "--scenario routes.toml --policy ttr", "--rates"},
              {Train() + "collect --scenario nosuch --rate 0.1 --out b2.imrb", "nosuch"},
              {Train() + "collect --scenario routes.toml --rate 0.1 --out b2.imrb", "--rate"},
              {Train() + "collect --scenario long.toml --rate 10 --out b2.imrb", "--rate"},
              {cml + "--from-buffer junk.imrb --out c", "--from-buffer"},
              {cml + "--from-buffer other.imrb --out c", "--from-buffer"},
              {cml + "--from-buffer b.imrb --reward paper-14 --out c", "--from-buffer"},
              {cml + "--from-buffer empty.imrb --out c", "--from-buffer"},
              {cml + "--out empty-file", "--out"},
              {cml + "--out e", "train.json"},
              {Train() + "cml --scenario nosuch --rates 0.15 --out c", "nosuch"},
          },
          {{"b.imrb", BufferBytes(8)},
           {"other.imrb", BufferBytes(8, "progress", 3)},
           {"empty.imrb", BufferBytes(0)},
           {"junk.imrb", "not a buffer"},
           {"junk.ckpt", "not a checkpoint"},
           {"junk.toml", "name = [\n"},
           {"short.toml", ShortScenario()},
           {"routes.toml", ScenarioWith(60, "r.rou.xml")},
           {"long.toml", ScenarioWith(86400, "")},
           {"d/", ""},
           {"empty-file", ""},
           {"e/train.json/", ""}}));
}

// Rule 3: everything is checked before anything is written: a refused
// command leaves no directory, no file and no temporary behind.
TEST(TrainBadInput, Rule3EverythingIsCheckedBeforeAnythingIsWritten) {
  const std::string cml = Train() + "cml --scenario short.toml --rates 0.15 --out c ";
  const std::string learn = Train() + "learn --buffer b.imrb --iterations 2 ";
  ExpectCleanRefusals(
      "intman-train",
      With(
          {
              {cml + "--phases 0", "--phases"},
              {cml + "--seed 0", "--seed"},
              {cml + "--policies 0", "--policies"},
              {cml + "--validation-streams 0", "--validation-streams"},
              {cml + "--jobs 0", "--jobs"},
              {cml + "--validation-rates nan", "--validation-rates"},
              {cml + "--validation-rates 0.1,1e9", "--validation-rates"},
              {cml + "--from-buffer junk.imrb", "--from-buffer"},
              {Train() + "cml --scenario short.toml --rates 0.12,0.12 --out c", "--rates"},
              {Train() + "cml --scenario short.toml --rates 0.15,0 --out c", "--rates"},
              {Train() + "cml --scenario nosuch --rates 0.15 --out c", "nosuch"},
              {Train() + "cml --scenario routes.toml --rates 0.15 --out c", "--rates"},
              {Train() + "cml --scenarios a.toml,b.toml --rates 0.15 --out c",
               "--scenarios: a family of junctions needs --features junction"},
              {Train() + "cml --scenarios a.toml,a.toml --features junction --rates 0.15 --out c",
               "--scenarios: a.toml and a.toml are both named 'a'"},
              {Train() + "cml --scenarios a.toml,t3.toml --features junction --rates 0.15 --out c",
               "--scenarios: t3.toml scales the junction features otherwise than a.toml"},
              {Train() + "cml --scenarios a.toml,nosuch --features junction --rates 0.15 --out c",
               "nosuch"},
              {Train() + "cml --scenarios a.toml,slash.toml --features junction --rates 0.15 "
                         "--out c",
               "--scenarios: slash.toml: its name 'x/y' names its buffers"},
              {Train() + "cml --scenario a.toml --scenarios b.toml --rates 0.15 --out c",
               "--scenario"},
              {Train() + "collect --scenario short.toml --rate 0.15 --phases 1 --out nodir/b.imrb",
               "--out"},
              {learn + "--out nodir/p.json", "--out"},
              {learn + "--checkpoint nodir/c.ckpt --checkpoint-every 1 --out p.json",
               "--checkpoint"},
              {Train() + "merge b.imrb --out nodir/m.imrb", "--out"},
          },
          {{"b.imrb", BufferBytes(8)},
           {"junk.imrb", "not a buffer"},
           {"short.toml", ShortScenario()},
           {"a.toml", FamilyScenario("a", 6)},
           {"b.toml", FamilyScenario("b", 6)},
           {"t3.toml", FamilyScenario("t3", 3)},
           {"slash.toml", FamilyScenario("x/y", 6)},
           {"routes.toml", ScenarioWith(60, "r.rou.xml")}}));
}

// Rule 4: a user's file is never replaced without --overwrite, and a file at
// --checkpoint that is not a checkpoint of this learning is left as it is.
TEST(TrainBadInput, Rule4UserFilesAreNeverReplaced) {
  const std::string collect = Train() + "collect --scenario short.toml --rate 0.15 --phases 1 ";
  ExpectCleanRefusals(
      "intman-train",
      With(
          {
              {collect + "--out mine", "--out"},
              {collect + "--out d", "--out"},
              {collect + "--out d --overwrite", "--out"},
              {Train() + "merge b.imrb --out mine", "--out"},
              {Train() + "merge b.imrb --out d --overwrite", "--out"},
              {Train() + "learn --buffer b.imrb --iterations 1 --out mine", "--out"},
              {Train() + "learn --buffer b.imrb --iterations 1 --out d --overwrite", "--out"},
              {Train() + "learn --buffer b.imrb --iterations 1 --checkpoint mine --out p.json",
               "--checkpoint"},
              // A checkpoint of another learning (seed 7) is not resumed from, nor removed.
              {Train() + "learn --buffer b.imrb --iterations 3 --seed 8 --checkpoint c.ckpt "
                         "--out p.json",
               "--checkpoint"},
              {Train() + "learn --buffer b.imrb --iterations 3 --kind central --seed 7 "
                         "--checkpoint c.ckpt --out p.json",
               "--checkpoint"},
              {Train() + "cml --scenario short.toml --rates 0.15 --out f", "--out"},
              {Train() + "cml --scenario short.toml --rates 0.15 --out mine", "--out"},
          },
          {{"b.imrb", BufferBytes(8)},
           {"mine", "the user's\n"},
           {"d/", ""},
           {"f/notes.txt", "the user's\n"},
           {"c.ckpt", CheckpointBytes()},
           {"short.toml", ShortScenario()}}));
}

// Rule 9: argument errors are one line and status 2 like every bad input;
// evaluate --streams 0 is refused rather than printing NaN.
TEST(TrainBadInput, Rule9ArgumentErrorsAreOneLineWithStatus2) {
  const std::string collect = Train() + "collect --scenario sim-2 --rate 0.15 --out b2.imrb ";
  ExpectCleanRefusals(
      "intman-train",
      With(
          {
              {Train() + "evaluate --scenario sim-2 --policy ttr --rates 0.1 --streams 0",
               "--streams"},
              {Train() + "colect",
               "unknown command 'colect' (commands of intman-train: "
               "collect, merge, learn, evaluate, cml"},
              {Train() + "cml2 --rates 0.1", "unknown command 'cml2'"},
              {Train(), "a command is required"},
              {Train() + "--bogus", "--bogus"},
              {Train() + "collect --rate 0.1 --out b2.imrb", "--scenario"},
              {Train() + "collect --scenario sim-2 --out b2.imrb", "--rate"},
              {Train() + "collect --scenario sim-2 --rate 0.1", "--out"},
              {Train() + "merge --out m.imrb", "buffers"},
              {Train() + "merge b.imrb", "--out"},
              {Train() + "learn --out p.json", "--buffer"},
              {Train() + "learn --buffer b.imrb", "--out"},
              {Train() + "learn --buffer b.imrb --out p.json extra", "extra"},
              {Train() + "evaluate --policy ttr --rates 0.1", "--scenario"},
              {Train() + "evaluate --scenario sim-2 --rates 0.1", "--policy"},
              {Train() + "evaluate --scenario sim-2 --policy ttr", "--rates"},
              {Train() + "cml --scenario sim-2 --out c", "--rates"},
              {Train() + "cml --rates 0.1 --out c", "--scenario"},
              {Train() + "cml --scenario sim-2 --rates 0.1", "--out"},
              {collect + "--bogus", "--bogus"},
              {collect + "--phases abc", "--phases"},
              {collect + "--phases 5 --phases 6", "--phases"},
              {collect + "--reward bogus", "--reward"},
              {collect + "--critic bogus", "--critic"},
              {collect + "--kind bogus", "--kind"},
              {Train() + "learn --buffer b.imrb --out p.json --critic bogus", "--critic"},
              {Train() + "learn --buffer b.imrb --out p.json --kind bogus", "--kind"},
              {Train() + "learn --buffer b.imrb --out p.json --checkpoint ''", "--checkpoint"},
              {Train() + "cml --scenario sim-2 --rates 0.1 --out c --reward bogus", "--reward"},
              {Train() + "cml --scenario sim-2 --rates 0.1 --out c --critic bogus", "--critic"},
              {Train() + "cml --scenario sim-2 --rates 0.1 --out c --kind bogus", "--kind"},
              {Train() + "cml --scenario sim-2 --rates 0.1 --out ''", "--out"},
              {Train() + "cml --scenario sim-2 --rates 0.1 --out c --from-buffer ''",
               "--from-buffer"},
          },
          {{"b.imrb", BufferBytes(8)}}));
}

// Rule 9: no bound is printed as DBL_MAX, and --help still exits 0.
TEST(TrainBadInput, Rule9BoundsAreReadableAndHelpExitsZero) {
  for (const std::string args : {"collect --scenario sim-2 --rate -1 --out b.imrb",
                                 "collect --scenario sim-2 --rate 1e308 --out b.imrb",
                                 "evaluate --scenario sim-2 --policy ttr --rates -1",
                                 "cml --scenario sim-2 --rates -1 --out c"}) {
    const auto r = testing::RunCommand("cd '" + testing::FreshTempDir("dbl").string() + "' && " +
                                       Train() + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_EQ(r.output.find("1.79769"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("179769313"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("to 10 robots/lane/s"), std::string::npos) << r.output;
  }
  for (const std::string sub : {"", "collect ", "merge ", "learn ", "evaluate ", "cml "}) {
    const auto r = testing::RunCommand(Train() + sub + "--help");
    EXPECT_EQ(r.exit_code, 0) << sub << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
  }
  // The bounds are in --help.
  EXPECT_NE(testing::RunCommand(Train() + "cml --help").output.find("1 ... 100000"),
            std::string::npos);
}

// The example of issue 31: cml --phases 0 used to create its directory and
// then fail, after which every run with other settings was refused. Now it
// leaves nothing, and the corrected command runs.
TEST(TrainBadInput, RefusedCmlLeavesNoDirectoryAndTheCorrectedRunWorks) {
  const fs::path dir = testing::FreshTempDir("cml");
  std::ofstream(dir / "short.toml") << ShortScenario();
  const std::string cd = "cd '" + dir.string() + "' && ";
  const std::string cml = Train() +
                          "cml --scenario short.toml --rates 0.15 --reward progress "
                          "--policies 1 --iterations 3 --validation-streams 1 -j 1 ";
  const auto refused = testing::RunCommand(cd + cml + "--phases 0 --out c");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_FALSE(fs::exists(dir / "c"));
  const auto ran = testing::RunCommand(cd + cml + "--phases 4 --out c");
  EXPECT_EQ(ran.exit_code, 0) << ran.output;
  ASSERT_TRUE(fs::exists(dir / "c/best.policy.json"));
  LoadLearnedPolicy((dir / "c/best.policy.json").string());
}

// --overwrite replaces an existing --out, atomically: no temporary is left,
// and a file beside a checkpoint (once clobbered as C.tmp) is kept.
TEST(TrainBadInput, OverwriteReplacesTheOutputAndNothingElse) {
  const fs::path dir = testing::FreshTempDir("overwrite");
  std::ofstream(dir / "short.toml") << ShortScenario();
  for (const char* f : {"b.imrb", "m.imrb", "p.json", "c.ckpt.tmp"})
    std::ofstream(dir / f) << "the user's\n";
  const std::string cd = "cd '" + dir.string() + "' && ";
  auto run = [&](const std::string& args) {
    const auto r = testing::RunCommand(cd + Train() + args);
    EXPECT_EQ(r.exit_code, 0) << args << ": " << r.output;
  };
  run("collect --scenario short.toml --rate 0.15 --phases 3 --reward progress --out b.imrb "
      "--overwrite");
  ASSERT_EQ(ParseReplayBuffer(testing::Slurp(dir / "b.imrb"), "b").transitions.size(), 3u);
  run("merge b.imrb b.imrb --out m.imrb --overwrite");
  EXPECT_EQ(LoadReplayBuffer((dir / "m.imrb").string()).transitions.size(), 6u);
  run("learn --buffer m.imrb --iterations 4 --checkpoint c.ckpt --checkpoint-every 1 "
      "--out p.json --overwrite");
  EXPECT_EQ(LoadLearnedPolicy((dir / "p.json").string()).n_r,
            LoadReplayBuffer((dir / "m.imrb").string()).header.n_r);
  EXPECT_FALSE(fs::exists(dir / "c.ckpt"));  // its own checkpoint, removed at the end
  EXPECT_EQ(testing::Slurp(dir / "c.ckpt.tmp"), "the user's\n");
  for (const auto& [path, bytes] : testing::Tree(dir))
    EXPECT_NE(path.front(), '.') << path << " was left behind";
}

// Issue 31, rule 5: an interrupt ends collect and learn within a second and
// leaves no staged output behind (OutputFile's temporary goes with it).
TEST(TrainBadInput, Rule5AnInterruptEndsCollectAndLearnAndLeavesNothing) {
  const auto dir = testing::FreshTempDir("interrupt");
  ASSERT_EQ(testing::RunCommand("cd '" + dir.string() + "' && " + Train() +
                                "collect --scenario sim-2 --rate 0.15 --phases 20 --out b.imrb")
                .exit_code,
            0);
  const auto before = testing::Tree(dir);
  const std::vector<std::vector<std::string>> commands = {
      {"collect", "--scenario", "sim-2", "--rate", "0.15", "--phases", "100000", "--out", "c.imrb"},
      {"learn", "--buffer", "b.imrb", "--iterations", "10000000", "--out", "p.json"},
  };
  for (const auto& args : commands) {
    SCOPED_TRACE(args.front());
    const auto r = testing::InterruptAfter(INTMAN_TRAIN_EXE, args, dir, 3.0, SIGTERM);
    EXPECT_LT(r.after_signal_s, 1.0);
    ASSERT_TRUE(r.exited) << "killed by signal " << r.status;
    EXPECT_EQ(r.status, 128 + SIGTERM);
    EXPECT_TRUE(testing::Tree(dir) == before) << "it left something, or changed a file";
  }
}

}  // namespace
}  // namespace intman::training
