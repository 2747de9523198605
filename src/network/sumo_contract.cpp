#include "network/sumo_contract.hpp"

#include <fmt/format.h>

namespace intman {

uint64_t SumoSeed(uint64_t seed) { return seed % (uint64_t{1} << 31); }

std::vector<SumoOption> SumoRunOptions(double step_s, uint64_t seed) {
  return {
      {"step-length", {}, fmt::format("{}", step_s), "time", "", "use intman's --sim-step"},
      {"step-method.ballistic",
       {},
       "true",
       "processing",
       "plans are piecewise-constant accelerations: setSpeed(v + u dt) follows them exactly only "
       "with the ballistic update (docs/design.md §9.5)",
       "setSpeed follows the plans exactly only with the ballistic update"},
      {"time-to-teleport",
       {},
       "-1",
       "processing",
       "a robot that waits at the stop line is waiting for its turn, never teleported",
       "a robot waiting at the stop line must never be teleported"},
      {"collision.check-junctions",
       {},
       "true",
       "processing",
       "register every collision, inside the junction too, and keep running: the run counts "
       "them and the checker explains them",
       "the run registers every collision, junctions included, and goes on"},
      {"collision.action",
       {},
       "warn",
       "processing",
       "",
       "the run registers every collision, "
       "junctions included, and goes on"},
      {"seed",
       {"srand"},
       fmt::format("{}", SumoSeed(seed)),
       "random_number",
       "",
       "use intman's --seed"},
      {"no-step-log", {}, "true", "report", "", "it is part of the run's contract with SUMO"},
      {"xml-validation.net",
       {},
       "never",
       "processing",
       "the network is netconvert's output: no schema lookups",
       "it is part of the run's contract with SUMO"},
  };
}

}  // namespace intman
