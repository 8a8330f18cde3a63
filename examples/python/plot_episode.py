#!/usr/bin/env python3
"""Loads a shipped policy, flies one episode through the PettingZoo-style ParallelEnv and plots it.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/plot_episode.py --out out/episode.png

The policy is models/<scenario>/brnn/policy.pt when the module was built with LibTorch, else the heuristic
rule (or --policy, any rule name or policy file). Writes the trajectory CSV of `uavpursuit eval --record` next
to the PNG and draws it as `uavpursuit plot trajectory` does (gnuplot).
"""
import argparse
import os

import numpy as np

import uavpursuit as up

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(here))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="3v1_fan")
    ap.add_argument("--policy", default="", help="rule name or policy file (default: the shipped BRNN-RL policy)")
    ap.add_argument("--seed", type=int, default=1, help="the episode starts as `uavpursuit eval --seed SEED`'s first (a policy file's "
                    "can end otherwise than in eval's batch: docs/design.md \"Batches and float rounding\")")
    ap.add_argument("--out", default="out/episode.png")
    args = ap.parse_args()

    spec = args.policy or (os.path.join(root, "models", args.scenario, "brnn", "policy.pt") if up.have_torch
                           else "heuristic")
    env = up.ParallelEnv(args.scenario)
    policy = up.Policy(spec, env.scenario)
    observations, infos = env.reset(seed=args.seed)
    team_return = 0.0
    while env.agents:
        observations, rewards, terminations, truncations, infos = env.step(policy.act(env))
        team_return += float(np.mean(list(rewards.values())))
    stats = env.episode_stats
    print(f"{env.scenario.name}, policy {policy.name}: {stats['outcome']} after {stats['duration_s']:.2f} s, "
          f"{stats['captures']} capture(s), {stats['collisions']} collision(s), team return {team_return:.1f}")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    csv_path = os.path.splitext(args.out)[0] + ".csv"
    env.write_trajectory(csv_path)
    up.plot_trajectory(csv_path, args.out, title=f"{env.scenario.name}, {policy.name}, seed {args.seed}")
    print(f"wrote {csv_path} and {args.out}")


if __name__ == "__main__":
    main()
