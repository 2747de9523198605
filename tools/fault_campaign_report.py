#!/usr/bin/env python3
"""The figures of a fault campaign (tools/fault_campaign.sh OUT_DIR).

Reads OUT_DIR/runs/<backend>-<policy>-<rate>/ (summary.json, faults.csv) and
what intman-check said of each (.check, .check.rc); writes OUT_DIR/runs.csv
(a row per run) and OUT_DIR/faults.csv (every fault of every run, with its
run), and prints: the faults of each kind, the collisions, the violations of
the guarantee and what was outside the design, the robots left in the RoI,
and per kind the median and worst recovery and the throughput lost
(docs/design.md §17.4, §17.5).
Usage: tools/fault_campaign_report.py OUT_DIR
"""
import csv
import json
import re
import statistics
import sys
from pathlib import Path


def checker(run: Path):
    text = Path(f"{run}.check").read_text() if Path(f"{run}.check").exists() else ""
    rc = int(Path(f"{run}.check.rc").read_text()) if Path(f"{run}.check.rc").exists() else -1
    lines = [line for line in text.splitlines() if "result:" in line]
    line = lines[-1] if lines else ""
    m = re.search(r"(\d+) violations?", line)
    o = re.search(r"(\d+) outside the design", line)
    return rc, int(m.group(1)) if m else 0, int(o.group(1)) if o else 0


def number(text):
    return float(text) if text not in ("", None) else None


def write(path: Path, rows):
    if not rows:
        path.write_text("")
        return
    names = list(rows[0].keys())
    for row in rows:
        names += [k for k in row if k not in names]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=names)
        w.writeheader()
        w.writerows(rows)


def main(out: Path) -> int:
    runs, faults = [], []
    for run in sorted(p for p in (out / "runs").iterdir() if p.is_dir()):
        backend, policy, rate = run.name.split("-", 2)
        s = json.loads((run / "summary.json").read_text())
        with (run / "faults.csv").open() as f:
            mine = [dict(row, run=run.name) for row in csv.DictReader(f)]
        faults += mine
        began = [f for f in mine if f["t_begin"]]
        check_rc, violations, outside = checker(run)
        kinds = [f["kind"] for f in began]
        runs.append({
            "backend": backend, "policy": policy, "rate": float(rate), "seed": s["seed"],
            "run_rc": int(Path(f"{run}.rc").read_text()),
            "stalls": kinds.count("stall"), "lags": kinds.count("lag"),
            "closures": kinds.count("closure"),
            "closures_announced": sum(f["kind"] == "closure" and f["announced"] == "1"
                                      for f in began),
            "never_began": len(mine) - len(began),
            "collisions": s["safety_violations"] + s.get("world_collisions", 0),
            "check_rc": check_rc, "violations": violations, "outside_design": outside,
            "admitted": s["robots_admitted"], "exited": s["robots_exited"],
            "left_in_roi": s["robots_admitted"] - s["robots_exited"],
            "held": s.get("supervision", {}).get("held", 0),
            "J": s["objective"], "throughput": s["throughput"],
            "J_fault_free": s.get("fault_costs", {}).get("fault_free", {}).get("J"),
        })
    write(out / "runs.csv", runs)
    write(out / "faults.csv", faults)
    total = lambda key: sum(r[key] for r in runs)  # noqa: E731
    print(f"runs: {len(runs)} ({', '.join(sorted({r['backend'] for r in runs}))}; "
          f"{', '.join(sorted({r['policy'] for r in runs}))}; rates "
          f"{sorted({r['rate'] for r in runs})})")
    print(f"faults that began: stalls {total('stalls')}, lags {total('lags')}, closures "
          f"{total('closures')} ({total('closures_announced')} announced); never began "
          f"{total('never_began')}")
    print(f"collisions: {total('collisions')}; violations of the guarantee (intman-check): "
          f"{total('violations')} in {sum(r['check_rc'] != 0 for r in runs)} runs; outside the "
          f"design: {total('outside_design')}")
    print(f"robots left in the RoI at the end: {total('left_in_roi')} of {total('admitted')} "
          f"(runs with any: {sum(r['left_in_roi'] > 0 for r in runs)})")
    print(f"{'kind':8} {'faults':>6} {'detected':>8} {'delayed':>7} {'median_rec_s':>12} "
          f"{'worst_rec_s':>11} {'never_rec':>9} {'thr_lost':>8} {'dist_lost_m':>11}")
    for kind in ("stall", "lag", "closure"):
        g = [f for f in faults if f["kind"] == kind and f["t_begin"]]
        if not g:
            continue
        rec = [number(f["recovery_s"]) for f in g if f["recovery_s"]]
        thr = [number(f["throughput_lost"]) for f in g if f["throughput_lost"]]
        dist = [number(f["distance_lost_m"]) for f in g if f["distance_lost_m"]]
        print(f"{kind:8} {len(g):6d} {sum(bool(f['t_detected']) for f in g):8d} "
              f"{sum(int(f['robots_delayed'] or 0) for f in g):7d} "
              f"{statistics.median(rec) if rec else float('nan'):12.1f} "
              f"{max(rec) if rec else float('nan'):11.1f} {len(g) - len(rec):9d} "
              f"{statistics.mean(thr) if thr else float('nan'):8.3f} "
              f"{statistics.mean(dist) if dist else float('nan'):11.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
