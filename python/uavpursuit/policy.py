"""The project's pursuer policies, evaluated in C++: every registered rule (policy/registry.h) by name and policy
files written by `uavpursuit train` (BRNN-RL, MADDPG, ...; needs the LibTorch build)."""
from __future__ import annotations

import numpy as np

from . import _core
from .scenario import as_scenario


def methods():
    """Every registered method: dicts with name, kind ('rule' or 'learned'), summary, team_size_independent."""
    return _core.methods()


def rules():
    """Names of the registered rules (valid Policy specs besides policy files)."""
    return [m["name"] for m in _core.methods() if m["kind"] == "rule"]


class Policy:
    """A policy for one scenario's team layout: a rule name ('heuristic', 'encircle', ...) or a policy file
    (e.g. 'models/3v1_fan/brnn/policy.pt'), resolved like `uavpursuit eval --policy`.

    policy.act(env) returns the actions for the env's current state: [B, N, 3] for a VecEnv (zeros for
    frozen envs), {agent: [3]} for a ParallelEnv. VecEnv.step_policy(policy) acts and steps in one C++ call.
    A Policy is used by one Python thread at a time (a second caller gets a RuntimeError)."""

    def __init__(self, spec: str, scenario="3v1_fan"):
        self.scenario = as_scenario(scenario)
        self._core = _core.Policy(self.scenario, str(spec))

    @property
    def name(self) -> str:
        """The method's registered name ('heuristic', 'brnn', ...)."""
        return self._core.name

    @property
    def spec(self) -> str:
        """What it was made from, as given (a rule with its parameters, or a policy file's path)."""
        return self._core.spec

    def act(self, env):
        """The actions for `env`'s current state (see the class docstring)."""
        from .parallel_env import ParallelEnv  # noqa: avoid an import cycle
        from .vec_env import VecEnv
        if isinstance(env, VecEnv):
            return env._core.act(self._core)
        if isinstance(env, ParallelEnv):
            a = env._env.act(self._core)
            return {agent: a[env.possible_agents.index(agent)] for agent in env.agents}
        if isinstance(env, (_core.VecEnv, _core.Env)):
            return env.act(self._core)
        raise TypeError(f"Policy.act: expected a VecEnv or ParallelEnv, got {type(env).__name__}")

    __call__ = act

    def __repr__(self):
        return f"<uavpursuit.Policy {self.name} ({self.spec}) for {self.scenario.name}>"
