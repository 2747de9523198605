#!/usr/bin/env python3
"""The figures of a fault campaign (tools/fault_campaign.sh OUT_DIR).

Reads OUT_DIR/runs/<backend>-<policy>-<rate>/ (summary.json, faults.csv,
supervision.csv) and what intman-check said of each (.check, .check.rc);
writes OUT_DIR/runs.csv (a row per run) and OUT_DIR/faults.csv (every fault
of every run, with its run), and prints: the faults of each kind, the
collisions, the violations of the guarantee and what was outside the design,
the robots left in the RoI, and per kind the median and worst recovery and
the throughput lost (docs/design.md §17.4, §17.5).
Usage: tools/fault_campaign_report.py OUT_DIR
"""
import json
import re
import sys
from pathlib import Path

import pandas as pd


def checker(run: Path):
    text = Path(f"{run}.check").read_text() if Path(f"{run}.check").exists() else ""
    rc = int(Path(f"{run}.check.rc").read_text()) if Path(f"{run}.check.rc").exists() else -1
    last = [line for line in text.splitlines() if "result:" in line]
    line = last[-1] if last else ""
    m = re.search(r"(\d+) violations?", line)
    o = re.search(r"(\d+) outside the design", line)
    return rc, int(m.group(1)) if m else 0, int(o.group(1)) if o else 0


def main(out: Path) -> int:
    runs, faults = [], []
    for run in sorted(p for p in (out / "runs").iterdir() if p.is_dir()):
        backend, policy, rate = run.name.split("-", 2)
        s = json.loads((run / "summary.json").read_text())
        f = pd.read_csv(run / "faults.csv")
        f.insert(0, "run", run.name)
        faults.append(f)
        check_rc, violations, outside = checker(run)
        began = f[f.t_begin.notna()]
        runs.append({
            "backend": backend, "policy": policy, "rate": float(rate), "seed": s["seed"],
            "run_rc": int(Path(f"{run}.rc").read_text()),
            "stalls": int((began.kind == "stall").sum()), "lags": int((began.kind == "lag").sum()),
            "closures": int((began.kind == "closure").sum()),
            "closures_announced": int(((began.kind == "closure") & (began.announced == 1)).sum()),
            "never_began": int(f.t_begin.isna().sum()),
            "collisions": s["safety_violations"] + s.get("world_collisions", 0),
            "check_rc": check_rc, "violations": violations, "outside_design": outside,
            "admitted": s["robots_admitted"], "exited": s["robots_exited"],
            "left_in_roi": s["robots_admitted"] - s["robots_exited"],
            "held": s.get("supervision", {}).get("held", 0),
            "J": s["objective"], "throughput": s["throughput"],
            "J_fault_free": s.get("fault_costs", {}).get("fault_free", {}).get("J"),
        })
    r = pd.DataFrame(runs)
    fa = pd.concat(faults, ignore_index=True)
    r.to_csv(out / "runs.csv", index=False)
    fa.to_csv(out / "faults.csv", index=False)
    pd.set_option("display.width", 200)
    print(f"runs: {len(r)} ({', '.join(sorted(r.backend.unique()))}; "
          f"{', '.join(sorted(r.policy.unique()))}; rates {sorted(r.rate.unique())})")
    print(f"faults that began: stalls {r.stalls.sum()}, lags {r.lags.sum()}, closures "
          f"{r.closures.sum()} ({r.closures_announced.sum()} announced); never began "
          f"{r.never_began.sum()}")
    began = fa[fa.t_begin.notna()].copy()
    print(f"collisions: {r.collisions.sum()}; violations of the guarantee (intman-check): "
          f"{r.violations.sum()} in {int((r.check_rc != 0).sum())} runs; outside the design: "
          f"{r.outside_design.sum()}")
    print(f"robots left in the RoI at the end: {r.left_in_roi.sum()} of {r.admitted.sum()} "
          f"(runs with any: {int((r.left_in_roi > 0).sum())})")
    rows = []
    for kind, g in began.groupby("kind"):
        rec = g.recovery_s.dropna()
        rows.append({"kind": kind, "faults": len(g), "detected": int(g.t_detected.notna().sum()),
                     "robots_delayed": int(g.robots_delayed.sum()),
                     "median_recovery_s": rec.median() if len(rec) else float("nan"),
                     "worst_recovery_s": rec.max() if len(rec) else float("nan"),
                     "never_recovered": int(g.recovery_s.isna().sum()),
                     "mean_throughput_lost": g.throughput_lost.mean(),
                     "mean_distance_lost_m": g.distance_lost_m.mean()})
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
