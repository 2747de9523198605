"""IntMan in Python: scenarios, runs and comparisons in-process, as data.

    import intman
    sc = intman.Scenario.load("sim-2")
    sc.duration_s = 120.0
    r = intman.run(sc, policy="ttr", world="kinematic", seed=7, rate=0.1)
    r.summary["objective"], r.robots["t_exit"], r.trajectories.to_pandas()

A run goes through the same configuration, checks and outputs as
`intman run` (docs/design.md §16); see python/README.md.
"""

import contextlib
import json
import math
import numbers
import os
import shutil
import tempfile

import numpy as np

from . import _intman

__all__ = [
    "InputError", "ScenarioNotFoundError", "WorldError", "Records", "Scenario", "RunResult",
    "CompareResult", "run", "compare", "policies", "worlds", "feature_names", "PolicyTimeout",
]

# Bad input: a ValueError whose message is the command line's one line
# (without "intman: error: "); a scenario that is no file, directory or preset
# is also a FileNotFoundError. A world that fails during a run: WorldError
# (a lab run's failure after its record is written, the message saying where).
InputError = _intman.InputError
ScenarioNotFoundError = _intman.ScenarioNotFoundError
WorldError = _intman.WorldError
# Raised again in a Python policy that goes on past its TimeoutError (a
# BaseException, which `except Exception` does not catch; docs/design.md §16).
PolicyTimeout = _intman.PolicyTimeout


def _pandas():
    try:
        import pandas
    except ImportError as e:
        raise ImportError("to_pandas() needs pandas (Debian: apt install python3-pandas)") from e
    return pandas


class Records(np.ndarray):
    """A NumPy structured array of one file of a run or comparison: the
    file's columns, by name and in its order (int64, float64, str; a blank
    field is NaN)."""

    def to_pandas(self):
        """The same rows as a pandas DataFrame (as pandas.read_csv reads the file)."""
        pd = _pandas()
        return pd.DataFrame({name: np.asarray(self[name]) for name in self.dtype.names})


def _records(array):
    return array.view(Records)


def _type_error(where, expected, value):
    return TypeError(f"{where}: expected {expected}, got {type(value).__name__} {value!r:.60}")


def _is_number(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _is_int(value):
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _toml_value(value, where):
    """A Python value as the TOML text of a scenario key."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if _is_int(value):
        return str(int(value))
    if _is_number(value):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        # A TOML basic string: JSON's escapes but for the surrogate pairs,
        # which TOML rejects (characters outside the BMP go as they are), and
        # DEL, which TOML wants escaped.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, where) for v in value) + "]"
    if isinstance(value, dict):
        items = []
        for k, v in value.items():
            if not _is_int(k) and not isinstance(k, str):
                raise _type_error(where, "lane ids (int) as keys", k)
            items.append(f"{_toml_value(str(k), where)} = {_toml_value(v, where)}")
        return "{" + ", ".join(items) + "}"
    raise _type_error(where, "a number, bool, str, list or dict", value)


# The scenario's fields as properties: name -> (dotted key, kind). Every key
# of scenarios/README.md is also scenario["timing.duration_s"].
_FIELDS = {
    "name": ("name", "str"),
    "description": ("description", "str"),
    "network": ("network", "str"),
    "routes": ("routes", "str"),
    "seed": ("seed", "int"),
    "policy": ("policy", "str"),
    "policy_file": ("policy_file", "str"),
    "parameter_mode": ("parameter_mode", "str"),
    "rear_end_check": ("rear_end_check", "bool"),
    "traffic_mode": ("traffic.mode", "str"),
    "rate_per_lane": ("traffic.rate_per_lane", "float"),
    "rates": ("traffic.rates", "floats"),
    "lane_rates": ("traffic.lane_rates", "lanes"),
    "length_m": ("robots.length_m", "float"),
    "width_m": ("robots.width_m", "float"),
    "tracking_error_bound_m": ("robots.tracking_error_bound_m", "float"),
    "umin_mps2": ("robots.umin_mps2", "float"),
    "umax_mps2": ("robots.umax_mps2", "float"),
    "vmax_mps": ("robots.vmax_mps", "float"),
    "lane_vmax_mps": ("robots.lane_vmax_mps", "lanes"),
    "priorities": ("robots.priorities", "floats"),
    "priority_probabilities": ("robots.priority_probabilities", "floats"),
    "plan_step_s": ("timing.plan_step_s", "float"),
    "sim_step_s": ("timing.sim_step_s", "float"),
    "coordination_period_s": ("timing.coordination_period_s", "float"),
    "horizon_s": ("timing.horizon_s", "float"),
    "reward_horizon_s": ("timing.reward_horizon_s", "float"),
    "duration_s": ("timing.duration_s", "float"),
    "warmup_s": ("timing.warmup_s", "float"),
    "drain_limit_s": ("timing.drain_limit_s", "float"),
}

_KIND_CHECKS = {
    "str": (lambda v: isinstance(v, str), "a str"),
    "int": (_is_int, "an int"),
    "bool": (lambda v: isinstance(v, bool), "a bool"),
    "float": (_is_number, "a number"),
    "floats": (lambda v: isinstance(v, (list, tuple)) and all(_is_number(x) for x in v),
               "a list of numbers"),
    "lanes": (lambda v: isinstance(v, dict) and all(_is_int(k) and _is_number(x)
                                                    for k, x in v.items()),
              "a dict {lane id (int): number}"),
}


def _field_value(kind, value):
    if kind == "float":
        return float(value)
    if kind == "floats":
        return [float(v) for v in value]
    if kind == "lanes":
        return {int(k): float(v) for k, v in value.items()}
    return value


class Scenario:
    """A scenario (scenarios/README.md) as `intman run --scenario` takes it:
    load a preset ("sim-2"), a TOML file or a generated scenario directory.
    Its fields are properties (scenario.duration_s = 120.0) and items by
    dotted key (scenario["traffic.burst.period_s"]); a change is checked as a
    scenario file is, and a bad value raises ValueError with the one-line error
    (the scenario keeps its earlier value)."""

    def __init__(self, _native):
        self._native = _native

    @classmethod
    def load(cls, name_or_path="default"):
        if isinstance(name_or_path, os.PathLike):
            name_or_path = os.fspath(name_or_path)
        if not isinstance(name_or_path, str):
            raise _type_error("Scenario.load()", "a preset name or a path (str)", name_or_path)
        return cls(_intman.Scenario.load(name_or_path))

    def to_dict(self):
        """Every field, as summary.json's scenario_config holds it."""
        return json.loads(self._native.json())

    def to_toml(self):
        """The scenario as TOML text that loads back to an equal scenario."""
        return self._native.toml()

    @property
    def source(self):
        """Where it came from (and the changes made to it), as errors name it."""
        return self._native.source

    def copy(self):
        return Scenario(self._native.copy())

    def __getitem__(self, key):
        if not isinstance(key, str):
            raise _type_error("Scenario[key]", "a dotted key (str)", key)
        value = self.to_dict()
        for part in key.split("."):
            if not isinstance(value, dict) or part not in value:
                raise KeyError(f"scenario has no key '{key}'")
            value = value[part]
        return value

    def __setitem__(self, key, value):
        if not isinstance(key, str):
            raise _type_error("Scenario[key]", "a dotted key (str)", key)
        self._native.set([(key, _toml_value(value, f"scenario {key}"))])

    def update(self, changes=None, **fields):
        """Changes several fields at once, checked together (a change that
        is valid only with another: duration_s and warmup_s): `changes` by
        dotted key, `fields` by property name."""
        pairs = []
        for key, value in (changes or {}).items():
            if not isinstance(key, str):
                raise _type_error("Scenario.update()", "dotted keys (str)", key)
            pairs.append((key, _toml_value(value, f"scenario {key}")))
        for name, value in fields.items():
            if name not in _FIELDS:
                raise TypeError(f"Scenario.update(): no field '{name}' (fields: "
                                f"{', '.join(_FIELDS)})")
            key, kind = _FIELDS[name]
            check, expected = _KIND_CHECKS[kind]
            if not check(value):
                raise _type_error(f"Scenario.{name}", expected, value)
            pairs.append((key, _toml_value(_field_value(kind, value), f"scenario {key}")))
        self._native.set(pairs)
        return self

    def __eq__(self, other):
        return isinstance(other, Scenario) and self._native == other._native

    def __repr__(self):
        return f"<intman.Scenario {self.name!r} from {self.source}>"


def _scenario_property(name, key, kind):
    check, expected = _KIND_CHECKS[kind]

    def get(self):
        value = self[key]
        return {int(k): v for k, v in value.items()} if kind == "lanes" else value

    def set(self, value):
        if not check(value):
            raise _type_error(f"Scenario.{name}", expected, value)
        self[key] = _field_value(kind, value)

    return property(get, set, doc=f"The scenario's {key}.")


for _name, (_key, _kind) in _FIELDS.items():
    setattr(Scenario, _name, _scenario_property(_name, _key, _kind))


class RunResult:
    """What a run gave: summary (summary.json as a dict) and its records as
    Records (robots.csv, legs.csv, trajectories.csv, phases.csv,
    collisions.csv: the same columns and values); out is the run directory
    written, or None."""

    def __init__(self, native):
        self.summary = json.loads(native["summary"])
        self.robots = _records(native["robots"])
        self.legs = _records(native["legs"])
        self.trajectories = _records(native["trajectories"])
        self.phases = _records(native["phases"])
        self.collisions = _records(native["collisions"])
        self.out = native["out"] or None

    @property
    def ok(self):
        """No safety violation and no collision the world registered
        (`intman run`'s exit status 0)."""
        return self.summary["safety_violations"] == 0 and self.summary["world_collisions"] == 0

    def to_pandas(self):
        """The records as DataFrames, by file stem: robots, legs, trajectories, phases,
        collisions."""
        return {name: getattr(self, name).to_pandas()
                for name in ("robots", "legs", "trajectories", "phases", "collisions")}

    def __repr__(self):
        s = self.summary
        return (f"<intman.RunResult {s.get('scenario')} {s.get('policy')} seed {s.get('seed')}: "
                f"J {s.get('objective')} m, {len(self.robots)} robots>")


def _optional(where, value, check, expected, convert=lambda v: v):
    if value is None:
        return None
    if not check(value):
        raise _type_error(where, expected, value)
    return convert(value)


def _text(where, value):
    if not isinstance(value, str):
        raise _type_error(where, "a str", value)
    return value


def _path(where, value):
    if value is None:
        return ""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise _type_error(where, "a path (str or os.PathLike) or None", value)
    return value


def _lane_rates(value):
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, dict) and all(_is_int(k) and _is_number(v) for k, v in value.items()):
        return ",".join(f"{int(k)}={float(v)!r}" for k, v in value.items())
    raise _type_error("run(): lane_rates", "a dict {lane id (int): rate} or 'LANE=RATE,...'",
                      value)


def _scenario(value, where):
    if isinstance(value, Scenario):
        return value
    if isinstance(value, (str, os.PathLike)):
        return Scenario.load(value)
    raise _type_error(where, "an intman.Scenario, a preset name or a path", value)


def _is_python_policy(value):
    """A policy written in Python: a callable, a class, or an object with a
    precedence(snapshot) method (docs/design.md §16)."""
    return not isinstance(value, (str, os.PathLike)) and (
        callable(value) or hasattr(value, "precedence"))


@contextlib.contextmanager
def _python_policies(policies):
    """The policies with each Python one replaced by its label ("python:" +
    its qualified name), by which the C++ side finds it during the call."""
    labels = []
    try:
        for p in policies:
            labels.append(_intman._register_policy(p) if _is_python_policy(p) else None)
        yield [label or p for label, p in zip(labels, policies)]
    finally:
        for label in labels:
            if label:
                _intman._forget_policy(label)


def feature_names():
    """The 10 features of Remark 6 (snapshot.features' columns), in order."""
    return _intman.feature_names()


def run(scenario="default", *, policy=None, world="kinematic", seed=None, rate=None,
        lane_rates=None, duration=None, warmup=None, plan_step=None, sim_step=None,
        horizon=None, solver="ipm", fallback_solver="ipopt", save_problems="none", out=None,
        world_options=None, world_args=(), progress=False):
    """Runs one stream in-process, as `intman run` with the same options
    (--policy, --backend world, --seed, --rate, --lane-rates, --duration,
    --warmup, --plan-step, --sim-step, --horizon, --solver, ...; None: the
    scenario's own). out=DIR also writes the run directory, byte for byte as
    `intman run --out DIR` does. world_options: the worlds' options by name
    without the dashes ({"traci": "localhost:8813", "gui": True}), world_args:
    what follows `--`. Ctrl-C stops the run (KeyboardInterrupt; nothing is
    written, but for a lab run: its robots stopped, what it ran is written,
    then KeyboardInterrupt). A lab run that fails during the run writes its
    record too, then raises the failure (WorldError, InputError); a world
    that ends the run itself raises WorldError after the run is written.
    policy: a spec ("ttr", "python:MODULE.FUNCTION") or a Python policy (a
    callable of the snapshot, a class or an object with precedence()).
    Returns a RunResult."""
    with _python_policies([policy]) as (spec,):
        return _run(scenario, spec, world, seed, rate, lane_rates, duration, warmup, plan_step,
                    sim_step, horizon, solver, fallback_solver, save_problems, out,
                    world_options, world_args, progress)


def _run(scenario, policy, world, seed, rate, lane_rates, duration, warmup, plan_step, sim_step,
         horizon, solver, fallback_solver, save_problems, out, world_options, world_args,
         progress):
    sc = _scenario(scenario, "run(): scenario")
    number = (_is_number, "a number", float)
    args = {
        "policy": _optional("run(): policy", policy, lambda v: isinstance(v, str),
                            "a str or a Python policy (a callable)"),
        "seed": _optional("run(): seed", seed, _is_int, "an int", lambda v: str(int(v))),
        "rate": _optional("run(): rate", rate, *number),
        "lane_rates": _lane_rates(lane_rates),
    }
    for name, value in (("duration", duration), ("warmup", warmup), ("plan_step", plan_step),
                        ("sim_step", sim_step), ("horizon", horizon)):
        args[name] = _optional(f"run(): {name}", value, *number)
    for name, value in (("world", world), ("solver", solver),
                        ("fallback_solver", fallback_solver), ("save_problems", save_problems)):
        args[name] = _text(f"run(): {name}", value)
    args["out"] = _path("run(): out", out)
    options = {} if world_options is None else world_options
    if not isinstance(options, dict):
        raise _type_error("run(): world_options", "a dict", options)
    for k, v in options.items():
        if not isinstance(k, str) or not isinstance(v, (str, bool, numbers.Real)):
            raise _type_error(f"run(): world_options[{k!r}]", "a str, number or bool", v)
    args["world_options"] = dict(options)
    if isinstance(world_args, str) or not all(isinstance(a, str) for a in world_args):
        raise _type_error("run(): world_args", "a list of str", world_args)
    args["world_args"] = list(world_args)
    if not isinstance(progress, bool):
        raise _type_error("run(): progress", "a bool", progress)
    args["progress"] = progress
    return RunResult(_intman.run(sc._native, **args))


def _column(values):
    """A CSV column as NumPy: int64 when every field is an integer, float64
    when every one is a number (blank: NaN), str otherwise."""
    try:
        if all(v.lstrip("-").isdigit() for v in values) and values:
            return np.array([int(v) for v in values], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(v) if v != "" else math.nan for v in values], dtype=np.float64)
    except ValueError:
        return np.array(values, dtype=str)


def read_csv(path):
    """A CSV file of intman (a run's or a comparison's) as Records."""
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    columns = [_column([r[i] if i < len(r) else "" for r in body]) for i in range(len(header))]
    dtype = [(name, c.dtype if c.dtype.kind != "U" else c.dtype.str)
             for name, c in zip(header, columns)]
    array = np.empty(len(body), dtype=dtype)
    for name, c in zip(header, columns):
        array[name] = c
    return _records(array)


class CompareResult:
    """A comparison's tables: tables (tables.csv: per scenario, policy and
    rate) and streams (streams.csv: one row per stream) as Records, and its
    report (a dict: jobs, ran, failed, check_violations, ...); out is its
    directory, or None when it was a temporary one (removed)."""

    def __init__(self, report, tables, streams, out):
        self.report = report
        self.tables = tables
        self.streams = streams
        self.out = out

    def to_pandas(self):
        return {"tables": self.tables.to_pandas(), "streams": self.streams.to_pandas()}


def _names(value, where):
    if isinstance(value, (str, os.PathLike)):
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise _type_error(where, "a list of names", value)
    names = []
    for v in value:
        if isinstance(v, os.PathLike):
            v = os.fspath(v)
        if not isinstance(v, str):
            raise _type_error(where, "a list of names (str)", v)
        names.append(v)
    return names


def compare(scenarios="default", policies=None, *, rates=None, streams=100, first_seed=1,
            backend="kinematic", base="ttr", jobs=None, out=None, progress=False):
    """Runs a comparison in-process, as `intman compare` does (--scenario,
    --policies, --rates, --streams, --first-seed, --backend, --base, -j
    jobs; None: every core), on worker processes. out=DIR keeps its directory
    (resumed when it holds the same comparison); None: a temporary one,
    removed after its tables are read. Ctrl-C stops it (KeyboardInterrupt).
    Returns a CompareResult."""
    scenario_list = _names(scenarios, "compare(): scenarios")
    if policies is None:
        policy_list = []
    elif isinstance(policies, str):
        policy_list = policies.split(",")
    elif isinstance(policies, (list, tuple)):  # Python policies too (their labels: run())
        policy_list = [p if _is_python_policy(p) else _names([p], "compare(): policies")[0]
                       for p in policies]
    else:
        policy_list = _names(policies, "compare(): policies")
    rate_list = [] if rates is None else rates
    if not isinstance(rate_list, (list, tuple)) or not all(_is_number(r) for r in rate_list):
        raise _type_error("compare(): rates", "a list of numbers", rates)
    for name, value in (("streams", streams), ("first_seed", first_seed)):
        if not _is_int(value):
            raise _type_error(f"compare(): {name}", "an int", value)
    if jobs is not None and not _is_int(jobs):
        raise _type_error("compare(): jobs", "an int or None", jobs)
    for name, value in (("backend", backend), ("base", base)):
        _text(f"compare(): {name}", value)
    if not isinstance(progress, bool):
        raise _type_error("compare(): progress", "a bool", progress)
    directory = _path("compare(): out", out)
    temporary = directory == ""
    if temporary:
        directory = tempfile.mkdtemp(prefix="intman-compare-")
    try:
        with _python_policies(policy_list) as specs:
            report = _intman.compare(scenario_list, specs, [float(r) for r in rate_list],
                                     int(streams), str(int(first_seed)), backend, base,
                                     0 if jobs is None else int(jobs), directory, progress)
        tables = read_csv(os.path.join(directory, "tables.csv"))
        rows = read_csv(os.path.join(directory, "streams.csv"))
    finally:
        if temporary:
            shutil.rmtree(directory, ignore_errors=True)
    return CompareResult(report, tables, rows, None if temporary else directory)


def policies():
    """The crossing-order policies (`intman policies`): dicts with name,
    description, parameters ({key: what it does}), needs_file (a learned
    policy's file, from file= or the scenario's policy_file) and
    runs_general_policy (without either, it runs the general policy)."""
    return _intman.policies()


def worlds():
    """The worlds a run can be made in (`intman worlds`): dicts with name,
    description, backend (run's world=), world_driven, batch, options."""
    return _intman.worlds()


# The learning environment (env.py) and its spaces (spaces.py).
from . import spaces  # noqa: E402
from .env import CrossingOrderEnv, VectorCrossingOrderEnv  # noqa: E402

__all__ += ["spaces", "CrossingOrderEnv", "VectorCrossingOrderEnv"]
