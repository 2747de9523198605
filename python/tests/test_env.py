"""intman.CrossingOrderEnv and its vectorized form (docs/design.md §16): the
API's shapes and bounds, determinism, the reference policy that reproduces
`intman run`, the return that is J, the workers' ends and bad input."""

import math
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import intman
from conftest import intman_cli

# Short sim-2 streams: a window [10 s, 60 s) of arrivals, so that J leaves
# out the robots that arrived before 10 s and those admitted after 60 s.
ENV = dict(rate=0.1, duration_s=60.0, warmup_s=10.0)


def episode(env, seed, policy):
    """One episode acted on by policy(obs, info): its observations, rewards
    and infos (the last one's info holds the summary)."""
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        assert not terminated
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if truncated:
            return observations, rewards, infos


def reference(obs, info):
    return info["reference_action"]


def test_spaces_shapes_and_bounds():
    env = intman.CrossingOrderEnv("sim-2", reward="paper-14", **ENV)
    assert env.n_r == 76 and env.feature_layout == "remark6-v1"
    assert env.feature_names[0] == "distance_covered_m" and len(env.feature_names) == 10
    assert env.feature_divisors.shape == (10,) and env.feature_divisors.dtype == np.float64
    features, mask = env.observation_space["features"], env.observation_space["mask"]
    assert features.shape == (76, 10) and features.dtype == np.float32
    assert mask.shape == (76,) and mask.dtype == np.int8
    assert (env.action_space.shape, env.action_space.dtype) == ((76,), np.float32)
    rng = np.random.default_rng(1)
    assert env.action_space.sample(rng) in env.action_space
    assert env.observation_space.sample(rng) in env.observation_space
    assert np.zeros(75) not in env.action_space
    observations, rewards, infos = episode(env, 3, lambda o, i: env.action_space.sample(rng))
    assert len(rewards) > 5
    for obs, info in zip(observations[:-1], infos[:-1]):
        n = info["n_real"]
        assert obs in env.observation_space
        assert obs["features"].dtype == np.float32 and obs["mask"].dtype == np.int8
        assert n >= 1 and obs["mask"].sum() == n and obs["mask"][:n].all()
        # Pseudo robots as JointState pads them: -1, then zeros.
        assert (obs["features"][n:, 0] == -1).all() and (obs["features"][n:, 1:] == 0).all()
        assert info["robot_ids"].dtype == np.int64 and len(info["robot_ids"]) == n
        assert info["t"] == pytest.approx(6.0 * info["k"])
    assert all(isinstance(r, float) for r in rewards)
    # (14)'s terms: r_i progress / n for V_c, -r_max distance^2 / n for the others.
    for reward, info in zip(rewards, infos[1:]):
        assert math.fsum(info["reward_terms"]) == pytest.approx(reward, rel=1e-12, abs=1e-12)
        assert info["coordinated"].dtype == bool
    last = infos[-1]
    assert observations[-1]["mask"].sum() == 0 and last["n_real"] == 0
    assert last["summary"]["scenario"] == "sim-2" and last["summary"]["duration_s"] == 60.0
    assert last["episode_return"] == pytest.approx(sum(rewards), rel=1e-12)
    # Each reward as the collector computes it at the stream's end.
    assert list(last["rewards_at_end"]) == rewards


def test_the_same_seed_and_actions_give_the_same_episode():
    def run(seed):
        env = intman.CrossingOrderEnv("sim-2", **ENV)
        rng = np.random.default_rng(5)
        return episode(env, seed, lambda o, i: rng.uniform(-1, 1, env.n_r))

    a, b, c = run(4), run(4), run(5)
    assert a[1] == b[1] and len(a[0]) == len(b[0])
    for x, y in zip(a[0], b[0]):
        assert np.array_equal(x["features"], y["features"]) and np.array_equal(x["mask"], y["mask"])
    assert a[1] != c[1]


@pytest.mark.parametrize("policy", ["random", "ttr"])
def test_taking_the_reference_action_is_intman_run(tmp_path, intman_exe, policy):
    env = intman.CrossingOrderEnv("sim-2", reference_policy=policy, **ENV)
    observations, rewards, infos = episode(env, 7, reference)
    last = infos[-1]
    out = tmp_path / "run"
    intman_cli("run", "--quiet", "--backend", "kinematic", "--scenario", "sim-2", "--policy",
               policy, "--rate", "0.1", "--seed", "7", "--duration", "60", "--warmup", "10",
               "--out", str(out))
    # robots.csv and phases.csv as `intman run` wrote them (but phases' timings).
    robots = intman.read_csv(out / "robots.csv")
    phases = intman.read_csv(out / "phases.csv")
    for name in robots.dtype.names:
        assert np.array_equal(robots[name], last["robots"][name], equal_nan=True), name
    for name in set(phases.dtype.names) - {"precedence_s", "solve_s"}:
        assert np.array_equal(phases[name], last["phases"][name], equal_nan=True), name
    # One step per phase with V_p non-empty.
    assert len(rewards) == int((phases["n_provisional"] > 0).sum())
    # The progress reward's terms: r_i (x_i(t_A + T_h) - x_i(t_A)) of each
    # robot of V_c, every robot of the stream once.
    term = {}
    for info, next_info in zip(infos[:-1], infos[1:]):
        for rid, coordinated, value in zip(info["robot_ids"], next_info["coordinated"],
                                           next_info["reward_terms"]):
            if coordinated:
                assert rid not in term
                term[int(rid)] = value
            else:
                assert value == 0.0
    assert sorted(term) == sorted(robots["robot"].tolist())
    assert last["episode_return"] == pytest.approx(math.fsum(term.values()), rel=1e-12)
    # J counts the robots that arrived in [warmup, duration); the return, all.
    arrival = dict(zip(robots["robot"].tolist(), robots["t_arrival"].tolist()))
    window = [t for rid, t in term.items() if 10.0 <= arrival[rid] < 60.0]
    outside = [t for rid, t in term.items() if not 10.0 <= arrival[rid] < 60.0]
    summary = intman.run("sim-2", policy=policy, world="kinematic", seed=7, rate=0.1,
                         duration=60.0, warmup=10.0).summary
    assert len(window) == summary["counted_robots"] and outside
    assert math.fsum(window) == pytest.approx(summary["objective"], rel=1e-9)
    assert last["summary"]["objective"] == summary["objective"]
    assert last["episode_return"] == pytest.approx(summary["objective"] + math.fsum(outside),
                                                   rel=1e-9)


def test_the_vector_env_steps_each_stream_as_a_single_env():
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1, 1, (40, 3, 76))
    vec = intman.VectorCrossingOrderEnv(3, "sim-2", reward="paper-14", **ENV)
    assert vec.observation_space["features"].shape == (3, 76, 10)
    assert vec.action_space.shape == (3, 76)
    obs, infos = vec.reset(seed=20)
    assert obs["features"].shape == (3, 76, 10) and obs["mask"].shape == (3, 76)
    assert [i["seed"] for i in infos] == [20, 21, 22]
    # Per stream: (seed, reward, the next observation's features, ended).
    steps = [[] for _ in range(3)]
    for a in actions:
        seeds = [i["seed"] for i in infos]
        obs, rewards, terminated, truncated, infos = vec.step(a)
        assert rewards.shape == (3,) and truncated.shape == (3,) and not terminated.any()
        for i in range(3):
            info = infos[i]["final_info"] if truncated[i] else infos[i]
            seen = infos[i]["final_observation"] if truncated[i] else obs
            features = seen["features"] if truncated[i] else seen["features"][i]
            steps[i].append((seeds[i], rewards[i], features, bool(truncated[i])))
            if truncated[i]:
                assert info["seed"] == seeds[i] and "summary" in info
                assert infos[i]["seed"] == seeds[i] + 3  # the next stream, started
    assert sum(s[3] for stream in steps for s in stream) >= 3
    # Each stream as a single env acting the same.
    env = intman.CrossingOrderEnv("sim-2", reward="paper-14", **ENV)
    for i in range(3):
        running = False
        for k, (seed, reward, features, ended) in enumerate(steps[i]):
            if not running:
                env.reset(seed=seed)
                running = True
            obs, r, _, truncated, _ = env.step(actions[k][i])
            assert (r, truncated) == (reward, ended)
            assert np.array_equal(obs["features"], features)
            running = not truncated


def test_a_bad_action_of_one_stream_steps_none():
    vec = intman.VectorCrossingOrderEnv(2, "sim-2", **ENV)
    obs, infos = vec.reset(seed=1)
    actions = np.zeros((2, 76))
    actions[1, 0] = math.nan
    with pytest.raises(ValueError, match=r"^step\(\): actions\[1\]: action\[0\]: nan"):
        vec.step(actions)
    obs2, rewards, _, _, infos2 = vec.step(np.zeros((2, 76)))  # the phases observed above
    single = intman.CrossingOrderEnv("sim-2", **ENV)
    for i in range(2):
        single.reset(seed=1 + i)
        o, r, _, _, _ = single.step(np.zeros(76))
        assert r == rewards[i] and np.array_equal(o["features"], obs2["features"][i])


def tasks():
    """This process's threads (the workers are C++ threads)."""
    return len(os.listdir("/proc/self/task"))


def test_close_reset_and_destruction_mid_episode_end_the_worker():
    env = intman.CrossingOrderEnv("sim-2", **ENV)
    env.reset(seed=1)
    env.close()  # any thread a library starts once is started
    before = tasks()
    env = intman.CrossingOrderEnv("sim-2", **ENV)
    env.reset(seed=1)
    env.step(np.zeros(76))
    assert tasks() == before + 1
    env.reset(seed=2)  # the first stream's worker ends
    assert tasks() == before + 1
    env.close()
    assert tasks() == before
    with pytest.raises(ValueError, match="closed"):
        env.step(np.zeros(76))
    for _ in range(3):
        e = intman.CrossingOrderEnv("sim-2", **ENV)
        e.reset(seed=3)
        del e
    assert tasks() == before
    vec = intman.VectorCrossingOrderEnv(2, "sim-2", **ENV)
    vec.reset(seed=1)
    del vec
    assert tasks() == before


def test_ctrl_c_interrupts_a_step():
    # Steps of a long stream until SIGINT: KeyboardInterrupt, raised from the
    # wait for the worker (most of a step's time: 0.02 to 0.08 s with these
    # long plans), which then ends. A signal that lands between two steps is
    # raised by Python (the episode goes on), so it is tried until one lands
    # in a wait: up to 20 times (each lands there with a chance of about 0.9).
    sc = intman.Scenario.load("sim-2")
    sc.update(plan_step_s=0.1, horizon_s=600.0)
    env = intman.CrossingOrderEnv(sc, rate=0.5, duration_s=3000.0)
    in_wait = 0
    for _ in range(20):
        env.reset(seed=1)
        pid = os.getpid()
        timer = threading.Timer(0.2, lambda: os.kill(pid, signal.SIGINT))
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            for _ in range(100000):
                env.step(np.zeros(76))
        timer.join()
        in_wait += not env._native.started
        if in_wait:
            break
    assert in_wait
    with pytest.raises(ValueError, match="before reset"):
        env.step(np.zeros(76))
    obs, info = env.reset(seed=1)
    assert info["n_real"] >= 1


def test_a_signal_handler_that_closes_the_env_ends_its_step():
    # The handler runs inside step()'s wait (or, landing between two steps,
    # in Python): the step ends, saying the env was closed during it, instead
    # of waiting on an episode that is gone. Tried until one lands in a wait.
    sc = intman.Scenario.load("sim-2")
    sc.update(plan_step_s=0.1, horizon_s=600.0)
    env = intman.CrossingOrderEnv(sc, rate=0.5, duration_s=3000.0)
    previous = signal.signal(signal.SIGUSR1, lambda *_: env.close())
    during = 0
    try:
        for _ in range(20):
            env.reset(seed=1)
            pid = os.getpid()
            timer = threading.Timer(0.2, lambda: os.kill(pid, signal.SIGUSR1))
            timer.start()
            with pytest.raises(ValueError, match="close") as e:
                for _ in range(100000):
                    env.step(np.zeros(76))
            timer.join()
            during += "during the step" in str(e.value)
            if during:
                break
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert during


def bad_step(action):
    def f():
        env = intman.CrossingOrderEnv("sim-2", **ENV)
        env.reset(seed=1)
        env.step(action)
    return f


def step_after_the_end():
    env = intman.CrossingOrderEnv("sim-2", rate=0.1, duration_s=12.0, warmup_s=0.0)
    episode(env, 1, lambda o, i: np.zeros(76))
    env.step(np.zeros(76))


BAD = [
    ("unknown scenario", lambda: intman.CrossingOrderEnv("nope"), FileNotFoundError),
    ("scenario of a wrong type", lambda: intman.CrossingOrderEnv(7), TypeError),
    ("negative rate", lambda: intman.CrossingOrderEnv("sim-2", rate=-0.1), ValueError),
    ("NaN rate", lambda: intman.CrossingOrderEnv("sim-2", rate=math.nan), ValueError),
    ("rate as text", lambda: intman.CrossingOrderEnv("sim-2", rate="0.1"), TypeError),
    ("duration beyond bounds", lambda: intman.CrossingOrderEnv("sim-2", duration_s=1e9),
     ValueError),
    ("warmup after the end", lambda: intman.CrossingOrderEnv("sim-2", **{**ENV, "warmup_s": 90}),
     ValueError),
    ("unknown reward", lambda: intman.CrossingOrderEnv("sim-2", reward="j"), ValueError),
    ("unknown reference", lambda: intman.CrossingOrderEnv("sim-2", reference_policy="nope"),
     ValueError),
    ("reference without a provisional phase",
     lambda: intman.CrossingOrderEnv("sim-2", reference_policy="fcfs"), ValueError),
    ("reference that optimizes",
     lambda: intman.CrossingOrderEnv("sim-2", reference_policy="ocp"), ValueError),
    ("reference file missing",
     lambda: intman.CrossingOrderEnv("sim-2", reference_policy="cml:file=/nonexistent.json"),
     ValueError),
    ("step before reset", lambda: intman.CrossingOrderEnv("sim-2", **ENV).step(np.zeros(76)),
     ValueError),
    ("step after the end", step_after_the_end, ValueError),
    ("action of the wrong shape", bad_step(np.zeros(75)), ValueError),
    ("action of two dimensions", bad_step(np.zeros((1, 76))), ValueError),
    ("action with NaN", bad_step(np.full(76, math.nan)), ValueError),
    ("action of text", bad_step("fast"), TypeError),
    ("action of strings", bad_step(["a"] * 76), TypeError),
    ("action a scalar", bad_step(np.float64(3)), ValueError),
    ("negative seed", lambda: intman.CrossingOrderEnv("sim-2", **ENV).reset(seed=-1), ValueError),
    ("seed as text", lambda: intman.CrossingOrderEnv("sim-2", **ENV).reset(seed="1"), TypeError),
    ("vector actions of the wrong shape",
     lambda: intman.VectorCrossingOrderEnv(2, "sim-2", **ENV).step(np.zeros(76)), ValueError),
    ("no vector streams", lambda: intman.VectorCrossingOrderEnv(0, "sim-2"), ValueError),
]


@pytest.mark.parametrize("call,error", [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_bad_input_raises_one_line(call, error):
    with pytest.raises(error) as e:
        call()
    message = str(e.value)
    assert message and "\n" not in message


def test_an_action_of_another_shape_is_named_by_its_own():
    with pytest.raises(ValueError, match=r"expected shape \(76,\) \(N_r indices\), got \(\)$"):
        bad_step(np.float64(3))()
    with pytest.raises(ValueError, match=r"got \(1, 76\)$"):
        bad_step(np.zeros((1, 76)))()


def test_an_infinite_index_of_a_pseudo_robot_is_taken():
    # A masked policy may give -inf to the padding: only the real robots' count.
    env = intman.CrossingOrderEnv("sim-2", **ENV)
    obs, info = env.reset(seed=1)
    a = np.full(76, -np.inf)
    a[:info["n_real"]] = 0.5
    env.step(a)


def test_spaces_box_and_dict():
    rng = np.random.default_rng(3)
    box = intman.spaces.Box([-1, 0], [1, np.inf], (2,), np.float32)
    for _ in range(20):
        x = box.sample(rng)
        assert x.dtype == np.float32 and x in box and x[1] >= 0
    assert np.array([0.0, -0.5], dtype=np.float32) not in box
    assert np.zeros(3, dtype=np.float32) not in box
    ints = intman.spaces.Box(0, 1, (5,), np.int8)
    assert set(np.concatenate([ints.sample(rng) for _ in range(10)]).tolist()) == {0, 1}
    d = intman.spaces.Dict({"a": box, "b": ints})
    assert d.sample(rng) in d and {"a": box.sample(rng)} not in d
    with pytest.raises(ValueError):
        intman.spaces.Box(1, 0, (1,))


# A reference policy in Python (its worker takes the GIL at each phase), and
# an error raised in the agent's thread while it waits for that worker: the
# env ends the episode, the error is raised, reset() and close() end the
# workers. Run apart with a timeout, so that a deadlock fails the test.
SLOW_REFERENCE = '''
import os
import signal
import time
import numpy as np

calls = 0

def slow(s):
    # At its 5th call it raises SIGALRM in the agent's thread (waiting for
    # it), and goes on in Python a while: the handler's error comes then.
    global calls
    calls += 1
    if calls == 5:
        os.kill(os.getpid(), signal.SIGALRM)
    t = time.perf_counter()
    while time.perf_counter() - t < (0.3 if calls == 5 else 0.001):
        pass
    return -np.asarray(s.pending["t_arrival"])
'''

ERROR_WHILE_WAITING = '''
import signal
import intman
import slowref

class Boom(Exception):
    pass

def boom(*args):
    raise Boom()

signal.signal(signal.SIGALRM, boom)
for n in (1, 2):
    slowref.calls = 0
    kw = dict(rate=0.3, duration_s=200.0, warmup_s=10.0, reference_policy="python:slowref.slow")
    env = intman.CrossingOrderEnv("sim-2", **kw) if n == 1 else \\
        intman.VectorCrossingOrderEnv(2, "sim-2", **kw)
    obs, info = env.reset(seed=7)
    try:
        while True:
            act = info["reference_action"] if n == 1 else [i["reference_action"] for i in info]
            obs, r, te, tr, info = env.step(act)
    except Boom:
        print("raised", n, flush=True)
    env.reset(seed=8)
    env.close()
    env2 = intman.CrossingOrderEnv("sim-2", **kw)
    env2.reset(seed=9)
    del env2  # destroyed mid-episode
print("done", flush=True)
'''


def test_an_error_while_a_python_reference_policy_runs_ends_the_episode(tmp_path):
    (tmp_path / "slowref.py").write_text(SLOW_REFERENCE)
    (tmp_path / "script.py").write_text(ERROR_WHILE_WAITING)
    p = subprocess.Popen([sys.executable, str(tmp_path / "script.py")], cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        pytest.fail(f"the env hung (a join holding the GIL): {out} {err}")
    assert p.returncode == 0, err
    assert out.split("\n") == ["raised 1", "raised 2", "done", ""]
