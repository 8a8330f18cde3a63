"""Evaluation and recording as `uavpursuit eval` does them (the same C++ evaluator, eval::Evaluate), and the
trajectory CSV of `eval --record` (drawn by `uavpursuit plot trajectory`, or uavpursuit.plot_trajectory)."""
from __future__ import annotations

import os

from . import _checks, _core
from .policy import Policy
from .scenario import as_scenario


def evaluate(scenario, policy, episodes: int = 1000, seed: int = 1, threads: int = 1, record: str = "",
             record_episodes: int = 1, overrides=None, comms: str = "", episodes_csv: str = ""):
    """`uavpursuit eval`: `episodes` episodes of `policy` (a Policy, a rule name or a policy file) from the
    seeds derive_seed(seed, i). Returns (summary, episodes): the summary's figures as eval's JSON names them
    and one dict of statistics per episode (with its `seed` and `start`, the fingerprint of its initial
    condition). `record`: also write the trajectory CSV of the first `record_episodes` episodes, byte for byte
    `eval --record`'s; `episodes_csv`: every episode's result with its checksum, byte for byte
    `eval --episodes-csv`'s (for `uavpursuit compare`). threads: 0 = one per core, as the CLI's default (1 here);
    the results do not depend on it. A Policy object is evaluated as it was loaded."""
    sc = as_scenario(scenario, overrides, comms)
    pol = policy if isinstance(policy, Policy) else Policy(policy, sc)
    return _core.evaluate(sc, pol._core, _checks.count(episodes, "episodes", 1), _checks.seed(seed),
                          _checks.count(threads, "threads"), _checks.count(record_episodes, "record_episodes"),
                          os.fspath(record) if record else "", os.fspath(episodes_csv) if episodes_csv else "")


def record_episodes(scenario, policy, path, seed: int = 1, episodes: int = 1, overrides=None, comms: str = ""):
    """Writes the trajectory CSV of `uavpursuit eval --seed seed --record path --record-episodes episodes`
    (the same bytes) and returns the episodes' statistics. For a Python-driven episode, use ParallelEnv's
    write_trajectory."""
    _, eps = evaluate(scenario, policy, episodes, seed, 1, path, episodes, overrides, comms)
    return eps
