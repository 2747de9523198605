#pragma once
// The contract every command keeps with bad input (README "Bad input"), as a
// table-driven check: one line "PROGRAM: error: ...", exit status 2 (or the
// documented one), nothing written, every file that was there before byte for
// byte the same, and an answer within a time limit (a huge value is refused
// before any work starts, not after it runs out of memory).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace intman::testing {

struct BadInputCase {
  // The command line, run with sh in a scratch directory of its own (the
  // working directory): relative paths in it land there.
  std::string command;
  // A part of the one line it must print, e.g. "--duration".
  std::string expect;
  // Files (relative path -> bytes) and directories (a path ending in '/') to
  // lay in the scratch directory first, as a user's files.
  std::map<std::string, std::string> files = {};
  int exit_code = 2;
  double time_limit_s = 60.0;
};

// The scratch directory's tree as path -> bytes ("" for a directory, whose
// path ends in '/'), hidden entries included.
std::map<std::string, std::string> Tree(const std::filesystem::path& dir);

// Runs `c` in FreshTempDir(name) and adds a gtest failure for every broken
// promise, naming the command. `program` is the error's prefix ("intman").
void ExpectCleanRefusal(const std::string& name, const std::string& program, const BadInputCase& c);

// What an interrupted program did: how it ended and how long it took after
// the signal.
struct InterruptResult {
  bool exited = false;  // false: killed by a signal
  int status = -1;      // the exit status, or the signal that killed it
  double after_signal_s = 0.0;
};
// Starts `exe` with `args` in `dir`, sends it `signal` after `delay_s`, and
// waits for it (rule 5: a command ends within a second of an interrupt).
InterruptResult InterruptAfter(const std::string& exe, const std::vector<std::string>& args,
                               const std::filesystem::path& dir, double delay_s, int signal);

// Runs every case of `table`, each in a scratch directory of its own.
void ExpectCleanRefusals(const std::string& program, const std::vector<BadInputCase>& table);

}  // namespace intman::testing
