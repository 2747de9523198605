#pragma once
// SUMO's own messages in an intman run (internal to src/backends): SUMO
// writes its errors and warnings to std::cerr ("Error: ...", "Warning: ...").
// A load that SUMO refuses becomes one line.
#include <string>
#include <string_view>

namespace intman::sumo_detail {

// `text` on one line: newlines and runs of blanks become one space, no blank
// at either end.
std::string OneLine(std::string_view text);

// The one line for a load that SUMO refused, from what SUMO printed meanwhile
// (`printed`) and the exception it threw (`thrown`). SUMO prints each error as
// "Error: " and continuation lines starting with a blank, e.g.
//   Error: On processing option '--no-such-option':
//    No option with the name 'no-such-option' exists.
// and then throws a generic "Could not parse commandline options.", which is
// left out when SUMO said why. Gives "SUMO option --no-such-option: No option
// with the name 'no-such-option' exists." for an option SUMO rejects, "SUMO:
// MESSAGE" for other errors (several joined by "; "), and "SUMO: THROWN" when
// SUMO printed no error.
std::string SumoLoadFailure(const std::string& printed, const std::string& thrown);

}  // namespace intman::sumo_detail
