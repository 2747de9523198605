#pragma once
// Reading the faults of a TOML document (scenario/fault_spec.hpp), for the
// scenario's reader and the faults file's: the scenario library's own.
#include <string>

#include <toml++/toml.h>

#include "scenario/fault_spec.hpp"

namespace intman {

// The `faults` array of tables and `fault_seed` of `doc`, read and checked
// on their own: throws InputError "SOURCE:LINE: faults[I].KEY: problem" (no
// LINE when report_lines is false: generated text).
FaultList ReadFaultList(const toml::table& doc, const std::string& source,
                        bool report_lines = true);

}  // namespace intman
