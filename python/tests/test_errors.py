"""Bad input from Python: an exception of the right kind whose message is one
line, the one `intman run` prints (without "intman: error: ") for the same
mistake; nothing is written and the interpreter lives on."""

import os

import pytest

import intman
from conftest import SHORT, SHORT_ARGS, intman_cli

BASE = dict(SHORT)


def run_with(**changes):
    return lambda tmp: intman.run("sim-2", **{**BASE, **changes})


def malformed_toml(tmp):
    (tmp / "bad.toml").write_text("[timing\nplan_step_s = 1\n")
    return intman.Scenario.load(tmp / "bad.toml")


def missing_network(tmp):
    (tmp / "net.toml").write_text('network = "no-such.net.xml"\n')
    return intman.run(tmp / "net.toml", world="kinematic")


def foreign_out(tmp):
    (tmp / "taken").mkdir()
    (tmp / "taken" / "mine.txt").write_text("not intman's")
    return intman.run("sim-2", out=tmp / "taken", **BASE)


def set_field(name, value):
    def f(tmp):
        setattr(intman.Scenario.load("sim-2"), name, value)
    return f


# (id, the call, the exception, the options of `intman run` that make the same
# mistake, over SHORT_ARGS (None: an option left out), or None)
CASES = [
    ("unknown preset", lambda tmp: intman.Scenario.load("no-such-preset"), FileNotFoundError,
     {"--scenario": "no-such-preset"}),
    ("missing file", lambda tmp: intman.run(str(tmp / "none.toml")), FileNotFoundError,
     {"--scenario": "{tmp}/none.toml"}),
    ("malformed TOML", malformed_toml, ValueError, {"--scenario": "{tmp}/bad.toml"}),
    ("missing network", missing_network, ValueError,
     {"--scenario": "{tmp}/net.toml", "--rate": None, "--duration": None,
      "--warmup": None, "--seed": None, "--policy": None}),
    ("unknown policy", run_with(policy="nope"), ValueError, {"--policy": "nope"}),
    ("policy file missing", run_with(policy="cml:file=/no/such.policy.json"), ValueError,
     {"--policy": "cml:file=/no/such.policy.json"}),
    ("unknown world", run_with(world="nope"), ValueError, {"--backend": "nope"}),
    ("negative rate", run_with(rate=-1.0), ValueError, {"--rate": "-1"}),
    ("negative seed", run_with(seed=-1), ValueError, {"--seed": "-1"}),
    ("plan step", run_with(plan_step=0.7), ValueError, {"--plan-step": "0.7"}),
    ("lane rates", run_with(rate=None, lane_rates="1=x"), ValueError, {"--rate": None, "--lane-rates": "1=x"}),
    ("duration beyond bounds", run_with(duration=1e9), ValueError, {"--duration": "1e9"}),
    ("foreign out", foreign_out, ValueError, {"--out": "{tmp}/taken"}),
    ("world option elsewhere", run_with(world_options={"traci": "localhost:8813"}), ValueError,
     {"--traci": "localhost:8813"}),
    ("unknown solver", run_with(solver="nope"), ValueError, None),
    ("unknown world option", run_with(world_options={"nope": 1}), ValueError, None),
    ("save problems without out", run_with(save_problems="all"), ValueError, None),
    ("seed as text", run_with(seed="7"), TypeError, None),
    ("duration as text", run_with(duration="long"), TypeError, None),
    ("scenario of a wrong type", lambda tmp: intman.run(42), TypeError, None),
    ("field of a wrong type", set_field("duration_s", "long"), TypeError, None),
    ("field out of bounds", set_field("vmax_mps", -1.0), ValueError, None),
    ("bool as a number", run_with(rate=True), TypeError, None),
    ("compare without policies", lambda tmp: intman.compare("sim-2", []), ValueError, None),
    ("compare unknown policy", lambda tmp: intman.compare("sim-2", ["nope"], out=tmp / "c"),
     ValueError, None),
    ("compare jobs", lambda tmp: intman.compare("sim-2", ["ttr"], jobs=-1), ValueError, None),
    ("compare streams", lambda tmp: intman.compare("sim-2", ["ttr"], streams="2"), TypeError,
     None),
]


@pytest.mark.parametrize("call,error,cli", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_raises_one_line(tmp_path, monkeypatch, intman_exe, call, error, cli):
    monkeypatch.chdir(tmp_path)
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(error) as e:
        call(tmp_path)
    message = str(e.value)
    assert message and "\n" not in message
    if error is not TypeError:
        assert isinstance(e.value, ValueError)  # every bad input is a ValueError too
    if cli is not None:
        options = dict(zip(SHORT_ARGS[::2], SHORT_ARGS[1::2]))
        options.update(cli)
        args = [f"{k}={v.replace('{tmp}', str(tmp_path))}" for k, v in options.items()
                if v is not None]
        status, _, stderr = intman_cli("run", "--quiet", *args, check=False)
        assert status == 2
        assert stderr.splitlines()[-1] == "intman: error: " + message
    after = sorted(p for p in os.listdir(tmp_path) if not p.startswith(".intman"))
    assert [p for p in after if p not in before and p not in ("bad.toml", "net.toml", "taken")] \
        == []
    assert not [p for p in os.listdir(tmp_path) if ".partial" in p]


def test_scenario_key_that_is_not_one():
    with pytest.raises(KeyError):
        intman.Scenario.load("sim-2")["timing.no_such_key"]
    with pytest.raises(ValueError) as e:
        intman.Scenario.load("sim-2")["timing.no_such_key"] = 1.0
    assert "no_such_key" in str(e.value)
