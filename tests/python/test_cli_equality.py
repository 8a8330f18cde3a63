"""A Python-driven run equals the CLI's: the same seeds and policy give `uavpursuit eval`'s outcomes, and a
recorded episode is the same trajectory CSV bytes as `eval --record`."""
import json

import numpy as np
import pytest

import uavpursuit as up
from conftest import policy_file, run_cli, scenario_path


def vec_eval(scenario, policy_spec, episodes, seed, threads=1):
    """eval's episodes 0..episodes-1 in one VecEnv without auto-reset: per-episode stats in episode order."""
    sc = up.load_scenario(scenario)
    env = up.VecEnv(sc, num_envs=episodes, autoreset=False, threads=threads)
    pol = up.Policy(policy_spec, sc)
    env.reset(seeds=up.eval_seeds(seed, episodes))
    stats = [None] * episodes
    while any(s is None for s in stats):
        *_, info = env.step_policy(pol)
        ep = info["episodes"]
        if ep is not None:
            for i, b in enumerate(ep["env"]):
                stats[b] = {k: (ep[k][i] if k != "outcome" else ep[k][i]) for k in ep if k != "env"}
    return stats


def summary(stats):
    """eval::Summarize's figures, summed in episode order as it does."""
    times = [s["capture_time_s"] for s in stats if s["success"]]
    n = len(stats)
    return {
        "successes": sum(bool(s["success"]) for s in stats),
        "timeouts": sum(s["outcome"] == "timeout" for s in stats),
        "pursuers_lost": sum(s["outcome"] == "pursuers_lost" for s in stats),
        "mean_capture_time_s": sum(times) / len(times) if times else None,
        "collisions_per_episode": sum(int(s["collisions"]) for s in stats) / n,
        "ground_impacts_per_episode": sum(int(s["crashes"]) for s in stats) / n,
        "mean_team_reward": sum(float(s["team_reward"]) for s in stats) / n,
    }


def cli_eval(uavp_bin, tmp_path, scenario, policy, episodes, seed):
    out = tmp_path / "eval.json"
    run_cli(uavp_bin, "eval", "--scenario", scenario, "--policy", policy, "--episodes", str(episodes), "--seed",
            str(seed), "--threads", "1", "--out", str(out))
    return json.loads(out.read_text())


def check_same(py, cli):
    for k, v in py.items():
        if isinstance(v, float):
            assert cli[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
        else:
            assert cli[k] == v, k


@pytest.mark.parametrize("rule", ["heuristic", "encircle"])
def test_vecenv_equals_cli_eval_for_a_rule(uavp_bin, tmp_path, rule):
    sc = scenario_path("3v1_fan")
    stats = vec_eval(sc, rule, 24, seed=7, threads=2)
    s = summary(stats)
    assert s["successes"] > 0
    check_same(s, cli_eval(uavp_bin, tmp_path, sc, rule, 24, 7))


def test_vecenv_equals_cli_eval_for_a_policy_file(uavp_bin, tmp_path):
    sc = scenario_path("3v1_fan")
    pf = policy_file("3v1_fan", "brnn")
    check_same(summary(vec_eval(sc, pf, 16, seed=3)), cli_eval(uavp_bin, tmp_path, sc, pf, 16, 3))


@pytest.mark.parametrize("policy,episodes", [("heuristic", 1), ("pn", 2)])
def test_recorded_csv_equals_eval_record(uavp_bin, tmp_path, policy, episodes):
    sc = scenario_path("3v1_fan")
    cli_csv = tmp_path / "cli.csv"
    run_cli(uavp_bin, "eval", "--scenario", sc, "--policy", policy, "--episodes", str(episodes), "--seed", "5",
            "--record", str(cli_csv), "--record-episodes", str(episodes))
    py_csv = tmp_path / "py.csv"
    stats = up.record_episodes(sc, policy, py_csv, seed=5, episodes=episodes)
    assert len(stats) == episodes
    assert py_csv.read_bytes() == cli_csv.read_bytes()
    # `uavpursuit plot trajectory` draws it.
    run_cli(uavp_bin, "plot", "trajectory", "--input", str(py_csv), "--out", str(tmp_path / "traj.png"))
    assert (tmp_path / "traj.png").stat().st_size > 1000


def test_parallel_env_episode_equals_eval_record(uavp_bin, tmp_path):
    """The ParallelEnv driven by a policy's dict actions records eval's episode 0 byte for byte."""
    sc = scenario_path("3v1_fan")
    cli_csv = tmp_path / "cli.csv"
    run_cli(uavp_bin, "eval", "--scenario", sc, "--policy", "intercept", "--episodes", "1", "--seed", "8",
            "--record", str(cli_csv))
    env = up.ParallelEnv(sc)
    pol = up.Policy("intercept", env.scenario)
    env.reset(seed=8)
    while env.agents:
        env.step(pol.act(env))
    env.write_trajectory(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == cli_csv.read_bytes()


def test_evaluate_is_cli_eval(uavp_bin, tmp_path):
    sc = scenario_path("5v2")
    summ, eps = up.evaluate(sc, "encircle", episodes=6, seed=2, threads=2)
    cli = cli_eval(uavp_bin, tmp_path, sc, "encircle", 6, 2)
    for k in ("successes", "timeouts", "pursuers_lost", "collisions_per_episode", "mean_team_reward"):
        assert summ[k] == cli[k], k
    assert [e["episode"] for e in eps] == list(range(6)) and eps[3]["seed"] == up.derive_seed(2, 3)
    # Every figure of eval's JSON is in the summary, under its name.
    figures = {k for k, v in cli.items() if isinstance(v, (int, float)) or k.endswith("_ci95")} - {"seed"}
    assert figures <= set(summ), figures - set(summ)
    for k in figures:
        assert list(np.atleast_1d(summ[k])) == pytest.approx(list(np.atleast_1d(cli[k])), rel=1e-12), k
    assert summary(eps) == pytest.approx({k: v for k, v in summary(vec_eval(sc, "encircle", 6, 2)).items()})


def test_evaluate_episodes_csv_equals_eval_and_compares(uavp_bin, tmp_path):
    """evaluate(episodes_csv=...) writes eval --episodes-csv's bytes, with its checksum, so `compare` pairs a
    Python evaluation with a CLI one; a channel given as comms= is told apart from the file's."""
    sc = scenario_path("3v1_fan")
    cli_csv, py_csv = tmp_path / "cli.csv", tmp_path / "py.csv"
    run_cli(uavp_bin, "eval", "--scenario", sc, "--policy", "pn", "--episodes", "12", "--seed", "9", "--threads", "1",
            "--episodes-csv", str(cli_csv))
    _, eps = up.evaluate(sc, "pn", episodes=12, seed=9, episodes_csv=py_csv)
    assert py_csv.read_bytes() == cli_csv.read_bytes()
    assert all(isinstance(e["start"], int) and e["start"] != 0 for e in eps)
    out = run_cli(uavp_bin, "compare", str(py_csv), str(cli_csv)).stdout
    assert "12" in out and "different" not in out  # paired, the same scenario content: no note
    lossy = tmp_path / "lossy.csv"
    up.evaluate(sc, "pn", episodes=12, seed=9, comms="loss: 0.5", episodes_csv=lossy)
    cli_lossy = tmp_path / "cli_lossy.csv"
    run_cli(uavp_bin, "eval", "--scenario", sc, "--policy", "pn", "--episodes", "12", "--seed", "9", "--threads", "1",
            "--comms", "loss: 0.5", "--episodes-csv", str(cli_lossy))
    ours = json.loads((tmp_path / "lossy.csv.sha256.json").read_text())
    theirs = json.loads((tmp_path / "cli_lossy.csv.sha256.json").read_text())
    plain = json.loads((tmp_path / "py.csv.sha256.json").read_text())
    assert ours["scenario_digest"] == theirs["scenario_digest"] != plain["scenario_digest"]
