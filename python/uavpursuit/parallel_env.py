"""A PettingZoo-style ParallelEnv over one pursuit env (pettingzoo.ParallelEnv's API; a subclass of it when
pettingzoo is importable). Agents are the pursuers PUAV1..PUAVN of the episode's team (a scenario with a
team-size range, scenarios/teams/, draws it per episode: the pursuers not drawn are not agents); a pursuer
leaves `agents` when it is lost (collided, crashed) and all leave when the episode ends. One ParallelEnv is
used by one Python thread at a time."""
from __future__ import annotations

import warnings

import numpy as np

from . import _checks, _core
from .scenario import as_scenario
from .spaces import action_box, observation_box

try:  # pragma: no cover - depends on the machine
    from pettingzoo import ParallelEnv as _Base
except ImportError:  # pragma: no cover
    _Base = object

STATUS_NAMES = list(_core.status_names)


class ParallelEnv(_Base):
    """ParallelEnv(scenario="3v1_fan", overrides=None, comms="", reward=None, record=True,
                   render_mode="trajectory")

    reset(seed=None, options=None) -> (observations, infos)
        seed=s starts the episode stream of `uavpursuit eval --seed s`: this episode is eval's episode 0 and
        each later reset() without a seed the next one (the same start; a policy file's episode can end
        otherwise than in eval's batch of 64, docs/design.md "Batches and float rounding"). options={"episode_seed": x} starts from that episode
        seed instead (other option keys are ignored with a warning, as PettingZoo's API test passes some).
    step(actions {agent: [3]}) -> (observations, rewards, terminations, truncations, infos), keyed by the
        agents that acted. A missing action is zeros (straight, level, mid speed); each action has 3 values.
    render() -> the episode's recorded trajectory as columns (episode, t_s, uav, x_m, y_m, z_m, v_mps, status),
        the rows `eval --record` writes; write_trajectory(path) writes that CSV (`uavpursuit plot trajectory`).
    """

    metadata = {"name": "uavpursuit_v0", "render_modes": ["trajectory"], "is_parallelizable": True}

    def __init__(self, scenario="3v1_fan", *, overrides=None, comms: str = "", reward=None, record: bool = True,
                 render_mode: str | None = "trajectory"):
        if render_mode not in (None, "trajectory"):
            raise ValueError(f"render_mode {render_mode!r}: only 'trajectory' (or None)")
        self.scenario = as_scenario(scenario, overrides, comms)
        self.render_mode = render_mode
        self._env = _core.Env(self.scenario, reward, _checks.flag(record, "record"))
        n = self.scenario.num_pursuers
        self.possible_agents = self.scenario.uav_names()[:n]
        self.agent_name_mapping = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []
        self._obs_space = observation_box(self.scenario.obs_dim)
        self._act_space = action_box()
        self._root_seed = 0
        self._episode = -1
        self._zero = np.zeros(_core.action_dim, dtype=np.float32)

    # -- spaces: one object per agent, the same at every call (PettingZoo's requirement) --
    def observation_space(self, agent):
        self._check_agent(agent)
        return self._obs_space

    def action_space(self, agent):
        self._check_agent(agent)
        return self._act_space

    @property
    def observation_spaces(self):
        return {a: self._obs_space for a in self.possible_agents}

    @property
    def action_spaces(self):
        return {a: self._act_space for a in self.possible_agents}

    @property
    def unwrapped(self):
        return self

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def _check_agent(self, agent):
        if agent not in self.agent_name_mapping:
            raise KeyError(f"unknown agent {agent!r} (agents: {', '.join(self.possible_agents)})")

    def reset(self, seed=None, options=None):
        """(observations, infos) of a new episode, keyed by its agents (see the class docstring)."""
        options = dict(options or {})
        episode_seed = options.pop("episode_seed", None)
        if options:  # PettingZoo's parallel_api_test passes arbitrary options: warn, do not fail
            warnings.warn(f"reset: options {sorted(options)} ignored (known: episode_seed)", stacklevel=2)
        if seed is not None:
            self._root_seed = _checks.seed(seed)
            self._episode = -1
        self._episode += 1
        if episode_seed is None:
            episode_seed = _core.derive_seed(self._root_seed, self._episode)
        self._env.reset(_checks.seed(episode_seed, "episode_seed"), self._episode)
        status = self._env.status()  # a pursuer not drawn into this episode's team is absent: not an agent
        self.agents = [a for i, a in enumerate(self.possible_agents) if STATUS_NAMES[status[i]] != "absent"]
        obs = self._env.observe()
        observations = {a: obs[self.agent_name_mapping[a]] for a in self.agents}
        infos = {a: {"status": "active"} for a in self.agents}
        return observations, infos

    def step(self, actions):
        """(observations, rewards, terminations, truncations, infos) after one decision; see the class docstring."""
        if not isinstance(actions, dict):
            raise TypeError(f"step: actions must be a dict {{agent: [3 values]}}, got {type(actions).__name__}")
        if not self.agents:
            if self._episode < 0:
                raise RuntimeError("step: the env has not been reset; call reset() first")
            raise RuntimeError("step: no agents left (the episode is over); call reset()")
        a = np.zeros((len(self.possible_agents), _core.action_dim), dtype=np.float32)
        for agent, act in actions.items():
            i = self.agent_name_mapping.get(agent)
            if i is None:
                raise KeyError(f"step: unknown agent {agent!r}")
            try:
                v = np.asarray(act, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"step: {agent}'s action {act!r} is not 3 numbers") from None
            if v.shape != (_core.action_dim,):
                raise ValueError(f"step: {agent}'s action has shape {v.shape}: must be ({_core.action_dim},) "
                                 "(turn, climb, speed in [-1, 1])")
            if not np.isfinite(v).all():
                raise ValueError(f"step: {agent}'s action {v.ravel().tolist()} is not finite: every action must be "
                                 "finite (values outside [-1, 1] are clipped to it)")
            a[i] = np.clip(v, -1.0, 1.0)
        rewards, terminated, truncated = self._env.step(a)
        obs = self._env.observe()
        status = self._env.status()
        acting = self.agents
        observations = {ag: obs[self.agent_name_mapping[ag]] for ag in acting}
        rew = {ag: float(rewards[self.agent_name_mapping[ag]]) for ag in acting}
        terms, truncs, infos = {}, {}, {}
        stats = self._env.stats if (terminated or truncated) else None
        for ag in acting:
            s = status[self.agent_name_mapping[ag]]
            terms[ag] = bool(terminated) or s != 0
            truncs[ag] = bool(truncated) and s == 0
            infos[ag] = {"status": STATUS_NAMES[s]}
            if stats is not None:
                infos[ag]["episode"] = stats
        self.agents = [ag for ag in acting if not (terms[ag] or truncs[ag])]
        return observations, rew, terms, truncs, infos

    def _check_started(self, what):
        if self._episode < 0:
            raise RuntimeError(f"{what}: the env has not been reset; call reset() first")

    def render(self):
        """The recorded trajectory of the current episode (dict of columns), None if render_mode is None."""
        if self.render_mode is None:
            return None
        self._check_started("render")
        return self._env.trajectory() if self._env.record else None

    def write_trajectory(self, path):
        """The current episode's trajectory as the CSV of `uavpursuit eval --record`."""
        self._check_started("write_trajectory")
        self._env.write_trajectory(str(path))

    def state(self):
        """Global state [N+M, 8]: x, y, z, v, gamma, psi, status (STATUS_NAMES), t of every UAV."""
        self._check_started("state")
        return self._env.uav_states()

    def received_messages(self):
        """The held messages (msgs [N, N, L], mask [N, N]) as the decentralized actor reads them."""
        self._check_started("received_messages")
        return self._env.received_messages()

    @property
    def episode_stats(self):
        """The current episode's statistics (outcome, success, capture_time_s, ...)."""
        self._check_started("episode_stats")
        return self._env.stats

    def close(self):
        pass

    def __repr__(self):
        return f"<uavpursuit.ParallelEnv {self.scenario.name}>"


def parallel_env(scenario="3v1_fan", **kwargs) -> ParallelEnv:
    """PettingZoo's constructor convention."""
    return ParallelEnv(scenario, **kwargs)
