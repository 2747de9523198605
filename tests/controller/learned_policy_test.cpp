// The features of Remark 6, N_r, the joint state, and learned policy files as
// the controller reads and evaluates them (Eigen). Agreement with libtorch is
// tested in tests/training/.
#include "intman/learned_policy.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "fixtures.hpp"
#include "intman/policy_registry.hpp"
#include "run_helpers.hpp"

namespace intman {
namespace {

using testing::PaperGeometry;
using testing::PaperRobot;

PendingRobot Pending(int id, int lane, double x, double v, double t_arrival, double priority = 1) {
  PendingRobot r;
  r.params = PaperRobot(id, lane, priority);
  r.state = {x, v};
  r.t_arrival = t_arrival;
  return r;
}

// A small shared network with known weights: 10 -> 2 (ReLU) -> 1 (linear).
LearnedPolicyModel SmallModel() {
  LearnedPolicyModel m;
  m.n_r = 80;
  for (int i = 0; i < kFeatureCount; ++i) m.scales.divisor[i] = 1.0 + i;
  DenseLayer a;
  a.weight = Eigen::MatrixXd::Zero(2, kFeatureCount);
  a.weight(0, 0) = 1.0;   // distance covered
  a.weight(1, 2) = 0.5;   // priority
  a.weight(1, 1) = -2.0;  // speed
  a.bias = Eigen::Vector2d(0.25, 0.0);
  a.activation = Activation::kRelu;
  DenseLayer b;
  b.weight = Eigen::RowVector2d(3.0, 1.0);
  b.bias = Eigen::VectorXd::Constant(1, -1.0);
  m.network.layers = {a, b};
  m.metadata_json = R"({"scenario":"test"})";
  return m;
}

TEST(RobotFeatures, FollowRemark6) {
  const Geometry g = PaperGeometry();
  CoordinationSnapshot s;
  s.geometry = &g;
  s.t = 12.0;
  // Lane 1: a front robot and two followers; lane 3: one robot.
  s.pending = {Pending(1, 1, -3.0, 1.0, 8.0, 4), Pending(2, 1, -4.5, 0.5, 10.0),
               Pending(3, 1, -6.0, 0.0, 11.5), Pending(4, 3, -2.0, 0.8, 9.0, 2)};
  // A scheduled robot on a lane that conflicts with lane 1 (and 3?) exits at 15 s.
  RobotParams sched = PaperRobot(9, 2);
  s.scheduled = {{sched, nullptr, 15.0}};
  const auto f = RobotFeatures(s);
  ASSERT_EQ(f.size(), 4u);
  EXPECT_DOUBLE_EQ(f[0][0], 4.0);  // 7 m approach - 3 m to go
  EXPECT_DOUBLE_EQ(f[0][1], 1.0);
  EXPECT_DOUBLE_EQ(f[0][2], 4.0);
  EXPECT_DOUBLE_EQ(f[0][3], 1.0);
  EXPECT_DOUBLE_EQ(f[0][4], 1.5);
  EXPECT_DOUBLE_EQ(f[0][5], 2.0);
  EXPECT_DOUBLE_EQ(f[0][6], 4.0);  // 12 - 8
  EXPECT_DOUBLE_EQ(f[0][7], g.Conflict(1, 2) ? 3.0 : 0.0);
  EXPECT_DOUBLE_EQ(f[0][8], 2.0);  // two followers
  EXPECT_DOUBLE_EQ(f[0][9], 1.5);  // (-3 - -6) / 2
  EXPECT_DOUBLE_EQ(f[1][8], 1.0);
  EXPECT_DOUBLE_EQ(f[1][9], 1.5);
  EXPECT_DOUBLE_EQ(f[2][8], 0.0);
  EXPECT_DOUBLE_EQ(f[2][9], 0.0);
  EXPECT_DOUBLE_EQ(f[3][7], g.Conflict(3, 2) ? 3.0 : 0.0);
  EXPECT_DOUBLE_EQ(f[3][8], 0.0);
  // A wait ending before kT_c counts as none.
  s.scheduled = {{sched, nullptr, 11.0}};
  EXPECT_DOUBLE_EQ(RobotFeatures(s)[0][7], 0.0);
}

// The snapshot of FollowRemark6, on `g` with every length times `k` and every
// speed and acceleration bound times `k` (times unchanged).
CoordinationSnapshot ScaledSnapshot(const Geometry& g, double k) {
  CoordinationSnapshot s;
  s.geometry = &g;
  s.t = 12.0;
  s.pending = {Pending(1, 1, -3.0, 1.0, 8.0, 4), Pending(2, 1, -4.5, 0.5, 10.0),
               Pending(3, 1, -6.0, 0.0, 11.5), Pending(4, 3, -2.0, 0.8, 9.0, 2)};
  for (PendingRobot& r : s.pending) {
    r.state.x *= k;
    r.state.v *= k;
    r.params.length_m *= k;
    r.params.vmax_mps *= k;
    r.params.umax_mps2 *= k;
    r.params.umin_mps2 *= k;
  }
  s.scheduled = {{PaperRobot(9, 2), nullptr, 15.0}};
  return s;
}

Geometry Scaled(const Geometry& g, double k) {
  std::vector<LaneGeometry> lanes = g.lanes();
  for (LaneGeometry& l : lanes) {
    l.approach_length_m *= k;
    l.intersection_length_m *= k;
    l.exit_length_m *= k;
    l.width_m *= k;
  }
  return Geometry(lanes);
}

TEST(RobotFeatures, TheJunctionLayoutIsRemark6MadeDimensionless) {
  const Geometry g = PaperGeometry();
  const CoordinationSnapshot s = ScaledSnapshot(g, 1.0);
  const auto r6 = RobotFeatures(s);
  const auto f = RobotFeatures(s, FeatureLayout::kJunction);
  ASSERT_EQ(f.size(), 4u);
  const double w1 = g.lane(1).intersection_length_m;
  EXPECT_DOUBLE_EQ(f[0][0], 4.0 / 7.0);  // 4 m of the 7 m approach
  EXPECT_DOUBLE_EQ(f[0][1], 1.0 / 1.5);
  EXPECT_DOUBLE_EQ(f[0][2], 4.0);
  EXPECT_DOUBLE_EQ(f[0][3], 4.0 / 7.0);  // lane 1 conflicts with 3, 6, 7, 8 of 7 others
  EXPECT_DOUBLE_EQ(f[0][4], (w1 + 0.75 + 3.0) / 1.5);
  EXPECT_DOUBLE_EQ(f[0][5], 1.5 / 2.0);
  EXPECT_DOUBLE_EQ(f[0][6], r6[0][6]);
  EXPECT_DOUBLE_EQ(f[0][7], r6[0][7]);
  EXPECT_DOUBLE_EQ(f[0][8], 2.0 / 10.0);  // two followers; floor(7 / 0.75) + 1 fit
  EXPECT_DOUBLE_EQ(f[0][9], 1.5 / 7.0);
  EXPECT_DOUBLE_EQ(f[3][3], static_cast<double>(g.lane(3).conflicts.size()) / 7.0);
  EXPECT_DOUBLE_EQ(f[2][8], 0.0);
}

// The point of the layout: a junction twice the size, with robots twice as
// fast and strong, reads the same.
TEST(RobotFeatures, TheJunctionLayoutReadsAJunctionTwiceTheSizeTheSame) {
  const Geometry g = PaperGeometry(), g2 = Scaled(g, 2.0);
  const auto a = RobotFeatures(ScaledSnapshot(g, 1.0), FeatureLayout::kJunction);
  const auto b = RobotFeatures(ScaledSnapshot(g2, 2.0), FeatureLayout::kJunction);
  ASSERT_EQ(a.size(), b.size());
  for (size_t r = 0; r < a.size(); ++r)
    for (int i = 0; i < kFeatureCount; ++i)
      EXPECT_NEAR(a[r][i], b[r][i], 1e-12)
          << "robot " << r << ", " << FeatureNames(FeatureLayout::kJunction)[i];
  // Remark 6's do not: distances and speeds double.
  EXPECT_DOUBLE_EQ(RobotFeatures(ScaledSnapshot(g2, 2.0))[0][0],
                   2 * RobotFeatures(ScaledSnapshot(g, 1.0))[0][0]);
}

TEST(RobotFeatures, EachLayoutHasItsIdAndNames) {
  EXPECT_EQ(FeatureLayoutOf("remark6-v1"), FeatureLayout::kRemark6);
  EXPECT_EQ(FeatureLayoutOf("junction-v1"), FeatureLayout::kJunction);
  EXPECT_THROW(FeatureLayoutOf("remark6-v0"), std::invalid_argument);
  EXPECT_EQ(FeatureNames(FeatureLayout::kJunction)[3], "conflict_fraction");
  const FeatureScales s = FeatureScales::ForAnyJunction(5.0, 6.0, 60.0);
  EXPECT_EQ(s.layout, FeatureLayout::kJunction);
  EXPECT_EQ(s.divisor, (FeatureVector{1, 1, 5, 1, 6, 6, 60, 60, 1, 1}));
  EXPECT_THROW(FeatureScales::ForAnyJunction(5.0, 0.0, 60.0), std::invalid_argument);
}

TEST(RobotFeatures, NrComesFromTheGeometry) {
  // floor(7 / 0.75) + 1 = 10 robots per 7 m approach, 8 lanes: the 80 of the
  // paper's code.
  EXPECT_EQ(MaxPendingRobots(PaperGeometry(), 0.75), 80);
  EXPECT_EQ(MaxPendingRobots(PaperGeometry(), 1.0), 64);
  EXPECT_THROW(MaxPendingRobots(PaperGeometry(), 0.0), std::invalid_argument);
}

TEST(RobotFeatures, JointStateIsPaddedWithPseudoRobots) {
  FeatureScales scales;
  scales.divisor.fill(2.0);
  FeatureVector a{};
  a.fill(4.0);
  const std::vector<double> s = JointState({a}, scales, 3);
  ASSERT_EQ(s.size(), 3u * kFeatureCount);
  for (int i = 0; i < kFeatureCount; ++i) EXPECT_DOUBLE_EQ(s[i], 2.0);
  for (int r = 1; r < 3; ++r)
    for (int i = 0; i < kFeatureCount; ++i)
      EXPECT_DOUBLE_EQ(s[r * kFeatureCount + i], PseudoRobotFeatures()[i]);
  EXPECT_THROW(JointState({a, a, a, a}, scales, 3), std::length_error);
}

TEST(LearnedPolicy, SharedIndicesAreTheNetworkOfEachRobotsScaledFeatures) {
  const LearnedPolicyModel m = SmallModel();
  FeatureVector f{};
  f[0] = 3.0;  // /1 -> 3
  f[1] = 1.0;  // /2 -> 0.5
  f[2] = 6.0;  // /3 -> 2
  // h = relu(3 + 0.25) = 3.25, relu(0.5*2 - 2*0.5) = 0 -> 3 * 3.25 - 1
  EXPECT_DOUBLE_EQ(m.Indices({f})[0], 8.75);
  // Pseudo robots never change the real robots' order: each index is its own
  // robot's alone, whatever else is in V_p.
  FeatureVector g{};
  g[2] = 15.0;
  const auto one = m.Indices({f});
  const auto two = m.Indices({g, f});
  EXPECT_EQ(two[1], one[0]);
}

TEST(LearnedPolicy, FileRoundTripsBitForBit) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  LearnedPolicyModel m = SmallModel();
  for (auto& l : m.network.layers) {
    for (long i = 0; i < l.weight.size(); ++i) l.weight.data()[i] = n(rng) * 1e-3;
    for (long i = 0; i < l.bias.size(); ++i) l.bias[i] = n(rng);
  }
  const std::string text = SerializeLearnedPolicy(m);
  const LearnedPolicyModel back = ParseLearnedPolicy(text, "mem");
  ASSERT_EQ(back.network.layers.size(), m.network.layers.size());
  for (size_t i = 0; i < m.network.layers.size(); ++i) {
    EXPECT_EQ(back.network.layers[i].weight, m.network.layers[i].weight);
    EXPECT_EQ(back.network.layers[i].bias, m.network.layers[i].bias);
    EXPECT_EQ(back.network.layers[i].activation, m.network.layers[i].activation);
  }
  EXPECT_TRUE(back.scales == m.scales);
  EXPECT_EQ(back.n_r, 80);
  EXPECT_EQ(SerializeLearnedPolicy(back), text);
  // The junction layout's file names it and its features, and keeps it.
  m.scales = FeatureScales::ForAnyJunction(5.0, 6.0, 60.0);
  const std::string junction = SerializeLearnedPolicy(m);
  EXPECT_NE(junction.find("\"junction-v1\""), std::string::npos);
  EXPECT_NE(junction.find("\"conflict_fraction\""), std::string::npos);
  EXPECT_TRUE(ParseLearnedPolicy(junction, "mem").scales == m.scales);
}

TEST(LearnedPolicy, BadFilesGiveOneLineNamingTheField) {
  const std::string good = SerializeLearnedPolicy(SmallModel());
  auto replaced = [&good](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {good.substr(0, good.size() / 2), "not JSON"},
      {"[1, 2]", "not a JSON object"},
      {replaced("\"version\": 1", "\"version\": 2"), "version"},
      {replaced("remark6-v1", "remark6-v0"), "feature_layout"},
      {replaced("remark6-v1", "junction-v1"), "features[0]"},  // remark6's names
      {replaced("\"shared\"", "\"mixed\""), "kind"},
      {replaced("\"relu\"", "\"tanh\""), "activation"},
      {replaced("\"n_r\": 80", "\"n_r\": 0"), "n_r"},
      {replaced("\"distance_covered_m\"", "\"distance\""), "features[0]"},
      {replaced("0.25", "\"x\""), "bias"},               // 0.25 is only a bias
      {replaced("1.0", "-1.0"), "feature_divisors[0]"},  // the first key, sorted
      {replaced("\"format\": \"intman-policy\"", "\"format\": \"other\""), "format"},
  };
  for (const auto& [text, field] : cases) {
    try {
      ParseLearnedPolicy(text, "bad.policy.json");
      ADD_FAILURE() << "accepted a file with a bad " << field;
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_EQ(what.rfind("bad.policy.json: ", 0), 0u) << what;
      EXPECT_NE(what.find(field), std::string::npos) << what;
    }
  }
  // A central policy's last layer gives N_r outputs, a shared one's one.
  LearnedPolicyModel wrong = SmallModel();
  wrong.network.layers.back().weight = Eigen::MatrixXd::Ones(3, 2);
  wrong.network.layers.back().bias = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(ParseLearnedPolicy(SerializeLearnedPolicy(wrong), "x"), std::invalid_argument);
}

TEST(LearnedPolicy, RegistryMakesCmlFromItsFileOrTheScenarios) {
  const auto dir = testing::FreshTempDir("learned_policy_registry");
  const std::string file = (dir / "p.policy.json").string();
  std::ofstream(file) << SerializeLearnedPolicy(SmallModel());
  const Geometry g = PaperGeometry();
  CoordinationSnapshot s;
  s.geometry = &g;
  s.t = 6.0;
  s.pending = {Pending(1, 1, -3.0, 1.0, 2.0), Pending(2, 4, -1.0, 0.2, 1.0, 5)};
  const PolicyRegistry r = BuiltinPolicies();
  auto by_file = r.Make(PolicySpec::Parse("cml:file=" + file), {1, {}});
  auto by_scenario = r.Make(PolicySpec::Parse("cml"), {1, file});
  EXPECT_EQ(by_file->name(), "cml");
  EXPECT_EQ(by_file->Indices(s), SmallModel().Indices(RobotFeatures(s)));
  EXPECT_EQ(by_scenario->Indices(s), by_file->Indices(s));
  // A policy of the junction layout reads the junction features.
  LearnedPolicyModel junction = SmallModel();
  junction.scales = FeatureScales::ForAnyJunction(5.0, 6.0, 60.0);
  const std::string junction_file = (dir / "j.policy.json").string();
  std::ofstream(junction_file) << SerializeLearnedPolicy(junction);
  auto by_junction_file = r.Make(PolicySpec::Parse("cml:file=" + junction_file), {1, {}});
  EXPECT_EQ(by_junction_file->Indices(s),
            junction.Indices(RobotFeatures(s, FeatureLayout::kJunction)));
  EXPECT_NE(by_junction_file->Indices(s), junction.Indices(RobotFeatures(s)));
  try {
    r.Make(PolicySpec::Parse("cml"), {1, {}});
    ADD_FAILURE() << "made cml without a file";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("policy_file"), std::string::npos) << e.what();
  }
  // Without a file of its own or the scenario's, cml runs the general policy
  // (docs/design.md §8.6); the scenario's file and file= come first, and
  // cmlcen has no general policy.
  auto general = r.Make(PolicySpec::Parse("cml"), {1, {}, junction_file});
  EXPECT_EQ(general->Indices(s), by_junction_file->Indices(s));
  ASSERT_NE(by_junction_file->Indices(s), by_file->Indices(s));  // else the order is not seen
  auto scenario_first = r.Make(PolicySpec::Parse("cml"), {1, file, junction_file});
  EXPECT_EQ(scenario_first->Indices(s), by_file->Indices(s));
  auto file_first = r.Make(PolicySpec::Parse("cml:file=" + file), {1, {}, junction_file});
  EXPECT_EQ(file_first->Indices(s), by_file->Indices(s));
  EXPECT_THROW(r.Make(PolicySpec::Parse("cmlcen"), {1, {}, junction_file}), std::invalid_argument);
  // A shared file is not a central policy.
  EXPECT_THROW(r.Make(PolicySpec::Parse("cmlcen:file=" + file), {1, {}}), std::invalid_argument);
  EXPECT_THROW(r.Make(PolicySpec::Parse("cml:file=" + (dir / "none.json").string()), {1, {}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace intman
