#include "world/backend.hpp"

#include <thread>

namespace intman {

std::string to_string(ClockKind kind) {
  return kind == ClockKind::kSteady ? "steady" : "simulated";
}

RunClock::RunClock(ClockKind kind) : kind_(kind), start_(std::chrono::steady_clock::now()) {}

double RunClock::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunClock::WaitUntil(double t_s) const {
  if (kind_ != ClockKind::kSteady) return;
  std::this_thread::sleep_until(start_ +
                                std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(t_s)));
}

}  // namespace intman
