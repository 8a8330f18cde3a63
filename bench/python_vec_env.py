#!/usr/bin/env python3
"""Throughput of the batched env driven from Python against the same loop in C++ (docs/performance.md).

    PYTHONPATH=build/python /usr/bin/python3 bench/python_vec_env.py [--seconds 3] [--envs 256] [--threads 1]

For each scenario (3v1_fan, 5v2) and action source it times, interleaved over --repeats rounds:
  python:  `env.step(actions)` (random actions from a pregenerated bank) or `env.step_policy(policy)` in a
           Python for-loop, with auto-reset -- what a Python learner does per decision;
  C++:     the same decisions as a C++ loop over env::VecEnv::Step + ResetDone in the same module (no Python
           and no copies between steps, what a C++ learner does).
and prints agent-steps/s (decisions x pursuers per second) and the Python loop's share of the C++ rate.
"""
import argparse
import os
import time

import numpy as np

import uavpursuit as up

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def steps_for(env, seconds, step):
    """Decisions that take about `seconds` (from a short probe)."""
    t0 = time.perf_counter()
    n = 0
    while time.perf_counter() - t0 < 0.3:
        step()
        n += 1
    return max(10, int(n * seconds / (time.perf_counter() - t0)))


def measure(scenario, source, envs, threads, seconds, repeats):
    env = up.VecEnv(scenario, num_envs=envs, seed=1, threads=threads)
    bank = np.random.default_rng(0).uniform(-1, 1, size=(16, envs, env.num_pursuers, 3)).astype(np.float32)
    policy = None
    if source != "random":
        policy = up.Policy(source, env.scenario)
    env.reset()
    if policy is None:
        k = [0]

        def py_step():
            env.step(bank[k[0] & 15])
            k[0] += 1
    else:
        def py_step():
            env.step_policy(policy)
    n = steps_for(env, seconds, py_step)
    py_rates, cpp_rates = [], []
    for _ in range(repeats):
        env.reset(seed=1)
        t0 = time.perf_counter()
        for _ in range(n):
            py_step()
        py_rates.append(n / (time.perf_counter() - t0))
        env.reset(seed=1)
        dt = env._core._native_loop(n, bank if policy is None else None, None if policy is None else policy._core)
        cpp_rates.append(n / dt)
    agents = env.num_pursuers * envs
    return agents * np.median(py_rates), agents * np.median(cpp_rates), py_rates, cpp_rates, n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="per measurement")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved rounds (median reported)")
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--scenarios", default="3v1_fan,5v2")
    ap.add_argument("--sources", default="random,heuristic,brnn",
                    help="random, a rule name, or 'brnn'/'maddpg' (the shipped policy file of the scenario)")
    args = ap.parse_args()
    print(f"B = {args.envs}, {args.threads} env thread(s), median of {args.repeats} interleaved rounds of "
          f"~{args.seconds} s; agent-steps/s = decisions x pursuers per second")
    print(f"{'scenario':<9} {'actions':<10} {'python':>12} {'C++':>12} {'python/C++':>10} {'overhead/step':>14}")
    for sc in args.scenarios.split(","):
        for src in args.sources.split(","):
            spec = src
            if src in ("brnn", "maddpg"):
                if not up.have_torch:
                    continue
                spec = os.path.join(root, "models", sc, src, "policy.pt")
            py, cpp, pr, cr, n = measure(sc, spec, args.envs, args.threads, args.seconds, args.repeats)
            agents = py / np.median(pr)
            overhead_us = 1e6 * (1 / np.median(pr) - 1 / np.median(cr))
            print(f"{sc:<9} {src:<10} {py:12.4g} {cpp:12.4g} {py / cpp:9.1%} {overhead_us:11.1f} us"
                  f"   (rounds: python {', '.join(f'{r * agents:.3g}' for r in pr)}; "
                  f"C++ {', '.join(f'{r * agents:.3g}' for r in cr)})", flush=True)


if __name__ == "__main__":
    main()
