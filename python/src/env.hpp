#pragma once
// The native part of intman.CrossingOrderEnv (python/intman/env.py,
// docs/design.md §16): a stream of the environment of §IV.A stepped one
// coordinated phase at a time, its run on a worker thread of its own.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <functional>

#include "records.hpp"
#include "scenario/scenario.hpp"

namespace intman::python {

// What the environment takes from the rest of the module: the scenario an
// intman._intman.Scenario holds, and a table as a NumPy structured array.
struct EnvHooks {
  std::function<ScenarioConfig(pybind11::handle)> scenario_of;
  std::function<pybind11::array(const Table&)> to_array;
};

// Adds _intman._EnvStream.
void BindEnv(pybind11::module_& m, EnvHooks hooks);

}  // namespace intman::python
