// SUMO's messages as the backend passes them on: SumoLoadFailure makes one
// line of a refused load, SumoWarningFilter leaves out SUMO 1.15's
// "Suspicious right_before_left junction" warning and nothing else.
#include "sumo/sumo_messages.hpp"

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

// Writes `pieces` to a unitbuf stream (like std::cerr) through the filter.
std::string Filtered(const std::vector<std::string>& pieces) {
  std::ostringstream sink;
  SumoWarningFilter filter(sink.rdbuf());
  std::ostream out(&filter);
  out << std::unitbuf;
  for (const auto& p : pieces) out << p;
  filter.Flush();
  return sink.str();
}

TEST(SumoWarningFilter, LeavesOutOnlyTheSuspiciousJunctionWarning) {
  // SUMO writes the message, then the newline, flushing after each.
  EXPECT_EQ(Filtered({"Warning: Suspicious right_before_left junction 'c'.", "\n"}), "");
  EXPECT_EQ(Filtered({"Warning: Suspicious right_before_left junction 'j 7'.\n"}), "");
  const std::string collision =
      "Warning: Vehicle 'r1'; junction collision with vehicle 'r2', lane=':c_0_0', gap=-1.00, "
      "time=3.00, stage=move.\n";
  EXPECT_EQ(Filtered({"Warning: Suspicious right_before_left junction 'c'.", "\n", collision,
                      "Warning: Suspicious right_before_left junction 'c'.\n",
                      "[  30.0 s] 4 robots admitted, 2 in the RoI\n"}),
            collision + "[  30.0 s] 4 robots admitted, 2 in the RoI\n");
  // Lines that only begin like it, or say more, pass.
  EXPECT_EQ(Filtered({"Warning: Suspicious right_before_left junction 'c'. And more.\n"}),
            "Warning: Suspicious right_before_left junction 'c'. And more.\n");
  EXPECT_EQ(Filtered({"Warning: Suspicious", " things\n"}), "Warning: Suspicious things\n");
  // A line that cannot become the warning goes out at once, before its end.
  std::ostringstream sink;
  SumoWarningFilter filter(sink.rdbuf());
  std::ostream out(&filter);
  out << "[  30.0 s] progress" << std::flush;
  EXPECT_EQ(sink.str(), "[  30.0 s] progress");
  out << "\nWarning: Suspicious" << std::flush;
  EXPECT_EQ(sink.str(), "[  30.0 s] progress\n");  // held back: it may be the warning
  filter.Flush();
  EXPECT_EQ(sink.str(), "[  30.0 s] progress\nWarning: Suspicious");
}

TEST(SumoWarningFilter, LeavesOutTheEmergencyInsertionWarningOfRobotsOnly) {
  EXPECT_EQ(Filtered({"Warning: Vehicle 'r123' is inserted in emergency situation.", "\n"}), "");
  // Interleaved with the other warning and with lines that pass.
  const std::string collision =
      "Warning: Vehicle 'r1'; junction collision with vehicle 'r2', lane=':c_0_0', gap=-1.00, "
      "time=3.00, stage=move.\n";
  EXPECT_EQ(Filtered({"Warning: Vehicle 'r7' is inserted in emergency situation.\n", collision,
                      "Warning: Suspicious right_before_left junction 'c'.\n",
                      "Warning: Vehicle 'r8' is inserted in emergency situation.\n"}),
            collision);
  // Not a robot of ours, or not the whole warning: passes.
  for (const std::string line :
       {"Warning: Vehicle 'car1' is inserted in emergency situation.\n",
        "Warning: Vehicle 'r' is inserted in emergency situation.\n",
        "Warning: Vehicle 'r12' is inserted in emergency situation. Really.\n"})
    EXPECT_EQ(Filtered({line}), line);
}

}  // namespace
}  // namespace intman::sumo_detail
