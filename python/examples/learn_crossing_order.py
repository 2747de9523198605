#!/usr/bin/python3
"""Learns a shared crossing-order policy on intman.CrossingOrderEnv with PyTorch,
tests it on streams it never saw against fcfs, random and ttr, and exports it
as a policy file that `intman run --policy cml:file=F` runs in C++.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/learn_crossing_order.py \
        --minutes 12 --out runs/learn

The policy is the architecture of a "kind": "shared" policy file (paper (13),
docs/design.md §7.4): one small MLP g applied to each robot's ten scaled
features (Remark 6), its output the robot's precedence index. It is learnt by
evolution strategies (OpenAI-ES: antithetic Gaussian perturbations of the
weights, rank-shaped fitness, Adam): each candidate drives the same training
streams of the vector environments, at each training rate (common random
numbers, so that candidates differ by their policy, not by their traffic), and
each stream ranks the candidates by their objective J on it (info["summary"]
at the episode's end), a candidate's fitness its mean rank (--fitness return: the
episode return of the `progress` reward, which counts every robot of the
stream, warm-up and drain included, and which in a trial raised the return but
not J on the test streams). ES needs no critic and no gradient through the
sequential optimization, and on ~100 weights it learns reliably in minutes;
MAJA-DDPG (training/, intman-train) is the paper's method.

Seeds: training streams are 100000·(seed + 1) + n; the test streams are
intman compare's 1 ... N, which training never sees. Training is
deterministic given --seed and the number of generations (printed at the end:
--generations G reproduces a run that --minutes cut).

Writes into --out: policy.json (the policy file), compare/ (the comparison on
the test streams; plot_comparison.py --from OUT/compare draws it),
check/ (the same-decisions runs) and training.csv (one line a generation).
"""

import argparse
import csv
import filecmp
import json
import math
import os
import shutil
import sys
import time

import numpy as np
import torch

import intman

# The columns of phases.csv that hold timings: the only ones two runs with the
# same decisions may differ in (python/README.md).
PHASE_TIMINGS = ("precedence_s", "solve_s")


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=12.0,
                   help="training budget in minutes (wall clock); default 12")
    p.add_argument("--generations", type=int, default=0,
                   help="ES generations to run (0: as many as --minutes allows)")
    p.add_argument("--out", default="runs/learn-crossing-order", help="output directory")
    p.add_argument("--seed", type=int, default=1, help="torch, NumPy and training-stream seed")
    p.add_argument("--scenario", default="sim-2", help="scenario: preset, TOML file or directory")
    p.add_argument("--rate", type=float, default=0.2,
                   help="test rate [robots/lane/s]; default 0.2 (saturated sim-2)")
    p.add_argument("--light-rate", type=float, default=0.1,
                   help="a lighter test rate [robots/lane/s]; default 0.1")
    p.add_argument("--train-rates", default=None,
                   help="training rates, comma-separated (default: --light-rate and --rate)")
    p.add_argument("--duration", type=float, default=None,
                   help="arrival window of every stream [s], training and test (default: the "
                        "scenario's); the scenario so changed is written to OUT/scenario.toml")
    p.add_argument("--warmup", type=float, default=None,
                   help="with --duration: robots arriving before this are not counted [s] "
                        "(default: the scenario's, at most a third of --duration)")
    p.add_argument("--fitness", choices=("objective", "return"), default="objective",
                   help="ES fitness: the stream's objective J (summary.json's, the default) "
                        "or the episode return of the progress reward")
    p.add_argument("--hidden", type=int, default=8, help="hidden ReLU units of g (10 -> H -> 1)")
    p.add_argument("--population", type=int, default=8,
                   help="antithetic pairs per generation (2P candidates)")
    p.add_argument("--streams", type=int, default=2,
                   help="training streams per candidate and training rate")
    p.add_argument("--sigma", type=float, default=0.1, help="ES perturbation scale")
    p.add_argument("--lr", type=float, default=0.05, help="Adam step size on the weights")
    p.add_argument("--test-streams", type=int, default=40, help="test streams per rate")
    p.add_argument("--check-streams", type=int, default=3,
                   help="test streams per rate of the same-decisions check")
    p.add_argument("--jobs", type=int, default=2, help="worker processes of the comparison")
    p.add_argument("--evaluate", action="store_true",
                   help="no training: test and check OUT/policy.json (and compare it with "
                        "OUT/untrained.policy.json) as an earlier run left them")
    return p.parse_args(argv)


def make_network(hidden):
    """g of (13): 10 scaled features -> hidden (ReLU) -> 1 index, in float64
    (as the C++ side evaluates it)."""
    return torch.nn.Sequential(torch.nn.Linear(10, hidden), torch.nn.ReLU(),
                               torch.nn.Linear(hidden, 1)).double()


def set_weights(net, theta):
    torch.nn.utils.vector_to_parameters(torch.as_tensor(theta, dtype=torch.float64),
                                        net.parameters())


def indices(net, scaled):
    """Each robot's index from its scaled features (..., 10) -> (...)."""
    with torch.no_grad():
        x = torch.as_tensor(np.asarray(scaled, dtype=np.float64))
        return net(x).squeeze(-1).numpy()


def episode_values(envs, net, seed, fitness):
    """Drives every stream of each vector env once from reset(seed), with net
    as the policy; returns each stream's fitness (its objective J or its
    episode return) and its J, as arrays over the streams of all envs."""
    values, objectives = [], []
    for env in envs:
        obs, _ = env.reset(seed=seed)
        done = [None] * env.num_envs
        while any(d is None for d in done):
            actions = indices(net, obs["features"]).astype(np.float32)
            obs, _, terminated, truncated, infos = env.step(actions)
            for i, info in enumerate(infos):
                if done[i] is None and (terminated[i] or truncated[i]):
                    done[i] = info.get("final_info", info)
        objectives += [d["summary"]["objective"] for d in done]
        values += [d["episode_return"] if fitness == "return" else d["summary"]["objective"]
                   for d in done]
    return np.array(values), np.array(objectives)


class Adam:
    def __init__(self, size, lr):
        self.lr, self.m, self.v, self.t = lr, np.zeros(size), np.zeros(size), 0

    def step(self, theta, grad):
        """Ascends: returns theta + the Adam step along grad."""
        self.t += 1
        self.m = 0.9 * self.m + 0.1 * grad
        self.v = 0.999 * self.v + 0.001 * grad * grad
        m_hat = self.m / (1 - 0.9 ** self.t)
        v_hat = self.v / (1 - 0.999 ** self.t)
        return theta + self.lr * m_hat / (np.sqrt(v_hat) + 1e-8)


def centred_ranks(values):
    """Fitness shaping: ranks scaled to [-0.5, 0.5] (ties broken by order)."""
    ranks = np.argsort(np.argsort(values, kind="stable"), kind="stable").astype(np.float64)
    return ranks / max(len(values) - 1, 1) - 0.5


def es_generation(args, envs, net, theta, eps, seed):
    """One generation's candidates theta +- sigma eps on the same streams.
    Fitness shaping: each stream ranks the candidates by their fitness on it
    (centred ranks), and a candidate's shaped fitness is its mean rank, so
    that no stream (a busier one, a lighter rate's larger J) outweighs the
    others. Returns the gradient estimate and the candidates' mean J."""
    values, objectives = [], []
    for sign in (1.0, -1.0):
        for e in eps:
            set_weights(net, theta + sign * args.sigma * e)
            v, j = episode_values(envs, net, seed, args.fitness)
            values.append(v)
            objectives.append(j)
    shaped = np.mean([centred_ranks(col) for col in np.array(values).T], axis=0)
    diff = shaped[:args.population] - shaped[args.population:]
    grad = (diff[:, None] * eps).sum(axis=0) / (2 * args.population * args.sigma)
    return grad, np.array(objectives).mean(axis=1)


def train(args, envs, net, log_path):
    """OpenAI-ES on the weights of net; returns (theta, generations, seconds)."""
    rng = np.random.default_rng(args.seed)
    theta = torch.nn.utils.parameters_to_vector(net.parameters()).detach().numpy().copy()
    adam = Adam(theta.size, args.lr)
    start = time.monotonic()
    g = 0
    with open(log_path, "w", newline="") as log:
        w = csv.writer(log)
        w.writerow(["generation", "elapsed_s", "first_seed", "centre_J", "population_mean_J",
                    "population_best_J"])
        while True:
            elapsed = time.monotonic() - start
            if args.generations > 0 and g >= args.generations:
                break
            # Stop before a generation that would overrun the budget (the mean so far).
            if args.generations == 0 and g > 0 and elapsed + elapsed / g > args.minutes * 60:
                break
            g += 1
            seed = 100000 * (args.seed + 1) + (g - 1) * args.streams
            eps = rng.standard_normal((args.population, theta.size))
            grad, pop_j = es_generation(args, envs, net, theta, eps, seed)
            set_weights(net, theta)
            centre_j = episode_values(envs, net, seed, args.fitness)[1].mean()
            theta = adam.step(theta, grad)
            elapsed = time.monotonic() - start
            w.writerow([g, f"{elapsed:.1f}", seed, centre_j, pop_j.mean(), pop_j.max()])
            log.flush()
            print(f"generation {g:3d}  {elapsed:6.1f} s  streams {seed}..{seed + args.streams - 1}"
                  f"  mean J [m]: centre {centre_j:7.1f}  population {pop_j.mean():7.1f}"
                  f"  best {pop_j.max():7.1f}", flush=True)
    set_weights(net, theta)
    return theta, g, time.monotonic() - start


def policy_document(env, net, metadata):
    """The policy file (controller/include/intman/learned_policy.hpp)."""
    layers = []
    modules = [m for m in net if isinstance(m, torch.nn.Linear)]
    for i, m in enumerate(modules):
        layers.append({"activation": "relu" if i + 1 < len(modules) else "linear",
                       "weight": m.weight.detach().tolist(), "bias": m.bias.detach().tolist()})
    return {"format": "intman-policy", "version": 1, "kind": "shared",
            "feature_layout": env.feature_layout, "features": list(env.feature_names),
            "feature_divisors": [float(d) for d in env.feature_divisors], "n_r": int(env.n_r),
            "layers": layers, "metadata": metadata}


def load_scenario(args):
    """The scenario, and what names it to intman.compare: the preset or path,
    or OUT/scenario.toml when --duration changes it."""
    sc = intman.Scenario.load(args.scenario)
    if args.duration is None:
        return sc, args.scenario
    warmup = args.warmup if args.warmup is not None else min(sc.warmup_s, args.duration / 3)
    sc.update(duration_s=args.duration, warmup_s=warmup)
    path = os.path.abspath(os.path.join(args.out, "scenario.toml"))
    with open(path, "w") as f:
        f.write(sc.to_toml())
    return sc, path


def test_on_unseen(args, scenario, learned, untrained, out):
    """intman.compare on the test streams 1 ... N at both rates, the learned
    policy the base (E: how much more J it gets than each, stream by stream);
    the untrained network (the initial weights) shows what training added.
    Returns whether the learned J-bar is above fcfs's and random's at each rate."""
    policies = ["fcfs", "random", "ttr", untrained, learned]
    rates = sorted({args.rate, args.light_rate})
    shutil.rmtree(out, ignore_errors=True)  # not resumed: the policy files may be new
    c = intman.compare(scenario, policies, rates=rates, streams=args.test_streams,
                       first_seed=1, base=learned, jobs=args.jobs, out=out)
    print(f"\nTest streams (seeds 1..{args.test_streams}, never trained on), {args.scenario}, "
          f"kinematic world: J-bar +- 95 % CI [m]; E = (J_learned - J_p) / J_p, paired "
          f"[%], mean +- 95 % CI:")
    names = {learned: "learned", untrained: "untrained"}
    ok = True
    for rate in rates:
        rows = [r for r in c.tables if math.isclose(r["rate"], rate)]
        j = {r["policy"]: r["objective_mean"] for r in rows}
        for r in rows:
            e = "" if r["policy"] == learned else (f"  E {r['E_percent_mean']:+7.1f} "
                                                   f"+- {r['E_percent_ci95']:.1f}")
            print(f"  rate {rate:<5g} {names.get(r['policy'], r['policy']):9s} J "
                  f"{r['objective_mean']:8.1f} +- {r['objective_ci95']:6.1f}{e}"
                  + (f"  ({r['failed']} failed)" if r["failed"] else ""))
        ok = ok and all(j[learned] > j[p] for p in ("fcfs", "random"))
    return ok


def torch_policy(net, divisors):
    """The PyTorch network as a Python policy: each robot's raw features
    (snapshot.features) scaled as the C++ side scales them, in float64."""
    d = np.asarray(divisors, dtype=np.float64)

    def precedence(snapshot):
        return indices(net, snapshot.features / d)
    return precedence


def same_outputs(dir_a, dir_b):
    """Whether two run directories hold the same decisions: robots.csv,
    trajectories.csv and collisions.csv byte for byte, phases.csv but for
    its timing columns."""
    for name in ("robots.csv", "trajectories.csv", "collisions.csv"):
        a, b = os.path.join(dir_a, name), os.path.join(dir_b, name)
        if os.path.exists(a) != os.path.exists(b) or (
                os.path.exists(a) and not filecmp.cmp(a, b, shallow=False)):
            return False, name
    pa, pb = (intman.read_csv(os.path.join(d, "phases.csv")) for d in (dir_a, dir_b))
    keep = [n for n in pa.dtype.names if n not in PHASE_TIMINGS]
    if pa.dtype.names != pb.dtype.names or len(pa) != len(pb):
        return False, "phases.csv"
    for n in keep:
        if not np.array_equal(pa[n], pb[n], equal_nan=pa[n].dtype.kind == "f"):
            return False, f"phases.csv column {n}"
    return True, f"{len(pa)} phases"


def check_same_decisions(args, scenario, net, divisors, spec, out):
    """The torch network run through intman.run as a Python policy and the
    exported file run by C++ (cml:file=F), on the same test streams."""
    policy = torch_policy(net, divisors)
    print(f"\nSame decisions: PyTorch (float64, as a Python policy) vs {spec} in C++:")
    ok = True
    for rate in sorted({args.rate, args.light_rate}):
        for seed in range(1, args.check_streams + 1):
            dirs = [os.path.join(out, f"{who}-{rate:g}-{seed}") for who in ("torch", "cml")]
            kw = dict(world="kinematic", seed=seed, rate=rate)
            intman.run(scenario, policy=policy, out=dirs[0], **kw)
            intman.run(scenario, policy=spec, out=dirs[1], **kw)
            same, what = same_outputs(*dirs)
            ok = ok and same
            print(f"  rate {rate:<5g} seed {seed}: "
                  + (f"identical ({what}; robots.csv, trajectories.csv byte for byte)"
                     if same else f"DIFFERENT ({what})"))
    return ok


def ranks(values):
    """Each robot's place in the crossing order (0 crosses first)."""
    return np.argsort(np.argsort(-np.asarray(values, dtype=np.float64), kind="stable"),
                      kind="stable")


def check_orders_in_env(args, scenario, net, spec):
    """The environment with reference_policy=cml:file=F gives, at every
    phase, the indices C++ computes from the exported file for that
    snapshot; the torch network acts on the observation. Returns whether the
    order of V_p was the same at every phase of the test streams."""
    print(f"\nSame orders, phase by phase: PyTorch on the env's observation vs {spec} in C++ "
          f"(the env's reference_action):")
    ok = True
    for rate in sorted({args.rate, args.light_rate}):
        env = intman.CrossingOrderEnv(scenario, rate=rate, reference_policy=spec)
        for seed in range(1, args.check_streams + 1):
            obs, info = env.reset(seed=seed)
            phases = differ = 0
            while True:
                action = indices(net, obs["features"])
                n = info["n_real"]
                phases += 1
                differ += not np.array_equal(ranks(action[:n]), ranks(info["reference_action"][:n]))
                obs, _, terminated, truncated, info = env.step(action.astype(np.float32))
                if terminated or truncated:
                    break
            j_env = info["summary"]["objective"]
            j_cpp = intman.run(scenario, policy=spec, world="kinematic", seed=seed,
                               rate=rate).summary["objective"]
            ok = ok and differ == 0 and j_env == j_cpp
            print(f"  rate {rate:<5g} seed {seed}: {phases} phases, {differ} with another order; "
                  f"J {j_env:.6f} m, intman.run(policy={spec.split(':')[0]}:file=F) "
                  f"J {j_cpp:.6f} m")
        env.close()
    return ok


def export(env, net, path, metadata):
    """Writes the policy file; returns its spec for --policy."""
    path = os.path.abspath(path)
    with open(path, "w") as f:
        json.dump(policy_document(env, net, metadata), f, indent=1)
        f.write("\n")
    return f"cml:file={path}"


def training_rates(args):
    """--train-rates, or the two test rates (the light one first)."""
    if args.train_rates:
        return [float(r) for r in args.train_rates.split(",")]
    return sorted({args.light_rate, args.rate})


def load_network(path):
    """The network of a shared policy file this script wrote."""
    with open(path) as f:
        layers = json.load(f)["layers"]
    net = make_network(len(layers[0]["bias"]))
    with torch.no_grad():
        for m, layer in zip([m for m in net if isinstance(m, torch.nn.Linear)], layers):
            m.weight.copy_(torch.tensor(layer["weight"], dtype=torch.float64))
            m.bias.copy_(torch.tensor(layer["bias"], dtype=torch.float64))
    return net


def learn(args, scenario):
    """Trains and exports; returns the network and the specs of the learned
    and the untrained policy files."""
    rates = training_rates(args)
    envs = [intman.VectorCrossingOrderEnv(args.streams, scenario, rate=r, reward="progress")
            for r in rates]
    env = envs[0]
    net = make_network(args.hidden)
    n_weights = sum(p.numel() for p in net.parameters())
    print(f"{args.scenario} at {', '.join(f'{r:g}' for r in rates)} robots/lane/s, N_r "
          f"{env.n_r}; g: 10 -> {args.hidden} (ReLU) -> 1, {n_weights} weights; ES: "
          f"{2 * args.population} candidates x {args.streams} streams x {len(rates)} rates a "
          f"generation, fitness {args.fitness}; seeds: "
          f"torch.manual_seed({args.seed}), NumPy default_rng({args.seed}), training streams "
          f"from {100000 * (args.seed + 1)}; budget {args.minutes:g} min", flush=True)
    metadata = {"trainer": "python/examples/learn_crossing_order.py", "method": "OpenAI-ES",
                "scenario": args.scenario, "rates": rates, "fitness": args.fitness,
                "reward": "progress", "seed": args.seed, "hidden": args.hidden,
                "generations": 0, "population": 2 * args.population, "streams": args.streams,
                "sigma": args.sigma, "lr": args.lr, "torch": torch.__version__,
                "numpy": np.__version__}
    untrained = export(env, net, os.path.join(args.out, "untrained.policy.json"), metadata)
    _, generations, seconds = train(args, envs, net, os.path.join(args.out, "training.csv"))
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"trained {generations} generations in {seconds:.1f} s on {os.cpu_count()} cores "
          f"(load average {load}; reproduce: --seed {args.seed} --generations {generations})",
          flush=True)
    metadata.update(generations=generations, training_s=round(seconds, 1))
    learned = export(env, net, os.path.join(args.out, "policy.json"), metadata)
    for e in envs:
        e.close()
    print(f"exported {learned[len('cml:file='):]} (intman run --policy {learned})")
    return net, learned, untrained


def main(argv=None):
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)  # the environment's streams take the cores
    os.makedirs(args.out, exist_ok=True)
    scenario, compared = load_scenario(args)
    if args.evaluate:
        files = [os.path.abspath(os.path.join(args.out, f))
                 for f in ("policy.json", "untrained.policy.json")]
        net, (learned, untrained) = load_network(files[0]), [f"cml:file={f}" for f in files]
        print(f"testing {files[0]} again (no training)")
    else:
        net, learned, untrained = learn(args, scenario)
    with open(learned[len("cml:file="):]) as f:
        divisors = np.asarray(json.load(f)["feature_divisors"], dtype=np.float64)
    beats = test_on_unseen(args, compared, learned, untrained, os.path.join(args.out, "compare"))
    same = check_orders_in_env(args, scenario, net, learned)
    same = check_same_decisions(args, scenario, net, divisors, learned,
                                os.path.join(args.out, "check")) and same
    print(f"\nlearned beats fcfs and random at every test rate: {'yes' if beats else 'NO'}; "
          f"same decisions in C++: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
