"""The learning environment of paper §IV.A (docs/design.md §16): one step is
one coordinated phase with V_p non-empty, as intman-train's collector steps
it (the kinematic world, the provisional phase, Algorithm 2).

    env = intman.CrossingOrderEnv("sim-2", rate=0.15, reward="progress")
    obs, info = env.reset(seed=7)
    while True:
        action = my_indices(obs["features"], obs["mask"])   # (N_r,): larger crosses first
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break

Gymnasium's API without gymnasium: reset(seed=...) -> (obs, info),
step(action) -> (obs, reward, terminated, truncated, info), observation_space
and action_space (intman.spaces). The stream runs on a worker thread of its
own, which waits for each action; close() (or reset(), or the env's end)
stops it.
"""

import json
import numbers
import weakref

import numpy as np

from . import _intman, spaces

__all__ = ["CrossingOrderEnv", "VectorCrossingOrderEnv"]

# Bounds of the scaled features (FeatureScales, docs/design.md §8.1): each
# divided by its largest value, but the times (no bound: a robot may wait
# long), and distance_covered_m, which a pseudo robot holds at -1. The
# position and speed come from the plans, whose rounding may pass a bound by
# 1e-16: 1e-6 of slack.
_FEATURE_LOW = np.array([-1, -1e-6, 0, 0, 0, 0, 0, 0, 0, 0], dtype=np.float32)
_FEATURE_HIGH = np.array([1 + 1e-6, 1 + 1e-6, 1, 1, 1, 1, np.inf, np.inf, 1, 1],
                         dtype=np.float32)
_FEATURE_NAMES = ["distance_covered_m", "speed_mps", "priority", "lane", "vmax_mps", "umax_mps2",
                  "time_since_arrival_s", "min_wait_s", "followers", "follower_spacing_m"]
_MAX_SEED = 2**64 - 1


def _number(where, value):
    if value is None:
        return None
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise TypeError(f"{where}: expected a number or None, got {type(value).__name__} "
                        f"{value!r:.60}")
    return float(value)


def _seed(where, value):
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise TypeError(f"{where}: expected an int or None, got {type(value).__name__} "
                        f"{value!r:.60}")
    if not 0 <= int(value) <= _MAX_SEED:
        raise ValueError(f"{where}: {int(value)} is not a seed (0 ... 2^64 - 1)")
    return int(value)


def _action(value, n_r):
    if isinstance(value, (str, bytes, dict)) or not (
            isinstance(value, (np.ndarray, list, tuple)) or hasattr(value, "__array__")):
        raise TypeError(f"step(): action: expected an array of {n_r} numbers, got "
                        f"{type(value).__name__}")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as e:  # a ragged list
        raise TypeError(f"step(): action: expected an array of {n_r} numbers ({e})") from None
    if a.dtype.kind not in "fiub":
        raise TypeError(f"step(): action: expected numbers, got an array of {a.dtype}")
    if a.shape != (n_r,):  # before the conversion, which makes a scalar 1-D
        raise ValueError(f"action: expected shape ({n_r},) (N_r indices), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


class CrossingOrderEnv:
    """One stream at a time of `scenario` (a preset name, a path or an
    intman.Scenario) on the kinematic world, at `rate` robots/lane/s
    (None: the scenario's own traffic), for `duration_s` (None: the
    scenario's) with `warmup_s`.

    Observation: {"features": (N_r, 10) float32, the scaled features of
    Remark 6 of V_p's robots (raw / feature_divisors) padded with pseudo
    robots, "mask": (N_r,) int8, 1 for the n_real real robots (the first
    rows)}. Action: N_r precedence indices (float; larger crosses first; only
    the order of the first n_real matters, which must be finite). Reward of
    a phase: "progress" (each robot of V_c's share of J: r_i (x_i(t_A + T_h)
    - x_i(t_A)); the undiscounted return is J over every robot of the stream)
    or "paper-14" (paper (14)), as intman-train computes them.

    The episode ends at the stream's end: truncated=True (a time limit),
    with info["summary"] (summary.json), info["episode_return"], and the
    run's records info["robots"], info["phases"]. reference_policy=SPEC
    (a policy of indices: "random", "ttr", "cml:file=F") puts that policy's
    indices for the same snapshot in info["reference_action"]; an agent that
    takes them runs as `intman run --policy SPEC` does on that seed."""

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, scenario="sim-2", *, rate=None, reward="progress", duration_s=None,
                 warmup_s=None, reference_policy=None):
        from . import _scenario  # the package's, once it is loaded

        sc = _scenario(scenario, "CrossingOrderEnv(): scenario")
        for name, value in (("reward", reward), ("reference_policy", reference_policy)):
            if value is not None and not isinstance(value, str):
                raise TypeError(f"CrossingOrderEnv(): {name}: expected a str, got "
                                f"{type(value).__name__} {value!r:.60}")
        if reward is None:
            raise TypeError("CrossingOrderEnv(): reward: expected 'progress' or 'paper-14'")
        self._native = _intman._EnvStream(
            sc._native, _number("CrossingOrderEnv(): rate", rate),
            _number("CrossingOrderEnv(): duration_s", duration_s),
            _number("CrossingOrderEnv(): warmup_s", warmup_s), reward, reference_policy or "")
        self._finalizer = weakref.finalize(self, self._native.close)
        self.reward_kind = reward
        self.reference_policy = reference_policy
        self.n_r = self._native.n_r
        self.feature_names = list(_FEATURE_NAMES)
        self.feature_layout = "remark6-v1"
        self.feature_divisors = self._native.feature_divisors
        self.observation_space = spaces.Dict({
            "features": spaces.Box(np.tile(_FEATURE_LOW, (self.n_r, 1)),
                                   np.tile(_FEATURE_HIGH, (self.n_r, 1)), (self.n_r, 10),
                                   np.float32),
            "mask": spaces.Box(0, 1, (self.n_r,), np.int8),
        })
        self.action_space = spaces.Box(-1.0, 1.0, (self.n_r,), np.float32)
        self._seed = None
        self._state = "new"  # new, running, ended, closed
        self._return = 0.0
        self._empty = False

    # The steps in two halves, so that the vector form starts every stream's
    # before it waits for any.
    def _begin_reset(self, seed):
        if self._state == "closed":
            raise ValueError("reset(): the environment is closed")
        if seed is None:
            seed = self._native.seed if self._seed is None else (self._seed + 1) & _MAX_SEED
        self._seed = _seed("reset(): seed", seed)
        self._state = "new"
        self._native.start(self._seed)

    def _finish_reset(self):
        view = self._native.view()
        self._state = "running"
        self._return = 0.0
        self._empty = view["ended"]
        self._last_view = view
        return self._observation(view), self._info(view)

    def _checked_action(self, action):
        """The action as float64, refused (as the native submit would) before
        any stream of a vector env is given its own."""
        if self._state == "new":
            raise ValueError("step(): before reset()")
        if self._state == "closed":
            raise ValueError("step(): the environment is closed")
        if self._state == "ended":
            raise ValueError("step(): the episode has ended; call reset()")
        a = _action(action, self.n_r)
        real = a[:self._last_view["n_real"]]
        if not np.isfinite(real).all():
            i = int(np.flatnonzero(~np.isfinite(real))[0])
            raise ValueError(f"action[{i}]: {real[i]} for a real robot (the first {len(real)} "
                             f"entries must be finite)")
        return a

    def _begin_step(self, action):
        if not self._empty:
            self._native.submit(action)

    def _finish_step(self):
        if self._empty:  # a stream without a phase: it ends at its first step
            view, reward = self._last_view, 0.0
        else:
            view = self._native.view()
            self._last_view = view
            reward = float(view["reward"])
        self._return += reward
        info = self._info(view)
        if "reward_terms" in view:
            info["reward_terms"] = view["reward_terms"]
            info["coordinated"] = view["coordinated"]
        truncated = bool(view["ended"])
        if truncated:
            from . import _records

            self._state = "ended"
            info["summary"] = json.loads(view["summary"])
            info["episode_return"] = self._return
            info["robots"] = _records(view["robots"])
            info["phases"] = _records(view["phases"])
            info["rewards_at_end"] = np.asarray(view["rewards_at_end"])
        return self._observation(view), reward, False, truncated, info

    def _observation(self, view):
        mask = np.zeros(self.n_r, dtype=np.int8)
        mask[:view["n_real"]] = 1
        return {"features": view["features"], "mask": mask}

    def _info(self, view):
        info = {"seed": self._seed, "n_real": int(view["n_real"])}
        if not view["ended"]:
            info["t"] = view["t"]
            info["k"] = view["k"]
            info["robot_ids"] = view["robot_ids"]
            if "reference_action" in view:
                info["reference_action"] = view["reference_action"]
        else:
            info["robot_ids"] = np.zeros(0, dtype=np.int64)
            if self.reference_policy:
                info["reference_action"] = np.zeros(self.n_r)
        return info

    def reset(self, *, seed=None, options=None):
        """Starts the stream of `seed` (None: the scenario's seed at the first
        reset, the last seed + 1 after it), ending the one running. Returns
        (observation, info). A stream without any phase (no robot) gives an
        observation of pseudo robots only (n_real 0) and ends at its first step."""
        self._begin_reset(seed)
        self._wait()
        return self._finish_reset()

    def step(self, action):
        """Acts on the observed phase with N_r precedence indices; returns
        (observation, reward, terminated, truncated, info): the next phase,
        the reward of this one (info["reward_terms"]: each robot's term,
        info["coordinated"]: which began their coordinated phase), and at the
        stream's end truncated=True."""
        self._begin_step(self._checked_action(action))
        self._wait()
        return self._finish_step()

    def _wait(self):
        try:
            _intman._EnvStream.wait([self._native])
        except BaseException:  # Ctrl-C or the run's error: the stream is ended
            self._state = "new" if self._state != "closed" else "closed"
            raise

    def close(self):
        """Ends the running stream (its worker thread)."""
        self._native.close()
        self._state = "closed"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"<intman.CrossingOrderEnv N_r={self.n_r} reward={self.reward_kind} "
                f"seed={self._seed} {self._state}>")


class VectorCrossingOrderEnv:
    """num_envs streams of CrossingOrderEnv(**kwargs) stepped in one call,
    each on its own worker thread, in parallel. reset(seed=s) starts the
    streams of seeds s ... s + num_envs - 1; step(actions (num_envs, N_r))
    gives the observations with a leading axis, the rewards, terminated and
    truncated as arrays and a list of infos. A stream that ends starts the
    next seed of its own (its seed + num_envs) at once: its observation is
    the new stream's first, its info the new stream's, with the ended step's
    info in info["final_info"] and its observation in info["final_observation"]."""

    def __init__(self, num_envs, scenario="sim-2", **kwargs):
        if not isinstance(num_envs, numbers.Integral) or isinstance(num_envs, bool):
            raise TypeError(f"VectorCrossingOrderEnv(): num_envs: expected an int, got "
                            f"{type(num_envs).__name__}")
        if not 1 <= num_envs <= 1024:
            raise ValueError(f"VectorCrossingOrderEnv(): num_envs: {num_envs} is not 1 ... 1024")
        self.num_envs = int(num_envs)
        self.envs = [CrossingOrderEnv(scenario, **kwargs) for _ in range(self.num_envs)]
        first = self.envs[0]
        self.n_r = first.n_r
        self.feature_names = first.feature_names
        self.feature_layout = first.feature_layout
        self.feature_divisors = first.feature_divisors
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        n = self.num_envs
        f = first.observation_space["features"]
        self.observation_space = spaces.Dict({
            "features": spaces.Box(np.broadcast_to(f.low, (n,) + f.shape),
                                   np.broadcast_to(f.high, (n,) + f.shape), (n,) + f.shape,
                                   np.float32),
            "mask": spaces.Box(0, 1, (n, self.n_r), np.int8),
        })
        self.action_space = spaces.Box(-1.0, 1.0, (n, self.n_r), np.float32)
        self._natives = [e._native for e in self.envs]

    def _stack(self, observations):
        return {k: np.stack([o[k] for o in observations]) for k in ("features", "mask")}

    def reset(self, *, seed=None, options=None):
        """Starts stream i with seed + i (None: the scenario's seed, or the
        seeds after the last ones). Returns (observations, infos)."""
        if seed is None:
            last = self.envs[0]._seed
            seed = self.envs[0]._native.seed if last is None else last + self.num_envs
        seed = _seed("reset(): seed", seed)
        for i, e in enumerate(self.envs):
            e._begin_reset((seed + i) & _MAX_SEED)
        self._wait(self._natives)
        results = [e._finish_reset() for e in self.envs]
        return self._stack([o for o, _ in results]), [i for _, i in results]

    def step(self, actions):
        if isinstance(actions, (str, bytes, dict)) or not (
                isinstance(actions, (np.ndarray, list, tuple)) or hasattr(actions, "__array__")):
            raise TypeError(f"step(): actions: expected an array ({self.num_envs}, {self.n_r}), "
                            f"got {type(actions).__name__}")
        a = np.asarray(actions)
        if a.shape != (self.num_envs, self.n_r):
            raise ValueError(f"step(): actions: expected shape ({self.num_envs}, {self.n_r}), "
                             f"got {a.shape}")
        checked = []
        for i, e in enumerate(self.envs):
            try:
                checked.append(e._checked_action(a[i]))
            except (TypeError, ValueError) as error:  # named by its stream
                raise type(error)(f"step(): actions[{i}]: {error}") from None
        for e, action in zip(self.envs, checked):
            e._begin_step(action)
        self._wait(self._natives)
        results = [list(e._finish_step()) for e in self.envs]
        ended = [i for i, r in enumerate(results) if r[3]]
        for i in ended:
            e = self.envs[i]
            e._begin_reset((e._seed + self.num_envs) & _MAX_SEED)
        self._wait([self._natives[i] for i in ended])
        for i in ended:
            obs, info = self.envs[i]._finish_reset()
            info["final_observation"], info["final_info"] = results[i][0], results[i][4]
            results[i][0], results[i][4] = obs, info
        return (self._stack([r[0] for r in results]),
                np.array([r[1] for r in results], dtype=np.float64),
                np.array([r[2] for r in results], dtype=bool),
                np.array([r[3] for r in results], dtype=bool), [r[4] for r in results])

    def _wait(self, natives):
        try:
            _intman._EnvStream.wait(natives)
        except BaseException:  # Ctrl-C or a run's error: every stream is reset
            for e in self.envs:
                e._native.close()
                e._state = "new" if e._state != "closed" else "closed"
            raise

    def close(self):
        for e in self.envs:
            e.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
