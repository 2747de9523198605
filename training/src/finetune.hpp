#pragma once
// intman-train finetune (issue 35, transfer; docs/design.md §8.5): a policy of
// the junction features adapted to a new junction, beside the same procedure
// from a new actor, with the learning curve of each (J̄ on validation streams
// against training time) and the heuristics' J̄ on the same streams.
#include <csignal>
#include <cstdint>
#include <string>
#include <vector>

#include "cml_procedure.hpp"

namespace intman::training {

struct FinetuneSettings {
  std::string policy;         // a shared policy file of the junction features
  std::string scenario;       // the new junction's
  std::vector<double> rates;  // collected at, and validated on
  int phases = 1000;          // per rate
  long iterations = 20000;
  long evaluate_every = 2000;  // iterations between two points of the curve
  int validation_streams = 3;  // per rate
  uint64_t seed = 1;           // collection 10 S + i, learning 1000 S + 1: both starts alike
  RewardKind reward = RewardKind::kPaper;
  CriticKind critic = CriticKind::kSet;
  bool progress = false;
  const volatile std::sig_atomic_t* interrupted = nullptr;  // polled; null: never
};

// Writes DIR (an output directory: staged, in place only when whole):
// finetune.policy.json and scratch.policy.json, curve.csv (a row per start
// and point: iterations, training seconds, mean J per rate and over the
// rates), heuristics.csv, summary.json (the times to reach the best
// heuristic's J̄ and the from-scratch policy's final J̄) and curve.png.
// Everything is checked first (InputError, nothing written).
void RunFinetune(const FinetuneSettings& settings, const std::string& dir);

}  // namespace intman::training
