"""A Python policy that fails (raises, returns NaN, the wrong length or type,
runs past its limit) or cannot be made (unknown module or attribute, not
callable, no name): from intman.run a Python exception of one line naming
the policy and the phase, the policy's own exception as its cause; from the
command line one line and a non-zero exit, nothing written."""

import math
import subprocess
import sys

import numpy as np
import pytest

import intman
from conftest import SHORT_ARGS

RUN = dict(world="kinematic", seed=7, rate=0.1, duration=60.0, warmup=10.0)

BAD = '''
import numpy as np

def raises(s):
    raise ZeroDivisionError("no order today")

def nan(s):
    return [float("nan")] * len(s.pending)

def inf(s):
    return np.full(len(s.pending), np.inf)

def short(s):
    return [1.0] * (len(s.pending) + 1)

def text(s):
    return "abc"

def none(s):
    return None

def strings(s):
    return ["a"] * len(s.pending)

def huge(s):
    return [10**400] * len(s.pending)

def matrix(s):
    return np.zeros((len(s.pending), 2))

def loop(s):
    while True:
        pass

class BadInit:
    def __init__(self):
        raise RuntimeError("cannot make me")

class NoMethod:
    precedence = 3

number = 7
'''


@pytest.fixture(scope="module")
def bad_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "pytest_bad_policies.py").write_text(BAD)
    sys.path.insert(0, str(d))
    yield d
    sys.path.remove(str(d))


PHASE = "at phase k = 1, t = 6 s: "


@pytest.mark.parametrize("name, error, says, cause", [
    ("raises", ValueError, PHASE + "raised ZeroDivisionError: no order today", ZeroDivisionError),
    ("nan", ValueError, PHASE + "index 0 (robot 1) is nan", None),
    ("inf", ValueError, PHASE + "index 0 (robot 1) is inf", None),
    ("short", ValueError, PHASE + "returned 4 indices for the 3 robots of V_p", None),
    ("text", TypeError, PHASE + "returned a 'str', not a sequence of numbers", None),
    ("none", TypeError, PHASE + "returned a 'NoneType', not a sequence of numbers", None),
    ("strings", TypeError, PHASE + "returned a 'str' at 0, not a number", None),
    ("huge", ValueError, PHASE + "returned a 'int' at 0 that overflows a double", None),
    ("matrix", TypeError, PHASE + "returned an array of 2 dimension(s)", None),
    ("loop,timeout_s=0.2", ValueError, PHASE + "took longer than timeout_s = 0.2 s", TimeoutError),
    ("BadInit", ValueError, "making an instance of its class raised RuntimeError", RuntimeError),
    ("NoMethod", TypeError, "its precedence is a 'int', not a method", None),
    ("number", TypeError, "a 'int' is not callable and has no precedence() method", None),
    ("nothing", ValueError, "module 'pytest_bad_policies' has no attribute 'nothing'",
     AttributeError),
])
def test_a_bad_policy_is_one_python_exception(bad_dir, name, error, says, cause, tmp_path):
    with pytest.raises(error) as e:
        intman.run("sim-2", policy=f"python:pytest_bad_policies.{name}", out=tmp_path / "run",
                   **RUN)
    message = str(e.value)
    label = "python:pytest_bad_policies." + name.split(",")[0]
    # One that cannot be made is refused as every bad --policy is.
    prefix = "" if says.startswith(PHASE) else "--policy: "
    assert message.startswith(f"{prefix}policy '{label}'") and says in message, message
    assert "\n" not in message
    if error is ValueError:
        assert isinstance(e.value, intman.InputError)
    assert (cause is None and e.value.__cause__ is None) or isinstance(e.value.__cause__, cause)
    assert list(tmp_path.iterdir()) == []  # nothing written, nothing left staged


@pytest.mark.parametrize("spec, says", [
    ("python:no_such_module_here.f", "cannot import module 'no_such_module_here': "
     "ModuleNotFoundError"),
    ("python:nodots", "expected python:MODULE.FUNCTION"),
    ("python:", "expected python:MODULE.FUNCTION, got 'python:'"),
    ("python", "name the callable it runs: python:MODULE.FUNCTION"),
    ("python:m.f,timeout_s=-1", "timeout_s=-1: must be a number of seconds > 0"),
    ("python:m.f,wait=1", "policy 'python' takes no parameter 'wait'"),
])
def test_a_spec_that_names_no_callable_is_a_value_error(spec, says):
    with pytest.raises(intman.InputError) as e:
        intman.run("sim-2", policy=spec, **RUN)
    assert says in str(e.value) and "\n" not in str(e.value), str(e.value)


@pytest.mark.parametrize("call, prefix", [
    (lambda: intman.run("sim-2", policy="python:no_such_module_here.f", **RUN), "--policy: "),
    (lambda: intman.CrossingOrderEnv("sim-2", reference_policy="python:no_such_module_here.f"),
     "reference_policy: "),
    (lambda: intman.compare("sim-2", ["python:no_such_module_here.f"], rates=[0.1], streams=1,
                            backend="kinematic"), "--policies: "),
])
def test_a_callable_that_cannot_be_made_is_named_as_other_bad_policies(call, prefix, tmp_path,
                                                                        monkeypatch):
    monkeypatch.chdir(tmp_path)  # intman.compare's default --out
    with pytest.raises(intman.InputError) as e:
        call()
    assert str(e.value).startswith(prefix + "policy 'python:no_such_module_here.f': cannot "
                                   "import module"), str(e.value)
    assert isinstance(e.value.__cause__, ModuleNotFoundError)


def test_a_failing_callable_is_named_by_its_qualified_name():
    def broken(s):
        return [math.nan] * len(s.pending)

    with pytest.raises(intman.InputError, match=r"^policy 'python:test_a_failing_callable_is_"
                       r"named_by_its_qualified_name.<locals>.broken' at phase k = 1"):
        intman.run("sim-2", policy=broken, **RUN)
    with pytest.raises(TypeError, match="run\\(\\): policy: expected a str or a Python policy"):
        intman.run("sim-2", policy=5, **RUN)
    # The interpreter goes on: a good policy runs after the bad ones.
    assert intman.run("sim-2", policy=lambda s: np.zeros(len(s.pending)), **RUN).ok


@pytest.mark.parametrize("spec, says", [
    ("python:pytest_bad_policies.raises",
     "policy 'python:pytest_bad_policies.raises' at phase k = 1, t = 6 s: raised "
     "ZeroDivisionError: no order today"),
    ("python:pytest_bad_policies.text", "returned a 'str', not a sequence of numbers"),
    ("python:pytest_bad_policies.loop,timeout_s=0.2", "took longer than timeout_s = 0.2 s"),
    ("python:no_such_module_here.f", "cannot import module 'no_such_module_here'"),
    ("python:", "expected python:MODULE.FUNCTION"),
])
def test_the_command_line_says_it_in_one_line(bad_dir, intman_exe, tmp_path, spec, says):
    args = [a if a != "ttr" else spec for a in SHORT_ARGS]
    p = subprocess.run([intman_exe, "run", "--quiet", *args, "--out", str(tmp_path / "run")],
                       cwd=bad_dir, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("intman: error: ") and p.stderr.count("\n") == 1, p.stderr
    assert says in p.stderr, p.stderr
    assert list(tmp_path.iterdir()) == []
