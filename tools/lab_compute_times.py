#!/usr/bin/env python3
"""Δ_p and Δ_c of paper §VI on this machine, for the lab scenario.

Δ_p bounds the computation of one robot's provisional trajectory, Δ_c the
coordinated phase's computation per robot (a phase of |V_p| robots starts
|V_p| Δ_c before kT_c). This runs the lab scenario (kinematic backend) over
--seeds at --rates with `intman run --save-problems all`, and reads each
solve's solve_time_s and kind from problems.jsonl and each phase's
precedence_s + solve_s and n_provisional from phases.csv. It prints, per
measure, the median, the 99.9th percentile and the maximum, and writes
OUT/lab_compute_times.csv.
Usage: lab_compute_times.py OUT [--build build] [--rates 0.05,0.1,0.2] [--seeds 1-10]
"""
import argparse
import csv
import json
import os
import subprocess
import sys


def seeds_of(text):
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def quantile(values, q):
    v = sorted(values)
    if not v:
        return float("nan")
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--build", default="build")
    ap.add_argument("--rates", default="0.05,0.1,0.2")
    ap.add_argument("--seeds", default="1-10")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    provisional, coordinated, phase_per_robot, phase_total = [], [], [], []
    for rate in a.rates.split(","):
        for seed in seeds_of(a.seeds):
            run = os.path.join(a.out, f"lab-{rate}-{seed}")
            cmd = [os.path.join(a.build, "intman"), "run", "--quiet", "--backend", "kinematic",
                   "--scenario", "lab", "--rate", rate, "--seed", str(seed),
                   "--save-problems", "all", "--out", run]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
            with open(os.path.join(run, "problems.jsonl")) as f:
                for line in f:
                    p = json.loads(line)
                    kind = p["problem"]["kind"]
                    (provisional if kind == "provisional" else coordinated).append(p["solve_time_s"])
            with open(os.path.join(run, "phases.csv"), newline="") as f:
                for row in csv.DictReader(f):
                    n = int(row["n_provisional"])
                    if n > 0:
                        t = float(row["precedence_s"]) + float(row["solve_s"])
                        phase_total.append(t)
                        phase_per_robot.append(t / n)
    measures = [("provisional solve per robot (Δ_p)", provisional),
                ("coordinated solve per robot", coordinated),
                ("coordinated phase per robot (Δ_c)", phase_per_robot),
                ("coordinated phase, whole", phase_total)]
    with open(os.path.join(a.out, "lab_compute_times.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["measure", "count", "median_s", "p999_s", "max_s"])
        for name, v in measures:
            w.writerow([name, len(v), quantile(v, 0.5), quantile(v, 0.999), max(v)])
            print(f"{name:36} {len(v):7d}  median {1e6 * quantile(v, 0.5):9.1f} us"
                  f"  p99.9 {1e6 * quantile(v, 0.999):9.1f} us  max {1e6 * max(v):9.1f} us")
    print("paper (its Python on its PC): Δ_p = 0.1 s, Δ_c = 0.2 s")


if __name__ == "__main__":
    main()
