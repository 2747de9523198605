#pragma once
// The options every SUMO run of intman sets, written once: the backend passes
// them on SUMO's command line (sumo/sumo_backend.cpp), a generated scenario
// writes them into its .sumocfg (demand/route_file.cpp), and a user may not
// override them after `--`.
#include <cstdint>
#include <string>
#include <vector>

namespace intman {

struct SumoOption {
  std::string name;                  // SUMO's long name, e.g. "step-length"
  std::vector<std::string> aliases;  // other names SUMO knows it by
  std::string value;
  std::string section;  // the .sumocfg element it goes in ("time", "processing", ...)
  std::string why;      // one line: why intman sets it (a comment in the .sumocfg)
  std::string instead;  // what a user who gives it after `--` should do instead
};

// SUMO's --seed is a 32-bit int: seeds up to 2^31 - 1 pass unchanged, larger
// ones are reduced modulo 2^31.
uint64_t SumoSeed(uint64_t seed);

// The options of a run with simulation step `step_s` [s] and `seed`, in the
// order they are passed (the network and route files are not among them).
std::vector<SumoOption> SumoRunOptions(double step_s, uint64_t seed);

}  // namespace intman
