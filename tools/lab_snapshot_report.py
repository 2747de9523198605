#!/usr/bin/env python3
"""The snapshot experiments' TTC per policy (paper Fig. 17c), from the run
directories tools/lab_snapshots.sh wrote (INIT-POLICY-seedN): each robot's
time to cross t_exit - t_arrival (robots.csv), over the 3 initializations x 3
runs per policy. Writes snapshot_ttc.csv (one row per robot and run) and
snapshot_ttc.png (box: 1st-3rd quartile, whiskers: 10th-90th percentile,
bold line: mean, as in the paper), and prints the table.

    tools/lab_snapshot_report.py OUT
"""
import csv
import os
import statistics
import subprocess
import sys


def percentile(values, p):
    s = sorted(values)
    k = (len(s) - 1) * p
    lo, hi = int(k), min(int(k) + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def main():
    out = sys.argv[1]
    rows = []
    for name in sorted(os.listdir(out)):
        path = os.path.join(out, name, "robots.csv")
        if not os.path.isfile(path):
            continue
        init, policy, seed = name.split("-", 2)
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                if not r["t_exit"]:
                    sys.exit(f"{path}: robot {r['robot']} did not cross")
                rows.append({"init": init, "policy": policy, "seed": seed.removeprefix("seed"),
                             "robot": r["robot"], "lane": r["lane"], "priority": r["priority"],
                             "ttc_s": float(r["t_exit"]) - float(r["t_arrival"])})
    if not rows:
        sys.exit(f"{out}: no run directories")
    with open(os.path.join(out, "snapshot_ttc.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    policies = []
    for r in rows:
        if r["policy"] not in policies:
            policies.append(r["policy"])
    stats = []
    for p in policies:
        v = [r["ttc_s"] for r in rows if r["policy"] == p]
        runs = len({(r["init"], r["seed"]) for r in rows if r["policy"] == p})
        stats.append((p, runs, len(v), statistics.mean(v), percentile(v, 0.1), percentile(v, 0.25),
                      percentile(v, 0.5), percentile(v, 0.75), percentile(v, 0.9)))
    data = ["$ttc << EOD"]
    for i, s in enumerate(stats):
        # x, box min (q1), whisker min (p10), whisker max (p90), box max (q3), mean
        data.append(f"{i} {s[5]} {s[4]} {s[8]} {s[7]} {s[3]}")
    data.append("EOD")
    labels = ", ".join(f"'{s[0]}' {i}" for i, s in enumerate(stats))
    script = ['set terminal pngcairo size 900,520 font "DejaVu Sans,11"',
              f'set output "{os.path.join(out, "snapshot_ttc.png")}"',
              "set title 'Snapshots (i)-(iii), 3 runs each, fleet emulator: time to cross per robot' "
              "noenhanced",
              "set ylabel 'TTC = t_X - t_A [s]' noenhanced", "set grid ytics",
              f"set xtics ({labels})", f"set xrange [-0.6:{len(stats) - 0.4}]",
              "set boxwidth 0.5", "set style fill solid 0.25", "unset key"] + data + [
              "plot $ttc using 1:2:3:4:5 with candlesticks lw 1.5 whiskerbars 0.5, "
              "$ttc using 1:6:6:6:6 with candlesticks lw 4 lc rgb 'black'"]
    subprocess.run(["gnuplot"], input="\n".join(script) + "\n", text=True, check=True)
    print(f"{'policy':9} {'runs':>4} {'robots':>6} {'mean':>7} {'p10':>7} {'q1':>7} {'median':>7} "
          f"{'q3':>7} {'p90':>7}  [s]")
    for s in stats:
        print(f"{s[0]:9} {s[1]:>4} {s[2]:>6} " + " ".join(f"{x:7.2f}" for x in s[3:]))
    print(f"-> {os.path.join(out, 'snapshot_ttc.csv')}, {os.path.join(out, 'snapshot_ttc.png')}")


if __name__ == "__main__":
    main()
