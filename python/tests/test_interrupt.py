"""Ctrl-C during intman.run: KeyboardInterrupt, and nothing written or left staged."""

import os
import signal
import threading
import time

import pytest

import intman


def _interrupt_after(seconds):
    pid = os.getpid()
    timer = threading.Timer(seconds, lambda: os.kill(pid, signal.SIGINT))
    timer.start()
    return timer


def test_sigint_stops_a_long_run_and_leaves_nothing(tmp_path):
    # About 15 s of work if it ran to the end; the interrupt comes after 0.5 s.
    sc = intman.Scenario.load("sim-2")
    sc.duration_s = 3000.0
    timer = _interrupt_after(0.5)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        intman.run(sc, policy="ttr", world="kinematic", seed=7, rate=0.1, out=tmp_path / "run")
    timer.join()
    assert time.monotonic() - start < 5.0  # stopped, not finished
    assert os.listdir(tmp_path) == []  # no run directory, no .run.partial-*


def test_the_next_run_after_an_interrupt_works(tmp_path):
    sc = intman.Scenario.load("sim-2")
    sc.duration_s = 3000.0
    timer = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        intman.run(sc, world="kinematic", rate=0.1)
    timer.join()
    r = intman.run("sim-2", world="kinematic", seed=7, rate=0.1, duration=30.0, warmup=5.0,
                   out=tmp_path / "after")
    assert r.ok and sorted(os.listdir(tmp_path)) == ["after"]


def test_sigint_stops_a_comparison_and_keeps_its_rows(tmp_path):
    # Two workers on 3000 s streams: tens of seconds if it ran to the end.
    sc = intman.Scenario.load("sim-2")
    sc.duration_s = 3000.0
    (tmp_path / "long.toml").write_text(sc.to_toml())
    timer = _interrupt_after(1.0)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        intman.compare(str(tmp_path / "long.toml"), ["ttr", "fcfs"], rates=[0.1], streams=2,
                       jobs=2, out=tmp_path / "cmp")
    timer.join()
    assert time.monotonic() - start < 10.0
    # As intman compare: the directory stays, resumable, with no run left in it.
    assert (tmp_path / "cmp" / "compare.json").exists()
    assert not (tmp_path / "cmp" / "tables.csv").exists()
    runs = tmp_path / "cmp" / ".runs"
    assert not runs.exists() or not any(runs.rglob("*.csv"))
