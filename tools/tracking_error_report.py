#!/usr/bin/env python3
"""Report of tools/tracking_error_sweep.sh: the paper's Fig. 14.

For each SIM in sim-1, sim-2 it joins OUT/SIM-compare/streams.csv (one row
per scenario directory and policy) with OUT/SIM-grid/manifest.csv (the rate,
seed and robots.tracking_error_bound_m of each directory), averages the
throughput over the policies and seeds of each (rate, b), and writes
  OUT/fig14.csv   sim, rate, b_m, b_over_L, streams, throughput_mean,
                  reduction_percent (against b = 0 at the same rate)
  OUT/fig14.png   the reduction against the rate, one line per b, one panel
                  per simulation setting (gnuplot)
Usage: tracking_error_report.py OUT
"""
import csv
import os
import re
import subprocess
import sys
from collections import defaultdict

B_KEY = "robots.tracking_error_bound_m"


def robot_length(scenario_dir):
    """L of a generated scenario directory (its scenario.toml) [m]."""
    with open(os.path.join(scenario_dir, "scenario.toml")) as f:
        m = re.search(r"^length_m = ([0-9.eE+-]+)", f.read(), re.M)
    if not m:
        sys.exit(f"{scenario_dir}/scenario.toml: no robots.length_m")
    return float(m.group(1))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    rows = []
    for sim in ("sim-1", "sim-2"):
        grid = os.path.join(out, sim + "-grid")
        with open(os.path.join(grid, "manifest.csv"), newline="") as f:
            points = {}
            for r in csv.DictReader(f):
                points[os.path.normpath(os.path.join(grid, r["path"]))] = (
                    float(r["rate"]), float(r[B_KEY]))
        sums = defaultdict(lambda: [0.0, 0])
        with open(os.path.join(out, sim + "-compare", "streams.csv"), newline="") as f:
            for r in csv.DictReader(f):
                if r["status"] != "ok":
                    sys.exit(f"{sim}: stream {r['index']} {r['status']}")
                if int(r["check_violations"]) != 0:
                    sys.exit(f"{sim}: stream {r['index']}: {r['check_violations']} violations")
                key = points[os.path.normpath(r["scenario"])]
                sums[key][0] += float(r["throughput"])
                sums[key][1] += 1
        length = robot_length(next(iter(points)))
        for (rate, b), (total, n) in sorted(sums.items()):
            base_total, base_n = sums[(rate, 0.0)]
            mean, base = total / n, base_total / base_n
            rows.append({"sim": sim, "length_m": length, "rate": rate, "b_m": b, "b_over_L": round(b / length, 6),
                         "streams": n, "throughput_mean": mean,
                         "reduction_percent": 100.0 * (base - mean) / base})
    with open(os.path.join(out, "fig14.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow(r)
    script = ['set terminal pngcairo size 1400,560 font "DejaVu Sans,11"',
              f'set output "{os.path.join(out, "fig14.png")}"',
              "set multiplot layout 1,2",
              "set grid", "set key top left", "set xzeroaxis lt -1",
              "set xlabel 'average arrival rate [robots/lane/s]'",
              "set ylabel 'reduction in throughput against b = 0 [%]'"]
    for sim in ("sim-1", "sim-2"):
        mine = [r for r in rows if r["sim"] == sim]
        bs = sorted({r["b_m"] for r in mine if r["b_m"] > 0})
        n = mine[0]["streams"]
        script.append(f"set title '{sim}: throughput over {n} streams per point "
                      "(policies x seeds), robots fixed across b' noenhanced")
        plots, data = [], []
        for i, b in enumerate(bs):
            data.append(f"$b{i} << EOD")
            data += [f"{r['rate']} {r['reduction_percent']}" for r in mine if r["b_m"] == b]
            data.append("EOD")
            plots.append(f"$b{i} using 1:2 with linespoints lw 2 pt 7 "
                         f"title 'b = {b:g} m = {b / mine[0]['length_m']:g} L'")
        script += data
        script.append("plot " + ", ".join(plots))
    script.append("unset multiplot")
    subprocess.run(["gnuplot"], input="\n".join(script) + "\n", text=True, check=True)
    for r in rows:
        print(f"{r['sim']:6} rate {r['rate']:<5} b {r['b_m']:<7g} ({r['b_over_L']:g} L) "
              f"throughput {r['throughput_mean']:.5f}  reduction {r['reduction_percent']:6.2f} %")
    print(f"-> {os.path.join(out, 'fig14.csv')}, {os.path.join(out, 'fig14.png')}")


if __name__ == "__main__":
    main()
