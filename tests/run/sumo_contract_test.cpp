// The options intman gives SUMO are written once (network/sumo_contract.hpp):
// the backend's command line and a generated scenario's .sumocfg carry the
// same values, the seed reduced the same way, and a user may not override any.
#include "network/sumo_contract.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "demand/route_file.hpp"
#include "sumo/sumo_backend.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

TEST(SumoContract, CommandLineAndSumocfgCarryTheSameOptions) {
  // A seed beyond SUMO's 32-bit --seed: once passed whole on the command line
  // and reduced modulo 2^31 in the .sumocfg.
  const uint64_t seed = (uint64_t{1} << 40) + 5;
  EXPECT_EQ(SumoSeed(seed), 5u);
  EXPECT_EQ(SumoSeed(7), 7u);
  SumoBackendOptions o;
  o.net_file = "warehouse.net.xml";
  o.step_s = 0.1;
  o.seed = seed;
  const std::vector<std::string> args = SumoCommandLine(o);
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.seed = seed;
  sc.timing.sim_step_s = 0.1;
  const std::string cfg = SumoConfigText(sc, "warehouse.net.xml", "robots.rou.xml");
  const std::vector<SumoOption> options = SumoRunOptions(0.1, seed);
  ASSERT_GE(options.size(), 7u);
  for (const SumoOption& opt : options) {
    SCOPED_TRACE(opt.name);
    const auto it = std::find(args.begin(), args.end(), "--" + opt.name);
    ASSERT_NE(it, args.end());
    ASSERT_NE(it + 1, args.end());
    EXPECT_EQ(*(it + 1), opt.value);
    EXPECT_NE(cfg.find("<" + opt.name + " value=\"" + opt.value + "\"/>"), std::string::npos)
        << cfg;
    // And it may not be given after --.
    o.extra_args = {"--" + opt.name + "=1"};
    EXPECT_THROW(CheckUserSumoOptions(o), InputError);
  }
  EXPECT_NE(cfg.find("<seed value=\"5\"/>"), std::string::npos);
}

}  // namespace
}  // namespace intman
