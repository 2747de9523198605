#include "intman/precedence_policy.hpp"

#include <gtest/gtest.h>

#include <set>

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
  EXPECT_EQ(MakeHeuristicPolicy("ttr", 1)->Indices(s), (std::vector<double>{-2.0, -4.0}));
  EXPECT_EQ(MakeHeuristicPolicy("pdt", 1)->Indices(s), (std::vector<double>{-8.0, -4.0}));
  EXPECT_EQ(MakeHeuristicPolicy("cdt", 1)->Indices(s), (std::vector<double>{-3.0, -2.5}));
  EXPECT_EQ(MakeHeuristicPolicy("cfifo", 1)->Indices(s), (std::vector<double>{-3.0, -1.0}));
  EXPECT_EQ(MakeHeuristicPolicy("fcfs", 1)->Indices(s), (std::vector<double>{-3.0, -1.0}));
}

TEST(PrecedencePolicy, StoppedRobotUsesTheSpeedFloor) {
  const auto s = Snapshot({Robot(1, -2.0, 0.0)});
  EXPECT_DOUBLE_EQ(MakeHeuristicPolicy("ttr", 1)->Indices(s)[0], -2.0 / 1e-6);
}

TEST(PrecedencePolicy, OnlyFcfsSchedulesOnArrival) {
  for (const auto& name : HeuristicPolicyNames())
    EXPECT_EQ(MakeHeuristicPolicy(name, 1)->schedules_on_arrival(), name == "fcfs") << name;
}

TEST(PrecedencePolicy, RandomIsSeededAndUniform) {
  std::vector<PendingRobot> many;
  for (int i = 0; i < 1000; ++i) many.push_back(Robot(i + 1, -1.0, 1.0));
  const auto s = Snapshot(many);
  const auto a = MakeHeuristicPolicy("random", 7)->Indices(s);
  const auto b = MakeHeuristicPolicy("random", 7)->Indices(s);
  const auto c = MakeHeuristicPolicy("random", 8)->Indices(s);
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
    MakeHeuristicPolicy("fastest", 1);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fastest"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("ttr"), std::string::npos);
  }
}

}  // namespace
}  // namespace intman
