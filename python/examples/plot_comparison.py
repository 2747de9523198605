#!/usr/bin/python3
"""Draws J-bar against the rate, one line per policy with its 95 % interval,
from a comparison that it runs (intman.compare) or reads (--from DIR, a
directory of `intman compare --out DIR` or of intman.compare(out=DIR)).

    PYTHONPATH=build/python /usr/bin/python3 python/examples/plot_comparison.py \
        --policies fcfs,random,ttr,cml --rates 0.05,0.1,0.15,0.2 --streams 5 --png cmp.png
    PYTHONPATH=build/python /usr/bin/python3 python/examples/plot_comparison.py \
        --from runs/learn-crossing-order/compare

The table is tables.csv (objective_mean, objective_ci95 per scenario, policy
and rate); one PNG per scenario is drawn (matplotlib, the Agg backend: no
display needed).
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402

import intman  # noqa: E402


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--from", dest="source", metavar="DIR",
                   help="read DIR/tables.csv instead of running a comparison")
    p.add_argument("--scenario", default="sim-2", help="scenario of the comparison run")
    p.add_argument("--policies", default="fcfs,random,ttr,cml",
                   help="policies of the comparison run, comma-separated")
    p.add_argument("--rates", default="0.05,0.1,0.15,0.2",
                   help="rates of the comparison run [robots/lane/s], comma-separated")
    p.add_argument("--streams", type=int, default=5, help="streams per policy and rate")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: every core)")
    p.add_argument("--out", default=None,
                   help="keep the comparison run in this directory (resumed when it holds it)")
    p.add_argument("--png", default=None,
                   help="the PNG to write (default: DIR/comparison.png with --from or --out, "
                        "else comparison.png); with several scenarios, one per scenario "
                        "named PNG-STEM_SCENARIO.png")
    return p.parse_args(argv)


def label(policy):
    """A policy spec, shortened for the legend (a file's name, not its path)."""
    name, _, params = policy.partition(":")
    if params.startswith("file="):
        return f"{name} ({os.path.basename(params[len('file='):])})"
    return policy


def plot(tables, scenario, png):
    rows = tables[tables["scenario"] == scenario]
    fig, ax = plt.subplots(figsize=(8.0, 4.2), dpi=120)
    policies = list(dict.fromkeys(rows["policy"]))  # first-seen order
    # Each policy's points a little apart along the rate, so that the intervals show.
    span = np.ptp(rows["rate"]) if len(rows) else 0.0
    step = 0.012 * (span if span > 0 else 0.1)
    for i, policy in enumerate(policies):
        r = np.sort(rows[rows["policy"] == policy], order="rate")
        ax.errorbar(r["rate"] + (i - (len(policies) - 1) / 2) * step, r["objective_mean"],
                    yerr=r["objective_ci95"], marker="o", capsize=3, label=label(policy))
    ax.set_xlabel("arrival rate [robots/lane/s]")
    ax.set_ylabel("mean objective J [m]")
    ax.set_title(f"{os.path.basename(scenario)}: J against rate (95 % intervals)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off the lines
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)


def main(argv=None):
    args = parse_args(argv)
    if args.source:
        path = os.path.join(args.source, "tables.csv")
        if not os.path.isfile(path):
            sys.exit(f"plot_comparison.py: error: --from {args.source}: no tables.csv there")
        tables = intman.read_csv(path)
        directory = args.source
    else:
        rates = [float(r) for r in args.rates.split(",")]
        c = intman.compare(args.scenario, args.policies.split(","), rates=rates,
                           streams=args.streams, jobs=args.jobs, out=args.out,
                           base=args.policies.split(",")[-1])
        tables, directory = c.tables, args.out
        if c.report.get("failed"):
            print(f"warning: {c.report['failed']} streams failed", file=sys.stderr)
    png = args.png or os.path.join(directory or ".", "comparison.png")
    scenarios = list(dict.fromkeys(tables["scenario"]))
    for scenario in scenarios:
        stem = os.path.splitext(os.path.basename(scenario))[0]
        target = png if len(scenarios) == 1 else f"{os.path.splitext(png)[0]}_{stem}.png"
        plot(tables, scenario, target)
        print(f"wrote {target}")
    for r in tables:
        print(f"  {os.path.basename(r['scenario'])} {label(r['policy']):28s} rate {r['rate']:<5g} "
              f"J {r['objective_mean']:8.1f} +- {r['objective_ci95']:.1f} m "
              f"({r['streams']} streams)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
