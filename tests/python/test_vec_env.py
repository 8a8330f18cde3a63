"""The batched env: shapes, dtypes, determinism by seed and thread count, auto-reset, frozen envs, the GIL,
reference counts and memory over 10^4 steps."""
import re
import sys
import threading
import time

import numpy as np
import pytest

import uavpursuit as up
from conftest import scenario_path


@pytest.mark.parametrize("name,n,m,d", [("3v1_fan", 3, 1, 36), ("5v2", 5, 2, 63)])
def test_shapes_and_dtypes(name, n, m, d):
    env = up.VecEnv(name, num_envs=5, seed=2)
    obs, info = env.reset()
    assert obs.shape == (5, n, d) and obs.dtype == np.float32
    assert env.single_observation_space.shape == (d,) and env.single_action_space.shape == (3,)
    assert env.observation_space.shape == (5, n, d) and env.action_space.shape == (5, n, 3)
    assert info["alive"].shape == (5, n) and info["alive"].dtype == np.bool_ and info["alive"].all()
    assert info["evader_alive"].shape == (5, m)
    assert (obs[..., 7] == 1).all()  # kOwnAlive
    obs, rew, term, trunc, info = env.step(np.zeros((5, n, 3), np.float32))
    assert rew.shape == (5, n) and rew.dtype == np.float32
    assert term.shape == (5,) and term.dtype == np.bool_ and trunc.dtype == np.bool_
    for k in ("captures", "collisions", "crashes", "decisions"):
        assert info[k].shape == (5,) and info[k].dtype == np.int32
    assert (info["decisions"] == 1).all() and np.allclose(info["time_s"], 0.25)
    assert info["seed"].dtype == np.uint64 and len(set(info["seed"].tolist())) == 5
    assert np.isfinite(obs).all() and np.isfinite(rew).all()


def test_bad_action_shape():
    env = up.VecEnv("3v1_fan", num_envs=2)
    env.reset()
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 3, 3\)"):
        env.step(np.zeros((2, 3), np.float32))
    with pytest.raises(ValueError, match="num_envs 0: must be a whole number >= 1"):
        up.VecEnv("3v1_fan", num_envs=0)
    # Counts and switches are checked, not coerced (2.7 envs were 2, autoreset="no" was True).
    for kwargs, rule in [({"num_envs": 2.7}, "num_envs 2.7: must be a whole number >= 1"),
                         ({"num_envs": True}, "num_envs True: must be a whole number >= 1"),
                         ({"num_envs": 2, "threads": 1.9}, "threads 1.9: must be a whole number >= 1"),
                         ({"num_envs": 2, "autoreset": "no"}, "autoreset 'no': must be True or False")]:
        with pytest.raises(ValueError, match=re.escape(rule)):
            up.VecEnv("3v1_fan", **kwargs)
    assert up.VecEnv("3v1_fan", num_envs=3, threads=64).threads == 3  # a thread per env at most
    # A thread each, or every env's arrays up front: refused in one line before memory runs out.
    with pytest.raises(up.InputError, match=r"threads 1000000000: must be in \[1, 1024\]"):
        up.VecEnv("3v1_fan", num_envs=2, threads=10**9)
    with pytest.raises(up.InputError, match="num_envs 1000000000: must be at most 1048576"):
        up.VecEnv("3v1_fan", num_envs=10**9)
    with pytest.raises(ValueError, match=r"seed -1: must be a whole number in \[0, 2\*\*64\)"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="seeds must be whole numbers"):
        env.reset(seeds=[1, -2])


def test_non_finite_actions_are_refused():
    # A NaN from a diverged network is a ValueError naming its entry, not an episode ended as numerical_failure;
    # the envs are not stepped.
    env = up.VecEnv("3v1_fan", num_envs=2)
    obs, _ = env.reset(seed=3)
    a = np.zeros((2, 3, 3), np.float32)
    a[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"step: actions\[1, 2, 0\] = nan: every action must be finite"):
        env.step(a)
    a[1, 2, 0] = np.inf
    with pytest.raises(ValueError, match=r"actions\[1, 2, 0\] = inf"):
        env.step(a)
    a[1, 2, 0] = 7.0  # outside the box: clipped, accepted
    obs2, *_ = env.step(a)
    fresh = up.VecEnv("3v1_fan", num_envs=2)
    fresh.reset(seed=3)
    a[1, 2, 0] = 1.0
    assert np.array_equal(fresh.step(a)[0], obs2)  # the refused steps left no trace
    # A finite float64 beyond float32's range is clipped to the box, not refused as inf.
    big = np.zeros((2, 3, 3), np.float64)
    big[0, 0, 1] = 1e39
    fresh.reset(seed=3)
    ref = up.VecEnv("3v1_fan", num_envs=2)
    ref.reset(seed=3)
    clipped = big.copy()
    clipped[0, 0, 1] = 1.0
    assert np.array_equal(fresh.step(big)[0], ref.step(clipped.astype(np.float32))[0])
    pz = up.ParallelEnv("3v1_fan")
    pz.reset(seed=1)
    with pytest.raises(ValueError, match=r"step: PUAV3's action \[0.0, nan, 0.0\] is not finite"):
        pz.step({agent: [0.0, np.nan if agent == pz.possible_agents[2] else 0.0, 0.0] for agent in pz.agents})


def test_step_before_reset():
    env = up.VecEnv("3v1_fan", num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 3, 3), np.float32))


def rollout(env, steps, action_seed, seed):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs.copy()]
    ended = []
    for _ in range(steps):
        a = rng.uniform(-1, 1, size=(env.num_envs, env.num_pursuers, 3)).astype(np.float32)
        obs, rew, term, trunc, info = env.step(a)
        out += [obs.copy(), rew.copy(), term.copy(), trunc.copy(), info["alive"].copy()]
        if info["episodes"] is not None:
            ended.append((info["episodes"]["env"].tolist(), info["episodes"]["outcome"],
                          info["episodes"]["team_reward"].tolist()))
    return out, ended


def test_determinism_by_seed_and_threads():
    a, ea = rollout(up.VecEnv("3v1_fan", num_envs=6, threads=1), 300, 5, seed=11)
    b, eb = rollout(up.VecEnv("3v1_fan", num_envs=6, threads=2), 300, 5, seed=11)
    assert all(np.array_equal(x, y) for x, y in zip(a, b)) and ea == eb
    c, _ = rollout(up.VecEnv("3v1_fan", num_envs=6, threads=1), 1, 5, seed=12)
    assert not np.array_equal(a[0], c[0])
    # reset(seed) restarts the streams: the same env object replays.
    env = up.VecEnv("3v1_fan", num_envs=6)
    d1, _ = rollout(env, 20, 5, seed=11)
    d2, _ = rollout(env, 20, 5, seed=11)
    assert all(np.array_equal(x, y) for x, y in zip(d1, d2))


def test_autoreset_final_obs_and_episode_info():
    env = up.VecEnv("3v1_fan", num_envs=4, seed=3, autoreset=True)
    pol = up.Policy("heuristic", env.scenario)
    env.reset()
    seen = 0
    for _ in range(500):
        obs, rew, term, trunc, info = env.step_policy(pol)
        ep = info["episodes"]
        done = term | trunc
        if ep is None:
            assert not done.any()
            continue
        assert sorted(ep["env"].tolist()) == np.flatnonzero(done).tolist()
        for i, b in enumerate(ep["env"]):
            seen += 1
            assert ep["outcome"][i] in ("success", "timeout", "pursuers_lost", "evaders_lost", "numerical_failure")
            assert ep["success"][i] == (ep["outcome"][i] == "success")
            assert ep["decisions"][i] == info["decisions"][b] and ep["captures"][i] == info["captures"][b]
            # The final observation is the ended episode's (time near the end), obs the new episode's (t = 0).
            assert info["final_obs"][b, 0, 8] == pytest.approx(ep["duration_s"][i] / env.scenario.time_limit_s,
                                                               rel=1e-5)
            assert (obs[b, :, 8] == 0).all() and (obs[b, :, 7] == 1).all()
        assert not info["done"].any()
    assert seen >= 4


def test_no_autoreset_freezes_ended_envs():
    env = up.VecEnv("3v1_fan", num_envs=3, seed=4, autoreset=False)
    pol = up.Policy("heuristic", env.scenario)
    env.reset()
    frozen_obs = None
    for _ in range(480):
        obs, rew, term, trunc, info = env.step_policy(pol)
        if info["done"].any() and frozen_obs is None:
            b = int(np.flatnonzero(info["done"])[0])
            frozen_obs = obs[b].copy()
            frozen_dec = int(info["decisions"][b])
        elif frozen_obs is not None:
            assert np.array_equal(obs[b], frozen_obs) and (rew[b] == 0).all()
            assert info["decisions"][b] == frozen_dec and info["done"][b]
            assert (env.last_actions[b] == 0).all()
        if info["done"].all():
            break
    assert frozen_obs is not None and info["done"].all()
    obs, info = env.reset()
    assert not info["done"].any() and (obs[..., 8] == 0).all()


def test_gil_released_while_stepping():
    env = up.VecEnv("3v1_fan", num_envs=1024, seed=1)
    pol = up.Policy("heuristic", env.scenario)
    env.reset()
    stamps, stop = [], threading.Event()

    def spin():
        while not stop.is_set():
            stamps.append(time.perf_counter())

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-4)
    t = threading.Thread(target=spin)
    t.start()
    try:
        # A step released the GIL if the spinning thread kept stamping all through it: no gap between stamps
        # (or the call's ends) longer than half the call. A GIL-holding step leaves one gap as long as its C++
        # part, whatever the load; a free step may still show one when the OS deschedules the spinning thread
        # (a loaded machine), so up to 50 steps are tried.
        released = False
        for _ in range(50):
            t0 = time.perf_counter()
            env.step_policy(pol)
            t1 = time.perf_counter()
            n = len(stamps)
            inside = [s for s in stamps[max(0, n - 200000):n] if t0 < s < t1]
            points = [t0] + inside + [t1]
            widest = max(b - a for a, b in zip(points, points[1:]))
            if len(inside) >= 20 and widest < 0.5 * (t1 - t0):
                released = True
                break
    finally:
        stop.set()
        t.join()
        sys.setswitchinterval(old)
    assert released, "the spinning thread was blocked through every step: step_policy holds the GIL"


def test_reference_counts_and_memory_over_10k_steps():
    env = up.VecEnv("3v1_fan", num_envs=8, seed=5)
    obs0, _ = env.reset()
    a = np.zeros((8, 3, 3), np.float32)
    out = env.step(a)
    base = [sys.getrefcount(x) for x in out[:4]]

    def rss_kib():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * 4

    for _ in range(1000):
        env.step(a)
    r0 = rss_kib()
    for _ in range(10000):
        o = env.step(a)
    r1 = rss_kib()
    assert o[0] is obs0  # the preallocated buffer, reused
    assert [sys.getrefcount(x) for x in o[:4]] == [c + 1 for c in base]  # `o` holds one more reference each
    assert r1 - r0 < 2048, f"RSS grew {r1 - r0} KiB over 10^4 steps"


def test_explicit_seeds_match_single_envs():
    """Batched stepping (shared SIMD substeps) is bitwise the single env's: VecEnv on eval's seeds vs Env."""
    sc = up.load_scenario(scenario_path("3v1_fan"))
    seeds = up.eval_seeds(9, 4)
    env = up.VecEnv(sc, num_envs=4, autoreset=False)
    obs, _ = env.reset(seeds=seeds)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, size=(60, 4, 3, 3)).astype(np.float32)
    batched = []
    for k in range(60):
        obs, rew, *_ = env.step(acts[k])
        batched.append((obs.copy(), rew.copy()))
    for b in range(4):
        single = up._core.Env(sc, None, False)
        single.reset(int(seeds[b]))
        for k in range(60):
            if single.done:
                break
            rew, _, _ = single.step(acts[k, b])
            assert np.array_equal(single.observe(), batched[k][0][b]) and np.array_equal(rew, batched[k][1][b])
