"""A lab run from Python against the fleet emulator (build/intman-fleet), as
tests/lab/lab_interrupt_test.cpp runs `intman run --backend lab`: Ctrl-C
during the run stops every robot, writes what it ran, then raises
KeyboardInterrupt; and what a lab run's failure during the run raises."""

import json
import os
import pathlib
import re
import signal
import socket
import subprocess
import threading
import time

import pytest

import intman
from conftest import ROOT

FLEET = pathlib.Path(os.environ.get("INTMAN_BUILD_DIR", ROOT / "build")) / "intman-fleet"


def _free_ports(n):
    """`n` UDP ports of 127.0.0.1 that are free now (held together while chosen)."""
    sockets = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def _lab_config(path):
    """lab/realtime.toml with its mocap and its eight robots on free ports."""
    ports = _free_ports(9)
    text = (ROOT / "lab" / "realtime.toml").read_text()
    for i, port in enumerate(ports):
        text = re.sub(rf"1980{i}\b", str(port), text)
    path.write_text(text)
    return path


def _start_fleet(config, tmp_path):
    out = open(tmp_path / "fleet.out", "w+")
    fleet = subprocess.Popen([str(FLEET), "--lab-config", str(config), "--duration", "120",
                              "--mocap-noise", "0.001"], stdout=out,
                             stderr=open(tmp_path / "fleet.err", "w"), stdin=subprocess.DEVNULL)
    for _ in range(3000):  # it listens once it has written its first line
        if "\n" in (tmp_path / "fleet.out").read_text() or fleet.poll() is not None:
            break
        time.sleep(0.01)
    assert fleet.poll() is None, (tmp_path / "fleet.err").read_text()
    return fleet


def _stop_fleet(fleet, tmp_path):
    """Its last line once SIGINT ended it: every robot as the run left it."""
    fleet.send_signal(signal.SIGINT)
    assert fleet.wait(timeout=30) == 0, (tmp_path / "fleet.err").read_text()
    lines = [l for l in (tmp_path / "fleet.out").read_text().splitlines() if l]
    return json.loads(lines[-1])


def _interrupt_at_first_grant(tmp_path, done):
    """SIGINT to this process once the run's staged lab log has its first grant."""
    def watch():
        while not done.is_set():
            for log in tmp_path.glob(".run.partial-*/lab_log.jsonl"):
                if '"event":"grant"' in log.read_text():
                    os.kill(os.getpid(), signal.SIGINT)
                    return
            time.sleep(0.01)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


@pytest.mark.skipif(not FLEET.exists(), reason="intman-fleet is not built")
def test_ctrl_c_during_a_lab_run_writes_its_record_then_raises(tmp_path):
    config = _lab_config(tmp_path / "lab.toml")
    fleet = _start_fleet(config, tmp_path)
    done = threading.Event()
    watcher = _interrupt_at_first_grant(tmp_path, done)
    try:
        with pytest.raises(KeyboardInterrupt) as raised:
            intman.run("lab", world="lab", duration=60.0, warmup=0.0,
                       world_options={"lab-config": str(config)}, out=tmp_path / "run")
    finally:
        done.set()
        watcher.join()
        robots = _stop_fleet(fleet, tmp_path)["robots"]
    message = str(raised.value)
    assert message.startswith("interrupted (signal 2) at t = "), message
    assert message.endswith("every robot was stopped; the run up to there is written to "
                            + str(tmp_path / "run")), message
    assert len(robots) == 8 and all(r["holding"] for r in robots), robots
    out = tmp_path / "run"
    for name in ("summary.json", "robots.csv", "legs.csv", "trajectories.csv", "lab_log.jsonl",
                 "lab_session.jsonl.gz"):
        assert (out / name).exists(), name
    assert json.loads((out / "summary.json").read_text())["ended_early"] == "interrupted (signal 2)"
    assert not list(tmp_path.glob(".run.partial-*"))


@pytest.mark.parametrize("kind, error", [("world", intman.WorldError),
                                         ("input", intman.InputError), ("other", RuntimeError)])
def test_a_lab_runs_failure_during_the_run_is_raised_once_written(kind, error):
    # The emulator has no failure on demand (a robot that stops answering is
    # held, not an error): the mapping alone, as `intman run` reports it.
    with pytest.raises(error) as raised:
        intman._intman._raise_ended_early(kind, "lab: robot 3: sendto failed", "/runs/lab")
    assert str(raised.value) == (
        ("" if kind != "other" else "internal error: ")
        + "lab: robot 3: sendto failed; every robot was stopped, and the run up to t = 12.50 s "
          "is written to /runs/lab")
    if kind == "other":
        assert not isinstance(raised.value, intman.WorldError)
    with pytest.raises(intman.WorldError, match=r"t = 12\.50 s is not written \(no out=\)$"):
        intman._intman._raise_ended_early("world", "lab: x", "")
