"""The batched env: B independent pursuit envs stepped together in C++ (env::VecEnv).

Arrays are [B, N, ...] (B envs, N pursuers). Each step is one C++ call with the GIL released (stepping on
`threads` worker threads), then one memcpy per output into NumPy buffers allocated once: the arrays returned
by reset/step are those buffers, overwritten by the next call -- copy what you keep."""
from __future__ import annotations

import numpy as np

from . import _checks, _core
from .scenario import as_scenario
from .spaces import Box, action_box, observation_box


class VecEnv:
    """B envs of one scenario.

    VecEnv(scenario="3v1_fan", num_envs=256, seed=1, threads=1, autoreset=True, overrides=None, comms="",
           reward=None)

    reset(seed=None, seeds=None) -> (obs, info)
        seed: restart the per-env seed streams from this root (env b's k-th episode starts from
        derive_seed(derive_seed(seed, b), k)); None continues them. seeds: [B] explicit episode seeds for
        this reset (eval_seeds(s, B) gives the start states of `uavpursuit eval --seed s`'s episodes); each
        env's stream still moves on by one episode (the one the given seed replaced is skipped).
    step(actions [B, N, 3] float32 in [-1, 1]) -> (obs, rewards, terminated, truncated, info)
        obs [B, N, D] float32, rewards [B, N] float32, terminated/truncated [B] bool.
        autoreset=True: an env that ended is reset in the same call; obs holds its new episode's first
        observation and info["final_obs"] [B, N, D] its final one (valid where terminated | truncated).
        autoreset=False: an ended env stays frozen (not stepped, rewards 0, info["done"] True) until reset().
    info: "alive" [B, N] / "evader_alive" [B, M] (UAV active after the step), "captures", "collisions",
        "crashes", "decisions" [B] (this episode so far; the ended episode's for envs that just ended),
        "time_s" [B], "seed" [B] (current episode seed), "done" [B], and "episodes": None, or, when episodes
        ended in this step, a dict of arrays over them: env, outcome (names), success, capture_time_s,
        duration_s, decisions, captures, collisions, crashes, team_reward.
    threads: worker threads stepping the envs (at most num_envs are used); the results do not depend on it.
    One VecEnv is used by one Python thread at a time (a second caller gets a RuntimeError).
    """

    def __init__(self, scenario="3v1_fan", num_envs: int = 256, *, seed: int = 1, threads: int = 1,
                 autoreset: bool = True, overrides=None, comms: str = "", reward=None):
        self.scenario = as_scenario(scenario, overrides, comms)
        self._core = _core.VecEnv(self.scenario, _checks.count(num_envs, "num_envs", 1), _checks.seed(seed),
                                  _checks.count(threads, "threads", 1), _checks.flag(autoreset, "autoreset"), reward)
        B, N, D = self._core.num_envs, self._core.num_pursuers, self._core.obs_dim
        self.single_observation_space = observation_box(D)
        self.single_action_space = action_box()
        self.observation_space = observation_box(D, (B, N, D))
        self.action_space = action_box((B, N, _core.action_dim))

    def reset(self, seed=None, seeds=None, options=None):
        """(obs [B, N, D], info): every env starts a new episode (seed and seeds: the class docstring;
        options: none are known, any given is refused)."""
        if options:
            raise ValueError(f"VecEnv.reset: unknown options {sorted(options)}")
        if seeds is not None:
            seeds = np.asarray(seeds)
            if seeds.dtype.kind not in "iu" or (seeds.size and (seeds.min() < 0 or int(seeds.max()) >= 2**64)):
                raise ValueError("VecEnv.reset: seeds must be whole numbers in [0, 2**64)")
            seeds = seeds.astype(np.uint64)
        return self._core.reset(None if seed is None else _checks.seed(seed), seeds)

    def step(self, actions):
        """(obs, rewards, terminated, truncated, info) after one decision of every live env with `actions`
        [B, N, 3] in [-1, 1] (values outside are clipped; NaN or inf is refused)."""
        # A wider type than float32 is clipped to the box first, so a finite value beyond float32's range is not
        # turned into inf by the cast (and refused as not finite); non-finite values are refused in C++.
        if not isinstance(actions, np.ndarray):
            actions = np.asarray(actions)
        if actions.dtype != np.float32 and actions.dtype.kind in "fiu":
            with np.errstate(invalid="ignore"):
                actions = np.clip(actions, -1.0, 1.0, where=np.isfinite(actions), out=actions.astype(np.float64))
        return self._core.step(actions)

    def step_policy(self, policy):
        """One step with `policy`'s actions (computed in C++, no Python in the loop); they are in last_actions."""
        return self._core.step_policy(policy._core)

    def uav_states(self):
        """[B, N+M, 8]: x, y, z (m), v (m/s), gamma, psi (rad), status (0 active, 1 captured, 2 crashed,
        3 collided, 4 absent: a pursuer not drawn into this episode's team; uavpursuit.STATUS_NAMES), t (s)
        of every UAV, pursuers first."""
        return self._core.uav_states()

    def received_messages(self, env: int):
        """Env `env`'s held messages (msgs [N, N, L], mask [N, N]) as a decentralized actor reads them."""
        return self._core.received_messages(_checks.count(env, "env"))

    num_envs = property(lambda self: self._core.num_envs)
    num_pursuers = property(lambda self: self._core.num_pursuers)
    num_evaders = property(lambda self: self._core.num_evaders)
    obs_dim = property(lambda self: self._core.obs_dim)
    threads = property(lambda self: self._core.threads)
    seed = property(lambda self: self._core.seed, doc="the root of the per-env seed streams (reset(seed=...))")
    autoreset = property(lambda self: self._core.autoreset)
    last_actions = property(lambda self: self._core.last_actions)
    uav_substeps = property(lambda self: self._core.uav_substeps)

    def close(self):
        pass

    def __repr__(self):
        return (f"<uavpursuit.VecEnv {self.scenario.name} x{self.num_envs}, {self.threads} thread(s), "
                f"autoreset={self.autoreset}>")
