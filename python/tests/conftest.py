"""Shared pieces of the pytest suites of the module intman (run by ctest
python.* with PYTHONPATH=build/python and INTMAN_EXE=build/intman)."""

import csv
import math
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
INTMAN = os.environ.get("INTMAN_EXE", str(ROOT / "build" / "intman"))

# A short stream of sim-2 on the kinematic world: well under a second.
SHORT = dict(policy="ttr", world="kinematic", seed=7, rate=0.1, duration=60.0, warmup=10.0)
SHORT_ARGS = ["--backend", "kinematic", "--scenario", "sim-2", "--policy", "ttr", "--rate", "0.1",
              "--seed", "7", "--duration", "60", "--warmup", "10"]


def short_args(backend="kinematic"):
    """SHORT_ARGS with another --backend."""
    return [backend if i > 0 and SHORT_ARGS[i - 1] == "--backend" else a
            for i, a in enumerate(SHORT_ARGS)]


# summary.json's timings: the only values two runs of one command differ in.
TIMING_KEYS = {"wall_time_s", "solve_time_s", "backend_time_s", "backend_us_per_robot_step"}
# phases.csv's two timing columns.
PHASE_TIMINGS = {"precedence_s", "solve_s"}


def intman_cli(*args, check=True):
    """The intman program with `args`: (exit status, stdout, stderr)."""
    p = subprocess.run([INTMAN, *args], capture_output=True, text=True, timeout=120)
    if check and p.returncode != 0:
        raise AssertionError(f"intman {' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def read_csv_columns(path):
    """A CSV file as {column: [field text, ...]} in its column order."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}


def field_value(text, kind):
    if kind == "i":
        return int(text)
    if kind == "f":
        return float(text) if text != "" else math.nan
    return text


@pytest.fixture(scope="session")
def intman_exe():
    if not os.path.exists(INTMAN):
        pytest.fail(f"{INTMAN} is not built (INTMAN_EXE names the intman program)")
    return INTMAN
