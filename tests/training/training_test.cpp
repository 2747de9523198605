// intman-train's pieces: the environment and reward (14), replay buffers,
// MAJA-DDPG, and the policy files it writes as the controller evaluates them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "cml_procedure.hpp"
#include "collector.hpp"
#include "intman/learned_policy.hpp"
#include "intman/stream_metrics.hpp"
#include "maja_ddpg.hpp"
#include "replay_buffer.hpp"
#include "run_helpers.hpp"
#include "training_files.hpp"
#include "util/data_paths.hpp"

namespace intman::training {
namespace {

namespace fs = std::filesystem;

// Short Sim-2 streams (60 s) at a high rate.
ScenarioConfig ShortSim2(double rate, uint64_t seed) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.timing.duration_s = 60;
  sc.timing.warmup_s = 0;
  return AtRate(sc, rate, seed);
}

// A buffer of a few short streams, acted on by a fixed random-index actor.
ReplayBuffer SmallBuffer(uint64_t seed, int streams) {
  NetworkCache networks;
  const ScenarioConfig base = ShortSim2(0.18, seed);
  const ScenarioLayout layout = LayoutOf(base, networks);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  const ActFunction act = [&](const std::vector<float>&, int n_real) {
    std::vector<float> a(static_cast<size_t>(layout.n_r), 0.0f);
    for (int i = 0; i < n_real; ++i) a[i] = u(rng);
    return a;
  };
  ReplayBuffer b;
  b.header.scenario = layout.scenario;
  b.header.rates = {0.18};
  b.header.n_r = layout.n_r;
  b.header.scales = layout.scales;
  b.header.seed = seed;
  for (int s = 0; s < streams; ++s) {
    CollectedStream c = CollectStream(ShortSim2(0.18, seed * 100 + s), layout, networks, act);
    for (auto& t : c.transitions) b.transitions.push_back(std::move(t));
  }
  b.header.count = static_cast<long>(b.transitions.size());
  return b;
}

TEST(Reward, IsEquation14) {
  // Two robots in V_c (priorities 2, 1; 10 m and 6 m in T_r), one deferred
  // after 3 m: (2*10 + 1*6 - 5*9) / 3.
  EXPECT_DOUBLE_EQ(PhaseReward({true, true, false}, {2, 1, 4}, {10, 6, 99}, {1, 1, 3}, 5),
                   (20.0 + 6.0 - 45.0) / 3.0);
}

// The progress reward's undiscounted return over a stream is the stream's J:
// every robot begins its coordinated phase once, and brings its share then.
TEST(Reward, ProgressSumsToTheStreamsObjective) {
  EXPECT_DOUBLE_EQ(ProgressReward({true, false, true}, {2, 4, 1}, {10, 99, 6}), 26.0);
  NetworkCache networks;
  const ScenarioConfig sc = ShortSim2(0.15, 21);
  const ScenarioLayout layout = LayoutOf(sc, networks, RewardKind::kProgress);
  const ActFunction act = [&](const std::vector<float>& state, int n_real) {
    std::vector<float> a(static_cast<size_t>(layout.n_r), 0.0f);
    for (int i = 0; i < n_real; ++i) a[i] = state[i * kFeatureCount + 1];  // by speed
    return a;
  };
  // J over every robot of the stream, whenever it arrived.
  struct AllRobots final : RunObserver {
    void OnFinish(const std::map<int, RobotRecord>& robots, const RunResult&) override {
      metrics = intman::EvaluateStream(robots, 0.0, 1e9, horizon_s);
    }
    double horizon_s = 0;
    StreamMetrics metrics;
  } all;
  all.horizon_s = sc.timing.horizon_s;
  const CollectedStream c = CollectStream(sc, layout, networks, act, {&all});
  double sum = 0;
  for (const Transition& t : c.transitions) sum += t.reward;
  ASSERT_EQ(all.metrics.counted_robots, c.result.robots_admitted);
  ASSERT_GT(all.metrics.counted_robots, 10);
  EXPECT_NEAR(sum, all.metrics.objective, 1e-5 * all.metrics.objective);
}

TEST(Collector, RecordsOneTupleForEveryPhaseWithPendingRobots) {
  const ReplayBuffer b = SmallBuffer(3, 1);
  ASSERT_GT(b.transitions.size(), 5u);
  // N_r of the built warehouse network, whose padded approaches are a little
  // shorter than the paper's 7 m (docs/design.md §2.3): 76, not 80.
  NetworkCache networks;
  const ScenarioConfig sc = ShortSim2(0.18, 3);
  EXPECT_EQ(b.header.n_r, MaxPendingRobots(networks.Get(sc)->intersection().geometry, 0.75));
  EXPECT_EQ(b.header.n_r, 76);
  const int n_r = b.header.n_r;
  const size_t width = static_cast<size_t>(n_r) * kFeatureCount;
  for (size_t k = 0; k < b.transitions.size(); ++k) {
    const Transition& t = b.transitions[k];
    ASSERT_EQ(t.state.size(), width);
    ASSERT_GE(t.n_real, 1);
    // Rows past the real robots are pseudo robots; their actions are 0.
    for (int r = t.n_real; r < n_r; ++r) {
      for (int i = 0; i < kFeatureCount; ++i)
        ASSERT_EQ(t.state[r * kFeatureCount + i], static_cast<float>(PseudoRobotFeatures()[i]));
      ASSERT_EQ(t.action[r], 0.0f);
    }
    // Real robots have entered the RoI: distance covered >= 0.
    for (int r = 0; r < t.n_real; ++r) ASSERT_GE(t.state[r * kFeatureCount], -1e-6f);
    // s' is the next tuple's s; the last one is final.
    if (k + 1 < b.transitions.size()) {
      EXPECT_FALSE(t.done);
      EXPECT_EQ(t.next_state, b.transitions[k + 1].state);
      EXPECT_EQ(t.n_real_next, b.transitions[k + 1].n_real);
    } else {
      EXPECT_TRUE(t.done);
      EXPECT_EQ(t.n_real_next, 0);
    }
  }
}

TEST(ReplayBuffer, RoundTripsAndRefusesBadFilesInOneLine) {
  const ReplayBuffer b = SmallBuffer(4, 1);
  const std::string bytes = SerializeReplayBuffer(b);
  const ReplayBuffer back = ParseReplayBuffer(bytes, "mem");
  ASSERT_EQ(back.transitions.size(), b.transitions.size());
  EXPECT_EQ(back.transitions.back().state, b.transitions.back().state);
  EXPECT_EQ(back.transitions.front().reward, b.transitions.front().reward);
  EXPECT_EQ(SerializeReplayBuffer(back), bytes);
  auto refused = [](const std::string& data, const std::string& says) {
    try {
      ParseReplayBuffer(data, "buf.imrb");
      ADD_FAILURE() << "accepted: " << says;
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_EQ(what.rfind("buf.imrb: ", 0), 0u) << what;
      EXPECT_NE(what.find(says), std::string::npos) << what;
    }
  };
  refused("", "magic");
  refused("PK\x03\x04 not a buffer", "magic");
  for (size_t cut : {size_t{10}, size_t{30}, bytes.size() / 2, bytes.size() - 1})
    refused(bytes.substr(0, cut), "truncated");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  refused(flipped, "CRC");
  std::string version = bytes;
  version[4] = 2;
  refused(version, "version 2");
  ReplayBuffer other = b;
  other.header.feature_layout = "remark6-v0";
  refused(SerializeReplayBuffer(other), "feature_layout");
}

TEST(ReplayBuffer, MergesOnlyOneLayout) {
  const ReplayBuffer a = SmallBuffer(5, 1);
  ReplayBuffer b = a;
  b.header.rates = {0.2};
  const ReplayBuffer m = MergeReplayBuffers({a, b}, {"a", "b"});
  EXPECT_EQ(m.transitions.size(), 2 * a.transitions.size());
  EXPECT_EQ(m.header.rates, (std::vector<double>{0.18, 0.2}));
  b.header.scales.divisor[0] = 99;
  EXPECT_THROW(MergeReplayBuffers({a, b}, {"a", "b"}), std::invalid_argument);
}

// The controller's Eigen evaluation of an exported actor gives libtorch's
// indices, on 10,000 random feature sets, for both kinds of actor.
TEST(MajaDdpg, EigenGivesLibtorchsIndices) {
  for (LearnedPolicyKind kind : {LearnedPolicyKind::kShared, LearnedPolicyKind::kCentral}) {
    DdpgConfig c;
    c.kind = kind;
    c.n_r = 12;
    c.seed = 11;
    MajaDdpg learner(c);
    FeatureScales unit;
    unit.divisor.fill(1.0);
    const LearnedPolicyModel model = learner.ExportPolicy(unit, "{}");
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f);
    std::uniform_int_distribution<int> count(1, c.n_r);
    double worst = 0;
    for (int trial = 0; trial < 10000; ++trial) {
      const int n = count(rng);
      std::vector<FeatureVector> raw(static_cast<size_t>(n));
      for (auto& f : raw)
        for (double& x : f) x = u(rng);
      const std::vector<double> joint = JointState(raw, unit, c.n_r);
      const std::vector<float> state(joint.begin(), joint.end());
      // The features as libtorch sees them, in float.
      std::vector<FeatureVector> as_float = raw;
      for (auto& f : as_float)
        for (double& x : f) x = static_cast<float>(x);
      const std::vector<double> torch_p = learner.RawIndices(state, n);
      const std::vector<double> eigen_p = model.Indices(as_float);
      ASSERT_EQ(torch_p.size(), eigen_p.size());
      for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(torch_p[i] - eigen_p[i]));
    }
    EXPECT_LE(worst, 1e-6) << (kind == LearnedPolicyKind::kShared ? "shared" : "central");
    std::printf("%s actor: max |libtorch - Eigen| over 10,000 feature sets = %.3g\n",
                kind == LearnedPolicyKind::kShared ? "shared" : "central", worst);
  }
}

TEST(MajaDdpg, ActIsASoftmaxOverTheRealRobots) {
  DdpgConfig c;
  c.n_r = 6;
  MajaDdpg learner(c);
  std::vector<float> state(6 * kFeatureCount, 0.3f);
  const std::vector<float> a = learner.Act(state, 4);
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(a[i], 0.0f);
    sum += a[i];
  }
  EXPECT_NEAR(sum, 1.0, 1e-6);
  EXPECT_EQ(a[4], 0.0f);
  EXPECT_EQ(a[5], 0.0f);
}

// Learning is deterministic given its seed, and a run resumed from a
// checkpoint writes the same file as one that was not interrupted.
TEST(MajaDdpg, LearningIsDeterministicAndResumesBitForBit) {
  const fs::path dir = testing::FreshTempDir("training_determinism");
  const std::string buffer = (dir / "b.imrb").string();
  SaveReplayBuffer(SmallBuffer(6, 2), buffer);
  LearnSettings l;
  l.buffer = buffer;
  l.iterations = 300;
  l.seed = 7;
  Learn(l, (dir / "a.json").string());
  Learn(l, (dir / "b.json").string());
  const std::string a = ReadWholeFile((dir / "a.json").string());
  EXPECT_EQ(a, ReadWholeFile((dir / "b.json").string()));
  // Interrupted at 150 (a checkpoint), then resumed to 300.
  l.checkpoint = (dir / "c.ckpt").string();
  l.checkpoint_every = 150;
  l.iterations = 150;
  {
    const ReplayBuffer data = LoadReplayBuffer(buffer);
    DdpgConfig dc;
    dc.n_r = data.header.n_r;
    dc.seed = 7;
    MajaDdpg learner(dc);
    learner.SetData(data.transitions);
    for (int i = 0; i < 150; ++i) learner.Update();
    learner.SaveCheckpoint(l.checkpoint);
  }
  l.iterations = 300;
  Learn(l, (dir / "c.json").string());
  EXPECT_EQ(ReadWholeFile((dir / "c.json").string()), a);
  EXPECT_FALSE(fs::exists(l.checkpoint));  // removed once the policy is written
  // Another seed learns another policy.
  l.checkpoint.clear();
  l.seed = 8;
  Learn(l, (dir / "d.json").string());
  EXPECT_NE(ReadWholeFile((dir / "d.json").string()), a);
  // The file says what made it.
  const LearnedPolicyModel m = LoadLearnedPolicy((dir / "a.json").string());
  EXPECT_NE(m.metadata_json.find("\"iterations\":300"), std::string::npos) << m.metadata_json;
  EXPECT_NE(m.metadata_json.find("libtorch"), std::string::npos);
}

}  // namespace
}  // namespace intman::training

namespace intman::training {
namespace {

// The whole procedure at a tiny scale: its files, the paper's rule for the
// best policy, a resumed run that redoes nothing, and the directories it
// refuses.
TEST(CmlProcedure, WritesItsStepsChoosesTheBestAndResumes) {
  const fs::path dir = testing::FreshTempDir("cml_procedure");
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.timing.duration_s = 60;
  sc.timing.warmup_s = 0;
  const std::string scenario = (dir / "short.toml").string();
  std::ofstream(scenario) << ScenarioToToml(sc);
  CmlSettings c;
  c.scenario = scenario;
  c.rates = {0.12, 0.18};
  c.phases = 15;
  c.policies = 2;
  c.iterations = 40;
  c.validation_streams = 1;
  c.reward = RewardKind::kProgress;
  c.progress = false;
  const fs::path out = dir / "cml";
  RunCml(c, out.string());
  for (const char* f : {"train.json", "buffers/rate-0.12.imrb", "buffers/rate-0.18.imrb",
                        "merged.imrb", "policies/seed-1001.policy.json",
                        "policies/seed-1002.policy.json", "validation.csv", "best.policy.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_TRUE(fs::is_empty(out / "checkpoints"));
  const ReplayBuffer merged = LoadReplayBuffer((out / "merged.imrb").string());
  EXPECT_EQ(merged.transitions.size(), 30u);
  EXPECT_EQ(merged.header.rates, c.rates);
  EXPECT_EQ(merged.header.reward, "progress");
  // The best is the policy with the highest sum over the rates of mean J.
  std::ifstream csv(out / "validation.csv");
  std::string line;
  std::getline(csv, line);
  std::map<std::string, double> sums;
  while (std::getline(csv, line)) {
    const auto a = line.find(','), b = line.rfind(',');
    sums[line.substr(0, a)] += std::stod(line.substr(b + 1));
  }
  ASSERT_EQ(sums.size(), 2u);
  const std::string best =
      sums.begin()->second >= sums.rbegin()->second ? sums.begin()->first : sums.rbegin()->first;
  EXPECT_EQ(ReadWholeFile((out / "best.policy.json").string()),
            ReadWholeFile((out / "policies" / best).string()));
  // Resumed: nothing is redone.
  const auto stamp = fs::last_write_time(out / "policies/seed-1001.policy.json");
  RunCml(c, out.string());
  EXPECT_EQ(fs::last_write_time(out / "policies/seed-1001.policy.json"), stamp);
  // Other settings, or a directory of someone else's, are refused untouched.
  CmlSettings other = c;
  other.iterations = 41;
  EXPECT_THROW(RunCml(other, out.string()), std::exception);
  const fs::path foreign = dir / "foreign";
  fs::create_directories(foreign);
  std::ofstream(foreign / "notes.txt") << "mine";
  EXPECT_THROW(RunCml(c, foreign.string()), std::exception);
  EXPECT_EQ(ReadWholeFile((foreign / "notes.txt").string()), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(foreign), fs::directory_iterator()), 1);
}

}  // namespace
}  // namespace intman::training
