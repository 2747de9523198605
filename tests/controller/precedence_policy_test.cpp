#include "intman/precedence_policy.hpp"

#include <gtest/gtest.h>

#include <set>

#include "intman/policy_registry.hpp"

namespace intman {
namespace {

PendingRobot Robot(int id, double x, double v, double t_arrival = 0.0) {
  PendingRobot r;
  r.params.id = id;
  r.params.lane = id;
  r.state = {x, v};
  r.t_arrival = t_arrival;
  return r;
}

CoordinationSnapshot Snapshot(std::vector<PendingRobot> robots) {
  CoordinationSnapshot s;
  s.pending = std::move(robots);
  return s;
}

TEST(PrecedencePolicy, HeuristicsFollowTheirDefinitions) {
  // d = 4 m at 2 m/s and d = 1 m at 0.25 m/s.
  const auto s = Snapshot({Robot(1, -4.0, 2.0, 3.0), Robot(2, -1.0, 0.25, 1.0)});
  EXPECT_EQ(MakePolicy("ttr", 1)->Indices(s), (std::vector<double>{-2.0, -4.0}));
  EXPECT_EQ(MakePolicy("pdt", 1)->Indices(s), (std::vector<double>{-8.0, -4.0}));
  EXPECT_EQ(MakePolicy("cdt", 1)->Indices(s), (std::vector<double>{-3.0, -2.5}));
  EXPECT_EQ(MakePolicy("cfifo", 1)->Indices(s), (std::vector<double>{-3.0, -1.0}));
  EXPECT_EQ(MakePolicy("fcfs", 1)->Indices(s), (std::vector<double>{-3.0, -1.0}));
}

TEST(PrecedencePolicy, StoppedRobotUsesTheSpeedFloor) {
  const auto s = Snapshot({Robot(1, -2.0, 0.0)});
  EXPECT_DOUBLE_EQ(MakePolicy("ttr", 1)->Indices(s)[0], -2.0 / 1e-6);
}

TEST(PrecedencePolicy, OnlyFcfsSchedulesOnArrival) {
  const PolicyRegistry registry = BuiltinPolicies();
  for (const PolicyEntry& e : registry.entries())
    if (!e.needs_file)  // learned policies: learned_policy_test.cpp
      EXPECT_EQ(MakeStrategy(e.name, 1)->schedules_on_arrival(), e.name == "fcfs") << e.name;
}

TEST(PrecedencePolicy, RandomIsSeededAndUniform) {
  std::vector<PendingRobot> many;
  for (int i = 0; i < 1000; ++i) many.push_back(Robot(i + 1, -1.0, 1.0));
  const auto s = Snapshot(many);
  const auto a = MakePolicy("random", 7)->Indices(s);
  const auto b = MakePolicy("random", 7)->Indices(s);
  const auto c = MakePolicy("random", 8)->Indices(s);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  double mean = 0;
  for (double p : a) {
    EXPECT_GE(p, 0.0);
    EXPECT_LT(p, 1.0);
    mean += p / static_cast<double>(a.size());
  }
  EXPECT_NEAR(mean, 0.5, 0.05);
  EXPECT_EQ(std::set<double>(a.begin(), a.end()).size(), a.size());
}

TEST(PrecedencePolicy, UnknownNameListsTheKnownOnes) {
  try {
    MakePolicy("fastest", 1);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fastest"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("ttr"), std::string::npos);
  }
}

TEST(PolicyRegistry, ListsEveryPolicyWithADescription) {
  const PolicyRegistry r = BuiltinPolicies();
  EXPECT_EQ(r.Names(),
            (std::vector<std::string>{"fcfs", "cfifo", "ttr", "pdt", "cdt", "ocp", "bestseq",
                                      "combined", "random", "cml", "cmlcen"}));
  for (const PolicyEntry& e : r.entries()) {
    EXPECT_FALSE(e.description.empty()) << e.name;
    // Each is a policy of indices or a strategy of its own, not both.
    EXPECT_NE(static_cast<bool>(e.make), static_cast<bool>(e.make_strategy)) << e.name;
    if (e.needs_file) {  // made from their files in learned_policy_test.cpp
      EXPECT_THROW(r.Make(PolicySpec::Parse(e.name), {7, {}}), std::invalid_argument);
      continue;
    }
    if (e.make) EXPECT_EQ(r.Make(PolicySpec::Parse(e.name), {7, {}})->name(), e.name);
    EXPECT_EQ(r.MakeStrategy(PolicySpec::Parse(e.name), {7, {}})->name(), e.name);
  }
}

TEST(PolicyRegistry, ParsesSpecsWithNamedParameters) {
  const PolicySpec s = PolicySpec::Parse("cml:file=policies/sim2.policy,temperature=0.5");
  EXPECT_EQ(s.name, "cml");
  EXPECT_EQ(s.parameters.at("file"), "policies/sim2.policy");
  EXPECT_EQ(s.parameters.at("temperature"), "0.5");
  EXPECT_EQ(s.ToString(), "cml:file=policies/sim2.policy,temperature=0.5");
  EXPECT_TRUE(PolicySpec::Parse("ttr").parameters.empty());
  for (const char* bad : {"", ":file=x", "cml:file", "cml:=x", "cml:a=1,a=2", "cml:a=1,"})
    EXPECT_THROW(PolicySpec::Parse(bad), std::invalid_argument) << bad;
}

TEST(PolicyRegistry, NamesTheUnknownPolicyOrParameterAndWhatIsKnown) {
  const PolicyRegistry r = BuiltinPolicies();
  const auto unknown = r.Problem(PolicySpec::Parse("fastest"));
  ASSERT_TRUE(unknown);
  EXPECT_NE(unknown->find("'fastest'"), std::string::npos) << *unknown;
  EXPECT_NE(unknown->find("cdt"), std::string::npos) << *unknown;
  const auto parameter = r.Problem(PolicySpec::Parse("ttr:file=x"));
  ASSERT_TRUE(parameter);
  EXPECT_NE(parameter->find("'file'"), std::string::npos) << *parameter;
  EXPECT_THROW(r.Make(PolicySpec::Parse("ttr:file=x"), {}), std::invalid_argument);
  EXPECT_FALSE(r.Problem(PolicySpec::Parse("random")));
}

TEST(PolicyRegistry, ANewPolicyIsOneEntry) {
  // A policy with a parameter, added to a registry of its own.
  class Constant final : public PrecedencePolicy {
   public:
    explicit Constant(double value) : value_(value) {}
    std::string name() const override { return "constant"; }
    std::vector<double> Indices(const CoordinationSnapshot& s) override {
      return std::vector<double>(s.pending.size(), value_);
    }

   private:
    double value_;
  };
  PolicyRegistry r = BuiltinPolicies();
  PolicyEntry e;
  e.name = "constant";
  e.description = "the same index for every robot";
  e.parameters = {{"value", "the index"}};
  e.make = [](const PolicySpec& spec, const PolicyContext&) {
    return std::make_unique<Constant>(std::stod(spec.parameters.at("value")));
  };
  r.Add(e);
  EXPECT_THROW(r.Add(e), std::invalid_argument);  // the name is taken
  const auto policy = r.Make(PolicySpec::Parse("constant:value=2"), {1, {}});
  EXPECT_EQ(policy->Indices(Snapshot({Robot(1, -2.0, 1.0), Robot(2, -4.0, 1.0)})),
            (std::vector<double>{2.0, 2.0}));
}

}  // namespace
}  // namespace intman
