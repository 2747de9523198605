// SUMO-native Poisson flows: SUMO itself draws the arrivals of a generated
// flows-form scenario. Plain `sumo` runs the directory's .sumocfg for 10,000 s;
// the tentative (desired) departure of every vehicle is its tripinfo depart
// minus its departDelay, and per lane the gaps must pass a Kolmogorov-Smirnov
// test against Exp(rate) at the 5 % level, like the explicit form's do
// (demand_statistics_test).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <pugixml.hpp>
#include <vector>

#include "demand/route_file.hpp"
#include "network/sumo_network.hpp"
#include "run_helpers.hpp"
#include "scenario/scenario.hpp"
#include "statistics.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::KsCritical5Percent;
using testing::KsStatisticExponential;
using testing::RunCommand;
using testing::WarehouseNetwork;

TEST(SumoFlows, SumosPoissonArrivalsPassKolmogorovSmirnovPerLane) {
  const auto dir = FreshTempDir("sumo_flows_ks");
  ScenarioConfig sc;
  sc.name = "flows-ks";
  sc.network = WarehouseNetwork().string();
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = 0.1;
  sc.timing.duration_s = 10000.0;
  sc.timing.warmup_s = 0.0;
  sc.timing.drain_limit_s = 100.0;
  sc.seed = 17;
  WriteScenarioDirectory(dir / "flows", sc, DemandForm::kFlows);

  const std::string sumo =
      (std::filesystem::path(INTMAN_NETCONVERT).parent_path() / "sumo").string();
  const auto trips = dir / "trips.xml";
  const auto r = RunCommand(sumo + " -c " + (dir / "flows" / "scenario.sumocfg").string() +
                            " --tripinfo-output " + trips.string() +
                            " --no-step-log true --no-warnings true --duration-log.disable true");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const auto net = LoadSumoIntersection(WarehouseNetwork().string());
  std::map<std::string, int> lane_of;  // SUMO incoming lane -> lane id
  for (const auto& p : net.paths) lane_of[p.incoming_lane] = p.id;
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_file(trips.c_str()));
  std::map<int, std::vector<double>> desired;  // lane -> desired departures
  for (auto t : doc.child("tripinfos").children("tripinfo")) {
    const std::string lane = t.attribute("departLane").value();
    ASSERT_TRUE(lane_of.count(lane)) << lane;
    desired[lane_of.at(lane)].push_back(t.attribute("depart").as_double() -
                                        t.attribute("departDelay").as_double());
  }
  ASSERT_EQ(desired.size(), 8u);
  std::vector<double> all_gaps;
  for (auto& [lane, times] : desired) {
    std::sort(times.begin(), times.end());
    std::vector<double> gaps;
    double prev = 0.0;
    for (double t : times) {
      gaps.push_back(t - prev);
      prev = t;
    }
    const double n = static_cast<double>(gaps.size());
    // About 1000 arrivals per lane; Poisson count within 4 sigma.
    EXPECT_NEAR(n, 1000.0, 4.0 * std::sqrt(1000.0)) << "lane " << lane;
    const double d = KsStatisticExponential(gaps, 0.1), critical = KsCritical5Percent(gaps.size());
    EXPECT_LT(d, critical) << "lane " << lane;
    std::cout << "lane " << lane << ": " << gaps.size() << " gaps, KS D = " << d
              << " (5 % critical value " << critical << ")\n";
    all_gaps.insert(all_gaps.end(), gaps.begin(), gaps.end());
  }
  const double d = KsStatisticExponential(all_gaps, 0.1),
               critical = KsCritical5Percent(all_gaps.size());
  EXPECT_LT(d, critical);
  std::cout << "pooled: " << all_gaps.size() << " gaps, KS D = " << d << " (critical " << critical
            << ")\n";
}

}  // namespace
}  // namespace intman
