// The learned policy's share of a coordinated phase: the features of Remark 6
// and the shared network on every robot of V_p (Eigen), then the crossing
// order (Algorithm 2's sort), at |V_p| = 5 ... 60 with 20 robots of V_s. The
// issue's bar: at most 50 µs at |V_p| = 30 (the paper reports about 3 ms).
//   build/bench/learned_policy_bench [--benchmark_filter=...]
// The policy is the shipped Sim-2 policy when it is found (the source tree's
// scenarios/policies/sim-2.policy.json), else one of random weights of the
// same shape.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "intman/coordination_strategy.hpp"
#include "intman/learned_policy.hpp"
#include "intman/sequential_optimizer.hpp"
#include "network/sumo_network.hpp"
#include "util/data_paths.hpp"

namespace intman {
namespace {

LearnedPolicyModel Model(const Geometry& g) {
  const std::filesystem::path shipped =
      std::filesystem::path(INTMAN_SOURCE_DIR) / "scenarios/policies/sim-2.policy.json";
  if (std::filesystem::exists(shipped)) return LoadLearnedPolicy(shipped.string());
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, 0.5);
  LearnedPolicyModel m;
  m.n_r = MaxPendingRobots(g, 0.75);
  m.scales = FeatureScales::For(g, 1.5, 2.0, 5.0, 60.0, 0.75);
  for (auto [rows, cols, act] :
       {std::tuple{4, 10, Activation::kRelu}, std::tuple{2, 4, Activation::kLinear},
        std::tuple{1, 2, Activation::kLinear}}) {
    DenseLayer l;
    l.weight = Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return n(rng); });
    l.bias = Eigen::VectorXd::NullaryExpr(rows, [&] { return n(rng); });
    l.activation = act;
    m.network.layers.push_back(std::move(l));
  }
  return m;
}

void BM_CmlPrecedence(benchmark::State& state) {
  const SumoIntersection ix = LoadSumoIntersection(ResolveNetworkPath("@warehouse"));
  const Geometry& g = ix.geometry;
  const int n = static_cast<int>(state.range(0));
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  CoordinationSnapshot s;
  s.geometry = &g;
  s.t = 120.0;
  // V_p: n robots spread over the lanes, in lane order (front first).
  for (int i = 0; i < n; ++i) {
    PendingRobot r;
    r.params.id = i + 1;
    r.params.lane = g.lanes()[static_cast<size_t>(i % g.num_lanes())].id;
    r.params.priority = 1 + 4 * u(rng);
    const int rank = i / g.num_lanes();
    r.state = {-0.1 - 0.8 * rank - 0.3 * u(rng), 1.5 * u(rng)};
    r.t_arrival = s.t - 20 * u(rng);
    s.pending.push_back(r);
  }
  std::stable_sort(s.pending.begin(), s.pending.end(), [](const auto& a, const auto& b) {
    return a.params.lane != b.params.lane ? a.params.lane < b.params.lane : a.state.x > b.state.x;
  });
  for (int i = 0; i < 20; ++i) {
    RobotParams p;
    p.id = 1000 + i;
    p.lane = g.lanes()[static_cast<size_t>(i % g.num_lanes())].id;
    s.scheduled.push_back({p, nullptr, s.t + 10 * u(rng)});
  }
  LearnedPrecedencePolicy policy("cml", Model(g));
  for (auto _ : state) {
    // What the strategy decides for Algorithm 2: the indices and the order.
    std::vector<size_t> order = PrecedenceOrder(s.pending, policy.Indices(s));
    benchmark::DoNotOptimize(order.data());
  }
  state.counters["robots"] = n;
}

BENCHMARK(BM_CmlPrecedence)->Arg(5)->Arg(10)->Arg(30)->Arg(60)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace intman

BENCHMARK_MAIN();
