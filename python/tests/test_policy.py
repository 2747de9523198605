"""Crossing-order policies written in Python (docs/design.md §16): ttr in
Python gives ttr's run byte for byte, through intman.run and through the
command line's --policy python:MODULE.FUNCTION; the snapshot; objects,
classes and comparisons; Ctrl-C during a Python policy."""

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import intman
from conftest import PHASE_TIMINGS, SHORT, SHORT_ARGS, intman_cli, read_csv_columns

# ttr's index exactly as TimeToReactIndex (controller/src/precedence_policy.cpp):
# -d / v with d = -x (not below 0) and v clamped to 1e-6.
POLICIES = '''
import os
import numpy as np

def ttr(snapshot):
    p = snapshot.pending
    d = np.maximum(-p["x"], 0.0)
    return -d / np.maximum(p["v"], 1e-6)

class Ttr:
    made = 0
    def __init__(self):
        Ttr.made += 1
    def precedence(self, snapshot):
        return [float(i) for i in ttr(snapshot)]

def loop(snapshot):
    marker = os.environ.get("INTMAN_TEST_MARKER")
    if marker:  # the test's sign that the call runs, and what ended it
        open(marker, "w").close()
    try:
        while True:
            pass
    except BaseException as e:
        if marker:
            with open(marker + ".end", "w") as f:
                f.write(type(e).__name__)
        raise

def stubborn(snapshot):
    while True:  # goes on after each TimeoutError (an Exception)
        try:
            while True:
                pass
        except Exception:
            pass
'''

FILES = ["robots.csv", "trajectories.csv", "collisions.csv"]


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("policies")
    (d / "pytest_policies.py").write_text(POLICIES)
    sys.path.insert(0, str(d))
    yield d
    sys.path.remove(str(d))


def ttr_index(snapshot):
    p = snapshot.pending
    return -np.maximum(-p["x"], 0.0) / np.maximum(p["v"], 1e-6)


def phases_without_timings(run_dir):
    columns = read_csv_columns(run_dir / "phases.csv")
    return {k: v for k, v in columns.items() if k not in PHASE_TIMINGS}


def assert_same_run(a, b):
    for name in FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert phases_without_timings(a) == phases_without_timings(b)


@pytest.fixture(scope="module")
def ttr_run(tmp_path_factory, intman_exe):
    out = tmp_path_factory.mktemp("ttr") / "run"
    intman_cli("run", "--quiet", *SHORT_ARGS, "--out", str(out))
    return out


def test_a_python_ttr_gives_ttrs_run_through_intman_run(ttr_run, policy_dir, tmp_path):
    args = {k: v for k, v in SHORT.items() if k != "policy"}
    r = intman.run("sim-2", policy=ttr_index, out=tmp_path / "fn", **args)
    assert r.summary["policy"] == "python:ttr_index"
    assert_same_run(ttr_run, tmp_path / "fn")
    intman.run("sim-2", policy="python:pytest_policies.ttr", out=tmp_path / "spec", **args)
    assert_same_run(ttr_run, tmp_path / "spec")


def test_a_python_ttr_gives_ttrs_run_through_the_command_line(ttr_run, policy_dir, tmp_path,
                                                               intman_exe):
    args = [a if a != "ttr" else "python:pytest_policies.ttr" for a in SHORT_ARGS]
    # The current directory is first on the embedded interpreter's sys.path.
    p = subprocess.run([intman_exe, "run", "--quiet", *args,
                        "--out", str(tmp_path / "cli")], cwd=policy_dir, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert_same_run(ttr_run, tmp_path / "cli")


def test_an_object_with_precedence_and_a_class(ttr_run, policy_dir, tmp_path):
    import pytest_policies

    args = {k: v for k, v in SHORT.items() if k != "policy"}
    r = intman.run("sim-2", policy=pytest_policies.Ttr(), out=tmp_path / "obj", **args)
    assert r.summary["policy"] == "python:Ttr"
    assert_same_run(ttr_run, tmp_path / "obj")
    made = pytest_policies.Ttr.made
    intman.run("sim-2", policy="python:pytest_policies.Ttr", **args)
    assert pytest_policies.Ttr.made == made + 1  # once per run


def test_the_snapshot_holds_the_robots_features_and_geometry():
    seen = []

    def policy(s):
        seen.append(s)
        return np.zeros(len(s.pending))

    intman.run("sim-2", policy=policy, world="kinematic", seed=7, rate=0.1, duration=30.0,
               warmup=5.0)
    assert seen and all(len(s.pending) > 0 for s in seen)
    s = seen[-1]
    assert s.pending.dtype.names == ("id", "lane", "x", "v", "priority", "vmax", "umax", "length",
                                     "t_arrival", "provisional_phases", "min_wait")
    assert s.scheduled.dtype.names == ("id", "lane", "x", "v", "priority", "t_exit")
    assert s.features.shape == (len(s.pending), 10) and len(intman.feature_names()) == 10
    assert np.array_equal(s.features[:, 1], s.pending["v"])  # speed_mps
    assert np.array_equal(s.features[:, 7], s.pending["min_wait"])
    assert s.t == pytest.approx(s.k * 6.0) and s.plan_step_s > 0 and s.horizon_s > 0
    assert list(s.geometry.lane_ids) == [1, 2, 3, 4, 5, 6, 7, 8]
    assert s.geometry.conflicts.shape == (8, 8) and not s.geometry.conflicts.diagonal().any()
    assert all(a.geometry is seen[0].geometry for a in seen)  # made once per run
    assert any(len(a.scheduled) > 0 for a in seen)
    with pytest.raises((ValueError, AttributeError, TypeError)):
        s.pending["x"][0] = 1.0  # read-only
    with pytest.raises((AttributeError, TypeError)):
        s.k = 3


def test_a_comparison_of_python_policies(policy_dir):
    r = intman.compare("sim-2", ["ttr", ttr_index, "python:pytest_policies.ttr"], rates=[0.1],
                       streams=1, jobs=2)
    assert r.report["failed"] == 0
    rows = {p: (m, t) for p, m, t in zip(r.tables["policy"], r.tables["objective_mean"],
                                         r.tables["ttc_weighted_mean"])}
    assert set(rows) == {"ttr", "python:ttr_index", "python:pytest_policies.ttr"}
    assert rows["ttr"] == rows["python:ttr_index"] == rows["python:pytest_policies.ttr"]


def test_the_command_line_compares_a_python_policy(policy_dir, tmp_path, intman_exe):
    p = subprocess.run([intman_exe, "compare", "--backend", "kinematic", "--scenario", "sim-2",
                        "--policies", "ttr,python:pytest_policies.ttr", "--rates", "0.1",
                        "--streams", "1", "--out", str(tmp_path / "cmp")], cwd=policy_dir,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    tables = read_csv_columns(tmp_path / "cmp" / "tables.csv")
    assert tables["policy"] == ["ttr", "python:pytest_policies.ttr"]
    assert tables["objective_mean"][0] == tables["objective_mean"][1]


def wait_for(marker, process=None):
    """Until `marker` is there (the policy's call runs), or `process` ended."""
    for _ in range(3000):
        if marker.exists() or (process is not None and process.poll() is not None):
            return
        time.sleep(0.01)


def ended(p, timeout=30):
    """(stdout, stderr) of `p`; the test fails if it does not end within `timeout` s."""
    try:
        return p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        pytest.fail(f"still running after {timeout} s: {out} {err}")


def test_ctrl_c_during_a_python_policy_stops_the_run(policy_dir, tmp_path, monkeypatch):
    # timeout_s=20: without Ctrl-C, the call would end as an InputError instead.
    marker = tmp_path / "started"
    monkeypatch.setenv("INTMAN_TEST_MARKER", str(marker))
    pid = os.getpid()

    def interrupt():
        wait_for(marker)
        os.kill(pid, signal.SIGINT)

    thread = threading.Thread(target=interrupt)
    thread.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            intman.run("sim-2", policy="python:pytest_policies.loop,timeout_s=20",
                       world="kinematic", seed=7, rate=0.1, out=tmp_path / "run")
    finally:
        thread.join()
    assert sorted(os.listdir(tmp_path)) == ["started", "started.end"]
    assert (tmp_path / "started.end").read_text() == "KeyboardInterrupt"


def policy_process(intman_exe, args, policy_dir, marker):
    return subprocess.Popen([intman_exe, *args], cwd=policy_dir, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "INTMAN_TEST_MARKER": str(marker)})


def test_ctrl_c_stops_intman_run_during_a_python_policy(policy_dir, tmp_path, intman_exe):
    # intman keeps its own SIGINT handler; the policy's watchdog sees its flag.
    marker = tmp_path / "started"
    args = [a if a != "ttr" else "python:pytest_policies.loop,timeout_s=60" for a in SHORT_ARGS]
    p = policy_process(intman_exe, ["run", "--quiet", *args, "--out", str(tmp_path / "run")],
                       policy_dir, marker)
    wait_for(marker, p)
    p.send_signal(signal.SIGINT)
    _, err = ended(p)
    assert p.returncode == 130, err
    assert "interrupted (signal 2)" in err
    assert sorted(os.listdir(tmp_path)) == ["started", "started.end"]
    assert (tmp_path / "started.end").read_text() == "KeyboardInterrupt"


def test_a_policy_that_catches_its_timeout_error_is_stopped_still(policy_dir, tmp_path,
                                                                 intman_exe):
    args = [a if a != "ttr" else "python:pytest_policies.stubborn,timeout_s=0.2"
            for a in SHORT_ARGS]
    p = policy_process(intman_exe, ["run", "--quiet", *args, "--out", str(tmp_path / "run")],
                       policy_dir, tmp_path / "started")
    _, err = ended(p)
    assert p.returncode == 2, err
    assert "took longer than timeout_s = 0.2 s" in err and list(tmp_path.iterdir()) == []


STUBBORN = '''
import intman
try:
    intman.run("sim-2", policy="python:pytest_policies.stubborn,timeout_s=0.2", world="kinematic",
               seed=7, rate=0.1)
except intman.InputError as e:
    print(type(e.__cause__).__name__, e, flush=True)
'''


def test_a_policy_that_catches_its_timeout_error_gets_policy_timeout(policy_dir, tmp_path):
    assert issubclass(intman.PolicyTimeout, BaseException)
    assert not issubclass(intman.PolicyTimeout, Exception)
    (tmp_path / "script.py").write_text(STUBBORN)
    p = subprocess.Popen([sys.executable, str(tmp_path / "script.py")], cwd=policy_dir,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    out, err = ended(p)
    assert out.startswith("PolicyTimeout policy 'python:pytest_policies.stubborn' at phase"), err
    assert "took longer than timeout_s = 0.2 s" in out


def test_ctrl_c_stops_intman_compare_during_a_python_policy(policy_dir, tmp_path, intman_exe):
    # intman compare's own SIGINT flag reaches the policy's call in its in-process
    # stream, which leaves no row: the same command goes on with it.
    marker, out = tmp_path / "started", tmp_path / "cmp"
    p = policy_process(intman_exe, ["compare", "--backend", "kinematic", "--scenario", "sim-2",
                                    "--policies", "python:pytest_policies.loop,ttr",
                                    "--rates", "0.1", "--streams", "1", "--out", str(out)],
                       policy_dir, marker)
    wait_for(marker, p)
    p.send_signal(signal.SIGINT)
    _, err = ended(p)
    assert p.returncode == 130, err
    # Ended by the interrupt, not by its timeout_s (10 s): no row, none failed.
    assert (tmp_path / "started.end").read_text() == "KeyboardInterrupt"
    assert (out / "streams.csv").read_text().count("\n") == 1  # its header alone


COMPARE_INTERRUPTED = '''
import os, signal, sys, threading, time
import intman

def interrupt():
    while not os.path.exists(os.environ["INTMAN_TEST_MARKER"]):
        time.sleep(0.01)
    os.kill(os.getpid(), signal.SIGINT)

threading.Thread(target=interrupt, daemon=True).start()
try:
    intman.compare("sim-2", ["python:pytest_policies.loop,timeout_s=60", "ttr"], rates=[0.1],
                   streams=1, out=sys.argv[1])
except KeyboardInterrupt:
    print("interrupted", flush=True)
'''


def test_ctrl_c_stops_intman_compare_of_the_module_during_a_python_policy(policy_dir,
                                                                         tmp_path):
    (tmp_path / "script.py").write_text(COMPARE_INTERRUPTED)
    marker = tmp_path / "started"
    p = subprocess.Popen([sys.executable, str(tmp_path / "script.py"), str(tmp_path / "cmp")],
                         cwd=policy_dir, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env={**os.environ, "INTMAN_TEST_MARKER": str(marker),
                                         "PYTHONPATH": os.pathsep.join(sys.path)})
    out, err = ended(p)
    assert p.returncode == 0 and out == "interrupted\n", err
    assert (tmp_path / "started.end").read_text() == "KeyboardInterrupt"
    assert (tmp_path / "cmp" / "streams.csv").read_text().count("\n") == 1
