"""The PettingZoo-style ParallelEnv: API conformance in the spirit of pettingzoo.test.parallel_api_test (run
too when pettingzoo is importable), agents leaving, determinism by seed, reset after done, render."""
import numpy as np
import pytest

import uavpursuit as up


def play(env, seed, action_seed=0, max_steps=1000):
    """Random actions until no agent is left; checks the per-step API contract; returns the step records."""
    obs, infos = env.reset(seed=seed)
    assert env.agents == env.possible_agents
    assert set(obs) == set(infos) == set(env.agents)
    rng = np.random.default_rng(action_seed)
    records = [{a: o.copy() for a, o in obs.items()}]
    for _ in range(max_steps):
        if not env.agents:
            break
        before = list(env.agents)
        actions = {a: rng.uniform(-1, 1, 3).astype(np.float32) for a in before}
        obs, rew, term, trunc, infos = env.step(actions)
        for d in (obs, rew, term, trunc, infos):
            assert set(d) == set(before)
        for a in before:
            space = env.observation_space(a)
            assert obs[a].dtype == np.float32 and obs[a].shape == space.shape and space.contains(obs[a])
            assert isinstance(rew[a], float) and isinstance(term[a], bool) and isinstance(trunc[a], bool)
            assert infos[a]["status"] in up.STATUS_NAMES
            assert (infos[a]["status"] != "active") <= term[a]  # a lost pursuer terminates
        assert env.agents == [a for a in before if not (term[a] or trunc[a])]
        records.append((obs, rew, term, trunc))
    assert not env.agents
    return records


def test_agents_and_spaces():
    env = up.ParallelEnv("3v1_fan")
    assert env.possible_agents == ["PUAV1", "PUAV2", "PUAV3"] and env.agents == []
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.observation_space(a).shape == (36,) and env.observation_space(a).dtype == np.float32
        sp = env.action_space(a)
        assert sp.shape == (3,) and (sp.low == -1).all() and (sp.high == 1).all()
        x = sp.sample()
        assert sp.contains(x) and not sp.contains(np.full(3, 2, np.float32))
    with pytest.raises(KeyError):
        env.observation_space("EUAV1")
    assert env.max_num_agents == 3
    env5 = up.ParallelEnv("5v2")
    assert env5.possible_agents[-1] == "PUAV5" and env5.observation_space("PUAV5").shape == (63,)


def test_episode_api_determinism_and_reset_after_done():
    env = up.ParallelEnv("3v1_fan")
    a = play(env, seed=3)
    b = play(env, seed=3)  # reset after done, same seed: the same episode
    assert len(a) == len(b)
    for ra, rb in zip(a[1:], b[1:]):
        for da, db in zip(ra, rb):
            assert da.keys() == db.keys()
            for k in da:
                assert np.array_equal(da[k], db[k])
    c = play(env, seed=4)
    assert not all(np.array_equal(a[0][k], c[0][k]) for k in a[0])
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_reset_without_seed_continues_the_eval_stream():
    env = up.ParallelEnv("3v1_fan")
    env.reset(seed=6)
    env.reset()
    second = env.state().copy()
    env.reset(options={"episode_seed": up.derive_seed(6, 1)})
    assert np.array_equal(env.state(), second)
    with pytest.warns(UserWarning, match=r"options \['bogus'\] ignored"):
        obs, _ = env.reset(seed=0, options={"bogus": 1})  # parallel_api_test's call
    assert env.unwrapped is env and set(obs) == set(env.possible_agents)


def test_agents_leave_when_lost():
    # A collision radius of 600 m: converging pursuers collide and leave while the others fly on.
    env = up.ParallelEnv("3v1_fan", overrides={"rules": {"collision_radius_m": 600}})
    pol = up.Policy("heuristic", env.scenario)
    left_early = False
    for seed in range(1, 6):
        env.reset(seed=seed)
        while env.agents:
            before = list(env.agents)
            obs, rew, term, trunc, infos = env.step(pol.act(env))
            gone = [a for a in before if a not in env.agents]
            if gone and env.agents:
                left_early = True
                assert all(infos[a]["status"] == "collided" and term[a] for a in gone)
                assert all(obs[a][7] == 0 for a in gone)  # a lost pursuer observes zeros but the time
        assert "episode" in infos[before[0]]
    assert left_early


def test_render_returns_the_trajectory():
    env = up.ParallelEnv("3v1_fan")
    env.reset(seed=2)
    steps = 0
    while env.agents and steps < 40:
        env.step({a: np.zeros(3, np.float32) for a in env.agents})
        steps += 1
    tr = env.render()
    n = len(tr["t_s"])
    assert n == 4 * (steps + 1) and all(len(v) == n for v in tr.values())
    assert sorted(set(tr["uav"].tolist())) == [0, 1, 2, 3]
    assert np.all(np.diff(tr["t_s"][tr["uav"] == 0]) > 0)
    assert up.ParallelEnv("3v1_fan", render_mode=None).render() is None


def test_pettingzoo_parallel_api_test():
    pz_test = pytest.importorskip("pettingzoo.test", reason="pettingzoo is not installed (not in Debian)")
    pz_test.parallel_api_test(up.ParallelEnv("3v1_fan"), num_cycles=200)


def test_a_team_size_range_leaves_the_undrawn_pursuers_out():
    """scenarios/teams/ draws the team per episode: the pursuers not drawn are absent, not agents."""
    env = up.ParallelEnv("teams/2to6v1_fan", record=False)
    assert "absent" in up.STATUS_NAMES
    sizes = set()
    for seed in range(1, 6):
        obs, infos = env.reset(seed=seed)
        sizes.add(len(env.agents))
        assert set(obs) == set(infos) == set(env.agents)
        assert env.agents == env.possible_agents[:len(env.agents)]
        absent = [up.STATUS_NAMES[int(s)] for s in env.state()[len(env.agents):env.max_num_agents, 6]]
        assert absent == ["absent"] * (env.max_num_agents - len(env.agents))
        obs, rew, term, trunc, infos = env.step({a: np.zeros(3, np.float32) for a in env.agents})
        assert set(rew) <= set(obs) and all(infos[a]["status"] in up.STATUS_NAMES for a in infos)
    assert len(sizes) > 1


def test_calls_before_reset_and_bad_actions_raise():
    env = up.ParallelEnv("3v1_fan")
    for call in (env.state, lambda: env.write_trajectory("x.csv"), env.render, env.received_messages):
        with pytest.raises(RuntimeError, match="call reset\\(\\) first"):
            call()
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"PUAV1's action has shape \(\): must be \(3,\)"):
        env.step({"PUAV1": 0.5})  # was broadcast to all three components
    with pytest.raises(ValueError, match=r"PUAV2's action has shape \(1,\)"):
        env.step({"PUAV2": [0.7]})
    with pytest.raises(TypeError, match="actions must be a dict"):
        env.step([[0, 0, 0]] * 3)
