#!/usr/bin/env python3
"""The general policy against the heuristics and a junction's own policy, per
rate, from the `intman compare` directories of tools/general_policy_compare.sh
(issue 35's tables). One block per directory: per rate, J̄ of the general
policy, of the best heuristic (its name) and of the own policy (the Sim-2
policy on Sim-2 ... Sim-9: `cml`; on an unseen junction: a `cml:file=` other
than the general one) when there is one, E of the general policy against
each (paired streams, %: positive, the general policy covers more distance),
and each policy's saturated throughput as a fraction of the junction's
capacity bound (`intman capacity`). Usage: tools/general_policy_report.py DIR ..."""
import csv
import sys

HEURISTICS = ["fcfs", "cfifo", "ttr", "pdt", "cdt"]


def report(path):
    rows = list(csv.DictReader(open(f"{path}/tables.csv")))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    general = next(p for p in policies if p.endswith("general.policy.json"))
    own = [p for p in policies if p != general and p.startswith("cml")]
    by = {(r["policy"], r["rate"]): r for r in rows}
    print(f"== {path.rstrip('/').split('/')[-1]} (capacity {float(rows[0]['capacity']):.3f} robots/s)")
    print("rate,J_general,best_heuristic,J_best,E_vs_best_%,E_vs_best_ci95,"
          + ("J_own,E_vs_own_%,E_vs_own_ci95," if own else "")
          + "thr_fraction_general,thr_fraction_best" + (",thr_fraction_own" if own else ""))
    for rate in dict.fromkeys(r["rate"] for r in rows):
        g = by[(general, rate)]
        best = max((h for h in HEURISTICS if (h, rate) in by),
                   key=lambda h: float(by[(h, rate)]["objective_mean"]))
        b = by[(best, rate)]
        cells = [rate, f"{float(g['objective_mean']):.1f}", best, f"{float(b['objective_mean']):.1f}",
                 f"{float(b['E_percent_mean']):.2f}", f"{float(b['E_percent_ci95']):.2f}"]
        if own:
            o = by[(own[0], rate)]
            cells += [f"{float(o['objective_mean']):.1f}", f"{float(o['E_percent_mean']):.2f}",
                      f"{float(o['E_percent_ci95']):.2f}"]
        cells += [f"{float(g['throughput_fraction_of_capacity']):.3f}",
                  f"{float(b['throughput_fraction_of_capacity']):.3f}"]
        if own:
            cells.append(f"{float(by[(own[0], rate)]['throughput_fraction_of_capacity']):.3f}")
        print(",".join(cells))
    viol = sum(int(r["check_violations"]) for r in rows)
    coll = sum(int(r["world_collisions"]) for r in rows)
    failed = sum(int(r["failed"]) for r in rows)
    print(f"# streams failed {failed}, intman-check violations {viol}, world collisions {coll}")


for d in sys.argv[1:]:
    report(d)
