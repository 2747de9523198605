#!/usr/bin/env python3
"""E(p) of cml against each policy, per rate, from an `intman compare --base cml`
directory's tables.csv (issue 14's tables): one row per rate, one column per
policy, E(p) % (mean over paired streams), then J̄ of cml and of the best
other policy. Usage: tools/learning_table.py DIR [--b]  (--b: B(p) instead)"""
import csv
import sys

path = sys.argv[1]
key = "B_percent_mean" if "--b" in sys.argv else "E_percent_mean"
rows = list(csv.DictReader(open(f"{path}/tables.csv")))
policies = [p for p in dict.fromkeys(r["policy"] for r in rows) if p != "cml"]
short = {p: (p.split(":")[0] if p.startswith("cmlcen") else p) for p in policies}
rates = list(dict.fromkeys(r["rate"] for r in rows))
by = {(r["policy"], r["rate"]): r for r in rows}
print("rate," + ",".join(short[p] for p in policies) + ",J_cml,best_other,J_best_other")
for rate in rates:
    cells = [f"{float(by[(p, rate)][key]):.2f}" for p in policies]
    j = float(by[("cml", rate)]["objective_mean"])
    best = max(policies, key=lambda p: float(by[(p, rate)]["objective_mean"]))
    print(f"{rate}," + ",".join(cells) +
          f",{j:.1f},{short[best]},{float(by[(best, rate)]['objective_mean']):.1f}")
viol = sum(int(r["check_violations"]) for r in rows)
coll = sum(int(r["world_collisions"]) for r in rows)
failed = sum(int(r["failed"]) for r in rows)
print(f"# streams failed {failed}, intman-check violations {viol}, world collisions {coll}")
