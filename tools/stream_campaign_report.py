#!/usr/bin/env python3
"""Report of a stream campaign (tools/stream_campaign.sh).

Reads every OUT_DIR/streams/POLICY-RATE-SEED run directory (summary.json,
check.json, problems.jsonl of the failed solves, verdicts.csv of Ipopt on
them) and writes, next to them:
  streams.csv    one row per stream
  failures.csv   one row per failed solve, with Ipopt's verdict
  deferrals.csv  per policy and rate: the most consecutive deferrals of one
                 robot (max and mean over the seeds), failures and NaN
and prints a summary. With --before OTHER_OUT_DIR, the deferral table shows
both campaigns side by side.
Usage: stream_campaign_report.py OUT_DIR [--before OTHER_OUT_DIR]
"""
import argparse
import csv
import json
import math
import os
import sys
from collections import defaultdict


def non_finite_text(message):
    m = message.lower()
    return "nan" in m or " inf" in m or "-inf" in m


def read_stream(path):
    name = os.path.basename(path)
    policy, rate, seed = name.rsplit("-", 2)
    with open(os.path.join(path, "summary.json")) as f:
        s = json.load(f)
    check_ok, check_violations = None, None
    try:
        with open(os.path.join(path, "check.json")) as f:
            c = json.load(f)
        check_ok, check_violations = bool(c.get("ok")), c.get("total_violations")
    except (OSError, ValueError):
        pass
    verdicts = {}
    vpath = os.path.join(path, "verdicts.csv")
    if os.path.exists(vpath):
        with open(vpath, newline="") as f:
            for row in csv.DictReader(f):
                verdicts[int(row["index"])] = row["reference_status"]
    failures = []
    ppath = os.path.join(path, "problems.jsonl")
    if os.path.exists(ppath):
        with open(ppath) as f:
            for i, line in enumerate(f, start=1):
                r = json.loads(line)
                p = r["problem"]
                failures.append({
                    "policy": policy, "rate": rate, "seed": seed, "index": i,
                    "kind": p["kind"], "robot": p["robot"]["id"],
                    "t_s": p["node_times"][0], "steps": len(p["node_times"]) - 1,
                    "status": r["status"], "iterations": r["iterations"],
                    "message": r["message"],
                    "ipopt_status": verdicts.get(i, "not replayed"),
                })
    d = s.get("max_consecutive_deferrals", {})
    row = {
        "policy": policy, "rate": rate, "seed": seed,
        "robots": s.get("robots_admitted"), "objective_m": s.get("objective"),
        "solves": s.get("solves"), "solves_skipped": s.get("solves_skipped"),
        "solver_failures": s.get("solver_failures"),
        "numerical_errors": sum(1 for x in failures if x["status"] == "numerical_error"),
        "non_finite_messages": sum(1 for x in failures if non_finite_text(x["message"])),
        "fallback_solver": s.get("fallback_solver", "none"),
        "fallback_solver_solves": s.get("fallback_solver_solves", 0),
        "fallback_solver_successes": s.get("fallback_solver_successes", 0),
        "fallback_solver_infeasible": s.get("fallback_solver_infeasible", 0),
        "max_consecutive_deferrals": d.get("count"),
        "deferred_robot": d.get("robot"),
        "deferral_causes": ";".join(f"{k}:{v}" for k, v in sorted(d.get("causes", {}).items())),
        "safety_violations": s.get("safety_violations"),
        "checker_ok": check_ok, "checker_violations": check_violations,
    }
    return row, failures


def read_campaign(out):
    root = os.path.join(out, "streams")
    streams, failures = [], []
    for name in sorted(os.listdir(root)):
        path = os.path.join(root, name)
        if os.path.isdir(path) and os.path.exists(os.path.join(path, "summary.json")):
            row, f = read_stream(path)
            streams.append(row)
            failures.extend(f)
    streams.sort(key=lambda r: (r["policy"], float(r["rate"]), int(r["seed"])))
    return streams, failures


def deferral_table(streams):
    groups = defaultdict(list)
    for r in streams:
        groups[(r["policy"], r["rate"])].append(r)
    table = {}
    for key, rows in groups.items():
        counts = [r["max_consecutive_deferrals"] or 0 for r in rows]
        table[key] = {
            "streams": len(rows),
            "max": max(counts), "mean": sum(counts) / len(counts),
            "failures": sum(r["solver_failures"] or 0 for r in rows),
            "streams_with_failures": sum(1 for r in rows if r["solver_failures"]),
            "non_finite": sum(r["non_finite_messages"] for r in rows),
        }
    return table


def write_csv(path, rows, fields):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow(r)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--before", help="an earlier campaign to compare deferrals with")
    a = ap.parse_args()
    streams, failures = read_campaign(a.out)
    if not streams:
        sys.exit(f"stream_campaign_report.py: {a.out}/streams: no run directories")
    write_csv(os.path.join(a.out, "streams.csv"), streams, list(streams[0].keys()))
    write_csv(os.path.join(a.out, "failures.csv"), failures,
              ["policy", "rate", "seed", "index", "kind", "robot", "t_s", "steps", "status",
               "iterations", "message", "ipopt_status"])
    table = deferral_table(streams)
    before = deferral_table(read_campaign(a.before)[0]) if a.before else {}
    rows = []
    for (policy, rate), t in sorted(table.items(), key=lambda kv: (kv[0][0], float(kv[0][1]))):
        row = {"policy": policy, "rate": rate, "streams": t["streams"],
               "max_consecutive_deferrals": t["max"],
               "mean_max_consecutive_deferrals": round(t["mean"], 2),
               "solver_failures": t["failures"], "streams_with_failures": t["streams_with_failures"],
               "non_finite": t["non_finite"]}
        if a.before:
            b = before.get((policy, rate), {})
            row.update({"before_max_consecutive_deferrals": b.get("max"),
                        "before_mean_max_consecutive_deferrals":
                            round(b["mean"], 2) if b else None,
                        "before_solver_failures": b.get("failures"),
                        "before_non_finite": b.get("non_finite")})
        rows.append(row)
    write_csv(os.path.join(a.out, "deferrals.csv"), rows, list(rows[0].keys()))

    n = len(streams)
    ok = sum(1 for r in streams if r["checker_ok"])
    unsafe = sum(1 for r in streams if r["safety_violations"])
    verdicts = defaultdict(int)
    for f in failures:
        verdicts[f["ipopt_status"]] += 1
    print(f"streams: {n}; intman-check OK: {ok}; streams with safety violations: {unsafe}")
    print(f"solves: {sum(r['solves'] or 0 for r in streams)}; "
          f"skipped by ReachBound: {sum(r['solves_skipped'] or 0 for r in streams)}")
    print(f"solver failures: {len(failures)} in "
          f"{sum(1 for r in streams if r['solver_failures'])} streams; "
          f"numerical_error: {sum(r['numerical_errors'] for r in streams)}; "
          f"messages with a non-finite value (NaN/inf): {sum(r['non_finite_messages'] for r in streams)}")
    print("Ipopt's verdict on the failed problems: " +
          (", ".join(f"{k} {v}" for k, v in sorted(verdicts.items())) or "none"))
    fb = sum(r["fallback_solver_solves"] for r in streams)
    print(f"fallback solves: {fb}; gave the plan: "
          f"{sum(r['fallback_solver_successes'] for r in streams)}; proved infeasible: "
          f"{sum(r['fallback_solver_infeasible'] for r in streams)}")
    for f in failures:
        print(f"  {f['policy']} {f['rate']} seed {f['seed']} #{f['index']}: {f['kind']} robot "
              f"{f['robot']} t {f['t_s']:g} s ({f['steps']} steps): ipm {f['status']} "
              f"({f['message']}); Ipopt {f['ipopt_status']}")
    header = "policy  rate   max deferrals (mean)"
    if a.before:
        header += "   before: max (mean)"
    print(header)
    for r in rows:
        line = (f"{r['policy']:<7} {r['rate']:<5} {r['max_consecutive_deferrals']:>6} "
                f"({r['mean_max_consecutive_deferrals']:.2f})")
        if a.before and r["before_max_consecutive_deferrals"] is not None:
            line += (f"   {r['before_max_consecutive_deferrals']:>6} "
                     f"({r['before_mean_max_consecutive_deferrals']:.2f})")
        print(line)


if __name__ == "__main__":
    main()
