#pragma once
// An interrupt (SIGINT, SIGTERM) asked for while a command works: a signal
// handler sets a flag, and every loop that can last (the run's steps, a wait
// for a peer, a search) polls it and throws Interrupted, so that the command
// unwinds within a second, removing what it staged and shutting its world down.
#include <csignal>
#include <stdexcept>
#include <string>

namespace intman {

class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal)
      : std::runtime_error("interrupted by signal " + std::to_string(signal)), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// The process's interrupt, for what no command's flag reaches (a Python
// policy's watchdog in a comparison's in-process streams): the comparison's
// SIGINT/SIGTERM handler sets it besides its own, and the Python module's
// comparison while it stops (then clears it).
inline volatile std::sig_atomic_t g_process_interrupted = 0;

// Throws Interrupted when `flag` is set (to the signal's number); null: never.
inline void ThrowIfInterrupted(const volatile std::sig_atomic_t* flag) {
  if (flag && *flag) throw Interrupted(static_cast<int>(*flag));
}

}  // namespace intman
