"""Steps per second of intman.CrossingOrderEnv (docs/design.md §16): whole
sim-2 streams (300 s) acted on by ttr's indices (reference_action), and the
same streams run by intman.run(policy="ttr") in C++ alone (summary.json's
wall_time_s: the run loop, without the network's loading, which an env does
once; it also records the trajectories, which an env does not), interleaved,
each the best of --repeat tries (a shared machine is noisy). "Python" is the
time of a step outside the wait for the worker: the arrays, the dicts, the
checks.

    PYTHONPATH=build/python taskset -c 0 python3 bench/env_steps.py
    PYTHONPATH=build/python python3 bench/env_steps.py --rates 0.2 --vector 2
"""

import argparse
import time

import numpy as np

import intman


def env_stream(env, seed):
    """Steps, seconds, seconds outside the wait for the worker."""
    waited = [0.0]
    wait = env._wait

    def timed_wait():
        t = time.perf_counter()
        wait()
        waited[0] += time.perf_counter() - t

    env._wait = timed_wait
    start, steps = time.perf_counter(), 0
    _, info = env.reset(seed=seed)
    while True:
        _, _, _, truncated, info = env.step(info["reference_action"])
        steps += 1
        if truncated:
            elapsed = time.perf_counter() - start
            env._wait = wait
            return steps, elapsed, elapsed - waited[0]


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
        steps = env_s = python_s = run_s = 0
        for seed in range(1, a.streams + 1):
            tries = [(env_stream(env, seed), run_stream(rate, seed)) for _ in range(a.repeat)]
            best = min(tries, key=lambda t: t[0][1])[0]
            steps += best[0]
            env_s += best[1]
            python_s += best[2]
            run_s += min(t[1] for t in tries)
        print(f"rate {rate}: {steps} steps in {env_s:.3f} s = {steps / env_s:.0f} steps/s "
              f"(Python {python_s / steps * 1e6:.0f} us/step); intman.run alone {run_s:.3f} s")
        if a.vector:
            print(f"  vector env of {a.vector}: "
                  f"{vector_steps_per_s(rate, a.vector, 300):.0f} steps/s in all")


if __name__ == "__main__":
    main()
