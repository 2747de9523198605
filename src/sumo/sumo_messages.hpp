#pragma once
// SUMO's own messages in an intman run (internal to src/sumo): SUMO
// writes its errors and warnings to std::cerr ("Error: ...", "Warning: ...").
// A load that SUMO refuses becomes one line; while a libsumo simulation runs,
// one warning that says nothing about robots is left out.
#include <streambuf>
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

// A stream buffer that passes everything on to `out` except whole lines of
// two warnings of SUMO 1.15 that say nothing about the robots:
//  - "Warning: Suspicious right_before_left junction 'ID'.", printed whenever
//    vehicles waiting on every approach of a right_before_left junction yield
//    to each other in a circle (its deadlock check for its own drivers,
//    MSVehicle::planMoveInternal): 15 to 40 times in a default run. The robots
//    do not yield by SUMO's rules (speed mode 32).
//  - "Warning: Vehicle 'rN' is inserted in emergency situation.", printed
//    when --emergency-insert (which the backend sets, sumo_backend.cpp) lets
//    SUMO insert a robot that (6) admits but whose gap SUMO's own safe speed
//    finds too short by its numerical epsilon.
// Everything else goes through at once (a line that cannot become one of
// them is not held back, so progress lines and other warnings keep their
// order); a held-back beginning of a line goes out with Flush().
class SumoWarningFilter final : public std::streambuf {
 public:
  explicit SumoWarningFilter(std::streambuf* out) : out_(out) {}
  std::streambuf* out() const { return out_; }
  // Writes what is held back (the beginning of a line) and flushes `out`.
  void Flush();

 protected:
  int_type overflow(int_type ch) override;
  std::streamsize xsputn(const char* s, std::streamsize n) override;
  int sync() override;

 private:
  void Put(char ch);

  std::streambuf* out_;
  std::string held_;      // the line so far, while it may still be the warning
  bool passing_ = false;  // the current line is none of the warnings: straight through
};

}  // namespace intman::sumo_detail
