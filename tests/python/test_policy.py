"""The project's policies from Python: every registered rule and the shipped policy files, evaluated in C++."""
import numpy as np
import pytest

import uavpursuit as up
from conftest import policy_file


def test_every_rule_acts_on_a_batch():
    rules = up.rules()
    assert {"heuristic", "intercept", "pn", "encircle"} <= set(rules)
    assert all(m["kind"] in ("rule", "learned") for m in up.methods())
    for scen in ("3v1_fan", "5v2"):
        env = up.VecEnv(scen, num_envs=70, seed=2, threads=2)  # > one 64-env unit
        env.reset()
        for r in rules:
            pol = up.Policy(r, env.scenario)
            a = pol.act(env)
            assert a.shape == (70, env.num_pursuers, 3) and a.dtype == np.float32
            assert np.isfinite(a).all() and (np.abs(a) <= 1).all()
            # step_policy = act then step, and the actions it used are left in last_actions.
            twin = up.VecEnv(scen, num_envs=70, seed=2)
            twin.reset()
            o1 = twin.step(a)[0].copy()
            o2 = env.step_policy(pol)[0]
            assert np.array_equal(o1, o2) and np.array_equal(env.last_actions, a)
            env.reset(seed=2)


def test_unknown_policy_and_layout_mismatch():
    with pytest.raises(up.InputError, match=r"policy no_such_rule: neither a registered rule \(heuristic, "):
        up.Policy("no_such_rule", "3v1_fan")
    pol = up.Policy("heuristic", "3v1_fan")
    env = up.VecEnv("5v2", num_envs=2)
    env.reset()
    with pytest.raises(up.InputError, match="made for 3v1, used on a VecEnv of 5v2"):
        env.step_policy(pol)


@pytest.mark.parametrize("scen,algo", [("3v1_fan", "brnn"), ("3v1_fan", "maddpg"), ("5v2", "brnn")])
def test_policy_files(scen, algo):
    pol = up.Policy(policy_file(scen, algo), scen)
    env = up.VecEnv(scen, num_envs=8, seed=4, threads=2)
    env.reset()
    a = pol.act(env)
    assert a.shape == (8, env.num_pursuers, 3) and np.isfinite(a).all() and (np.abs(a) <= 1).all()
    assert pol.act(env).tobytes() == a.tobytes()  # deterministic
    successes = 0
    for _ in range(480):
        *_, info = env.step_policy(pol)
        if info["episodes"] is not None:
            successes += int(info["episodes"]["success"].sum())
    assert successes > 0
    pz = up.ParallelEnv(scen)
    pz.reset(seed=1)
    act = pol.act(pz)
    assert set(act) == set(pz.agents) and act["PUAV1"].shape == (3,)


def test_policy_file_beside_python_torch():
    """Debian's python3-torch and the module share one libtorch: both work in one process."""
    torch = pytest.importorskip("torch")
    pol = up.Policy(policy_file("3v1_fan", "brnn"), "3v1_fan")
    env = up.VecEnv("3v1_fan", num_envs=4, seed=1)
    env.reset()
    a = pol.act(env)
    assert torch.from_numpy(a).abs().max().item() <= 1.0
    assert torch.nn.Linear(3, 2)(torch.from_numpy(a[0])).shape == (3, 2)


def test_policy_file_found_from_another_directory_and_evaluated_as_loaded(tmp_path, monkeypatch):
    """A relative policy path is found as `eval --policy` finds it (the checkout), and evaluate() flies the
    Policy object as it was loaded, not whatever the path names later."""
    policy_file("3v1_fan", "brnn")  # skips without LibTorch
    monkeypatch.chdir(tmp_path)
    pol = up.Policy("models/3v1_fan/brnn/policy.pt", "3v1_fan")
    assert pol.name == "brnn" and pol.spec == "models/3v1_fan/brnn/policy.pt"
    s, _ = up.evaluate("3v1_fan", pol, episodes=3, seed=4)
    (tmp_path / "models/3v1_fan/brnn").mkdir(parents=True)
    (tmp_path / "models/3v1_fan/brnn/policy.pt").write_bytes(b"not a policy file")  # the path now names this
    s2, _ = up.evaluate("3v1_fan", pol, episodes=3, seed=4)
    assert s2["successes"] == s["successes"] and s2["mean_capture_time_s"] == s["mean_capture_time_s"]


def test_a_policy_or_env_serves_one_thread_at_a_time():
    """Two Python threads stepping one VecEnv (its calls release the GIL) get a RuntimeError, not a race."""
    import threading
    import time
    env = up.VecEnv("5v2", num_envs=64, threads=1)
    env.reset()
    pol = up.Policy("heuristic", env.scenario)
    errors, stop = [], time.monotonic() + 20

    def worker():
        while time.monotonic() < stop and not errors:
            try:
                env.step_policy(pol)
            except RuntimeError as e:
                errors.append(str(e))

    threads = [threading.Thread(target=worker) for _ in range(2)]
    [t.start() for t in threads]
    [t.join() for t in threads]
    assert errors and "used from two threads at once" in errors[0]
    env.step_policy(pol)  # still usable from one thread
