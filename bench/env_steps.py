"""Steps per second of intman.CrossingOrderEnv (docs/design.md §16): whole
sim-2 streams (300 s) acted on by ttr's indices (reference_action), and the
same streams run by intman.run(policy="ttr") in C++ alone (summary.json's
wall_time_s: the run loop, without the network's loading, which an env does
once), interleaved, each the best of --repeat tries (a shared machine is
noisy). The difference per step is the env's own cost: the hand-over between
the worker and the agent, the arrays, the episode's start.

    PYTHONPATH=build/python taskset -c 0 python3 bench/env_steps.py
    PYTHONPATH=build/python python3 bench/env_steps.py --rates 0.2 --vector 2
"""

import argparse
import time

import numpy as np

import intman


def env_stream(env, seed):
    start, steps = time.perf_counter(), 0
    _, info = env.reset(seed=seed)
    while True:
        _, _, _, truncated, info = env.step(info["reference_action"])
        steps += 1
        if truncated:
            return steps, time.perf_counter() - start


def run_stream(rate, seed):
    return intman.run("sim-2", policy="ttr", world="kinematic", seed=seed,
                      rate=rate).summary["wall_time_s"]


def vector_steps_per_s(rate, num_envs, steps):
    vec = intman.VectorCrossingOrderEnv(num_envs, "sim-2", rate=rate, reference_policy="ttr")
    _, infos = vec.reset(seed=1)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, _, _, infos = vec.step(np.stack([i["reference_action"] for i in infos]))
    return steps * num_envs / (time.perf_counter() - start)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rates", type=float, nargs="+", default=[0.05, 0.2])
    p.add_argument("--streams", type=int, default=5)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--reward", default="progress")
    p.add_argument("--vector", type=int, default=0, help="also N streams in one vector env")
    a = p.parse_args()
    print(f"sim-2, 300 s streams, seeds 1..{a.streams}, reward {a.reward}, "
          f"best of {a.repeat}")
    for rate in a.rates:
        env = intman.CrossingOrderEnv("sim-2", rate=rate, reward=a.reward,
                                      reference_policy="ttr")
        steps = env_s = run_s = 0
        for seed in range(1, a.streams + 1):
            tries = [(env_stream(env, seed), run_stream(rate, seed)) for _ in range(a.repeat)]
            steps += tries[0][0][0]
            env_s += min(t[0][1] for t in tries)
            run_s += min(t[1] for t in tries)
        print(f"rate {rate}: {steps} steps in {env_s:.3f} s = {steps / env_s:.0f} steps/s; "
              f"intman.run alone {run_s:.3f} s; the env's own cost "
              f"{(env_s - run_s) / steps * 1e6:.0f} us/step")
        if a.vector:
            print(f"  vector env of {a.vector}: "
                  f"{vector_steps_per_s(rate, a.vector, 300):.0f} steps/s in all")


if __name__ == "__main__":
    main()
