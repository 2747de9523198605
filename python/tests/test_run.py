"""intman.run: the same run as `intman run`, its records equal to its files."""

import json
import math
import os

import numpy as np
import pytest

import intman
from conftest import (PHASE_TIMINGS, SHORT, TIMING_KEYS, field_value, intman_cli,
                      read_csv_columns, short_args)

FILES = ["robots.csv", "legs.csv", "trajectories.csv", "phases.csv", "collisions.csv"]


def _summary_sans_timings(summary):
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


@pytest.mark.parametrize("world", ["kinematic", "sumo"])
def test_run_directory_is_byte_identical_to_intman_run(tmp_path, intman_exe, world):
    intman_cli("run", "--quiet", *short_args(world), "--out", str(tmp_path / "cli"))
    r = intman.run(intman.Scenario.load("sim-2"), out=tmp_path / "py", **{**SHORT, "world": world})
    assert r.out == str(tmp_path / "py")
    cli, py = tmp_path / "cli", tmp_path / "py"
    names = sorted(os.listdir(cli))
    assert names == sorted(os.listdir(py))
    assert {"robots.csv", "trajectories.csv", "summary.json", ".intman-output.json"} <= set(names)
    for name in names:
        a, b = (cli / name).read_bytes(), (py / name).read_bytes()
        if name == "summary.json":
            assert _summary_sans_timings(json.loads(a)) == _summary_sans_timings(json.loads(b))
        elif name == "phases.csv":
            ca, cb = read_csv_columns(cli / name), read_csv_columns(py / name)
            assert list(ca) == list(cb)
            for col in ca:
                if col not in PHASE_TIMINGS:
                    assert ca[col] == cb[col], col
        else:
            assert a == b, name


@pytest.mark.parametrize("world", ["kinematic", "sumo"])
def test_records_equal_the_files(tmp_path, world):
    # Under SUMO trajectories.csv has the plan and the plane poses as well.
    r = intman.run("sim-2", out=tmp_path / "run", **{**SHORT, "world": world})
    tables = {"robots.csv": r.robots, "legs.csv": r.legs, "trajectories.csv": r.trajectories,
              "phases.csv": r.phases, "collisions.csv": r.collisions}
    for name, array in tables.items():
        columns = read_csv_columns(tmp_path / "run" / name)
        assert list(array.dtype.names) == list(columns), name
        assert len(array) == len(next(iter(columns.values())) if columns else [])
        for col, texts in columns.items():
            kind = array.dtype[col].kind
            assert kind in "ifU", (name, col, kind)
            expected = [field_value(t, {"U": "s"}.get(kind, kind)) for t in texts]
            got = array[col].tolist()
            if name == "phases.csv" and col in PHASE_TIMINGS:
                continue  # timings: the file's run and the records' are one run
            if kind == "f":
                assert np.array_equal(np.array(got), np.array(expected), equal_nan=True), (name, col)
            else:
                assert got == expected, (name, col)
    assert len(r.robots) > 10 and len(r.trajectories) > 1000
    assert len(r.legs) == len(r.robots) and set(r.legs["junction"]) == {"c"}


def test_summary_is_summary_json(tmp_path):
    r = intman.run("sim-2", out=tmp_path / "run", **SHORT)
    assert r.summary == json.loads((tmp_path / "run" / "summary.json").read_text())
    assert r.summary["policy"] == "ttr" and r.summary["seed"] == 7
    assert r.ok and r.summary["backend"] == "kinematic"


def test_a_run_without_out_writes_nothing_and_gives_the_same_records(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = intman.run("sim-2", **SHORT)
    assert r.out is None and os.listdir(tmp_path) == []
    w = intman.run("sim-2", out=tmp_path / "run", **SHORT)
    for name in ("robots", "legs", "trajectories", "collisions"):
        assert np.array_equal(getattr(r, name), getattr(w, name)), name
    assert _summary_sans_timings(r.summary) == _summary_sans_timings(w.summary)


def test_to_pandas_reads_as_read_csv(tmp_path):
    import pandas as pd

    r = intman.run("sim-2", out=tmp_path / "run", **SHORT)
    frames = r.to_pandas()
    for name in ("robots", "legs", "trajectories", "collisions"):
        expected = pd.read_csv(tmp_path / "run" / f"{name}.csv", keep_default_na=False,
                               na_values=[""])
        got = frames[name]
        assert list(got.columns) == list(expected.columns)
        if len(expected):
            pd.testing.assert_frame_equal(got, expected, check_dtype=False, check_exact=True)


def test_scenario_changes_are_the_runs_options(tmp_path):
    # Setting the scenario's fields to the values of --rate and --duration
    # gives the run those options give (the summary's scenario included).
    sc = intman.Scenario.load("sim-2")
    sc.update(rate_per_lane=0.1, duration_s=60.0, warmup_s=10.0, seed=7)
    a = intman.run(sc, policy="ttr", world="kinematic")
    b = intman.run("sim-2", **SHORT)
    assert np.array_equal(a.trajectories, b.trajectories)
    assert a.summary["scenario_config"] == b.summary["scenario_config"]
    assert math.isclose(a.summary["objective"], b.summary["objective"], rel_tol=0, abs_tol=0)
