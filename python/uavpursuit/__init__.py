"""uavpursuit: a Python API over the C++ pursuit-evasion simulator (docs/design.md "Python API").

    import uavpursuit as up
    env = up.VecEnv("3v1_fan", num_envs=256, seed=1, threads=2)   # batched, NumPy [B, N, ...]
    pz = up.ParallelEnv("3v1_fan")                                 # PettingZoo-style, one env
    pol = up.Policy("heuristic", env.scenario)                     # any rule or a policy file
"""
from . import _core
from ._core import build_revision, derive_seed, eval_seeds, have_torch, plot_trajectory
from .parallel_env import ParallelEnv, parallel_env
from .policy import Policy, methods, rules
from .record import evaluate, record_episodes
from .scenario import InputError, Scenario, load_scenario
from .spaces import Box
from .vec_env import VecEnv

ACTION_DIM = _core.action_dim
STATUS_NAMES = list(_core.status_names)

__all__ = ["VecEnv", "ParallelEnv", "parallel_env", "Policy", "methods", "rules", "load_scenario", "Scenario",
           "InputError", "Box", "derive_seed", "eval_seeds", "evaluate", "record_episodes", "plot_trajectory", "have_torch", "build_revision",
           "ACTION_DIM", "STATUS_NAMES"]
