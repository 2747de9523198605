"""The examples of python/examples/ in a tiny mode: the learning example trains
for a generation, exports a policy file that `intman run --policy cml:file=F`
runs, and finds that C++ makes the PyTorch network's decisions; the plot
example draws a PNG from a comparison it runs and from one it reads."""

import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT, intman_cli

EXAMPLES = ROOT / "python" / "examples"


def run_example(script, *args):
    """The example with `args` under this interpreter and PYTHONPATH: its stdout."""
    p = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True,
                       text=True, timeout=120, env=dict(os.environ))
    assert p.returncode == 0, (f"{script} {' '.join(args)}: exit {p.returncode}\n"
                               f"{p.stdout}\n{p.stderr}")
    return p.stdout


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    pytest.importorskip("torch", reason="the learning example needs PyTorch (python3-torch)")
    out = tmp_path_factory.mktemp("learn")
    stdout = run_example("learn_crossing_order.py", "--generations", "1", "--population", "1",
                         "--streams", "1", "--duration", "30", "--test-streams", "2",
                         "--check-streams", "1", "--jobs", "1",
                         "--out", str(out))
    return out, stdout


def test_learning_example_trains_exports_and_checks(learned):
    out, stdout = learned
    assert "generation   1" in stdout
    assert (out / "training.csv").read_text().count("\n") == 2  # header and one generation
    assert (out / "compare" / "tables.csv").exists()
    # Its own checks: the env's orders phase by phase (torch against the
    # exported file's reference action), then the torch network as a Python
    # policy against cml:file=F, run directories compared.
    assert stdout.count(" 0 with another order") == 2, stdout
    assert stdout.count(": identical (") == 2, stdout
    assert "same decisions in C++: yes" in stdout
    doc = json.loads((out / "policy.json").read_text())
    assert doc["kind"] == "shared" and doc["metadata"]["generations"] == 1
    assert [len(l["weight"][0]) for l in doc["layers"]] == [10, doc["metadata"]["hidden"]]


def test_exported_policy_runs_in_cpp(learned, tmp_path):
    out, _ = learned
    policy = out / "policy.json"
    intman_cli("run", "--quiet", "--backend", "kinematic", "--scenario", "sim-2", "--policy",
               f"cml:file={policy}", "--rate", "0.2", "--seed", "3", "--duration", "30",
               "--warmup", "5", "--out", str(tmp_path / "run"))
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["policy"].startswith("cml") and summary["robots_exited"] > 0


def test_plot_example_runs_and_reads_a_comparison(tmp_path):
    pytest.importorskip("matplotlib", reason="the plot example needs matplotlib "
                                             "(python3-matplotlib)")
    ran = tmp_path / "ran"
    run_example("plot_comparison.py", "--policies", "fcfs,ttr", "--rates", "0.15,0.2",
                "--streams", "1", "--jobs", "1", "--out", str(ran))
    png = tmp_path / "read.png"
    stdout = run_example("plot_comparison.py", "--from", str(ran), "--png", str(png))
    assert stdout.count(" J ") == 4, stdout  # 2 policies x 2 rates
    for p in (ran / "comparison.png", png):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p


def test_plot_example_reads_the_learning_examples_comparison(learned, tmp_path):
    pytest.importorskip("matplotlib", reason="the plot example needs matplotlib")
    out, _ = learned
    png = tmp_path / "learned.png"
    stdout = run_example("plot_comparison.py", "--from", str(out / "compare"), "--png", str(png))
    assert "cml (policy.json)" in stdout and "cml (untrained.policy.json)" in stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
