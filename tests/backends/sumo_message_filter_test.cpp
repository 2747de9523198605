// SUMO's messages as the backend passes them on: SumoLoadFailure makes one
// line of a refused load.
#include "backends/sumo_messages.hpp"

#include <gtest/gtest.h>

#include <ostream>
#include <sstream>
#include <string>

namespace intman::sumo_detail {
namespace {

TEST(SumoLoadFailure, AnUnknownOptionIsOneLineWithSumosMessage) {
  EXPECT_EQ(SumoLoadFailure("Error: On processing option '--no-such-option':\n No option with "
                            "the name 'no-such-option' exists.\n",
                            "Could not parse commandline options."),
            "SUMO option --no-such-option: No option with the name 'no-such-option' exists.");
  // An empty list of synonyms is left out; other errors keep SUMO's words.
  EXPECT_EQ(SumoLoadFailure("Error: A value for the option 'fcd-output' was already set.\n "
                            "Possible synonymes: \nError: Could not parse commandline options.\n",
                            "Could not parse commandline options."),
            "SUMO: A value for the option 'fcd-output' was already set.");
  // Several errors, one line.
  EXPECT_EQ(SumoLoadFailure("Warning: something\nError: On processing option '--a':\n No option "
                            "with the name 'a' exists.\nError: On processing option '--b':\n No "
                            "option with the name 'b' exists.\nQuitting (on error).\n",
                            "Could not parse commandline options."),
            "SUMO option --a: No option with the name 'a' exists; SUMO option --b: No option "
            "with the name 'b' exists.");
  // Nothing printed: what SUMO threw.
  EXPECT_EQ(SumoLoadFailure("", "Invalid Number Format (double) abc\n"),
            "SUMO: Invalid Number Format (double) abc");
}

}  // namespace
}  // namespace intman::sumo_detail
