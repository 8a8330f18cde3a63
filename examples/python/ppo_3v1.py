#!/usr/bin/env python3
"""Independent PPO with a shared actor-critic, trained from scratch on 3v1_fan through the batched env.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/ppo_3v1.py --minutes 5

Every pursuer runs the same Gaussian MLP policy on its own observation (parameter sharing, IPPO: de Witt et
al. 2020); the critic reads the same observation. The env is uavpursuit.VecEnv: B envs stepped in C++, NumPy
arrays [B, N, ...] in and out. Prints a learning curve -- the success rate of the episodes that ended during
training and, every --eval-every seconds, the deterministic (mean-action) policy's success on the same fixed
evaluation episodes (those of `uavpursuit eval --seed 1000`) -- and writes it to --out as CSV.
"""
import argparse
import csv
import sys
import time

import numpy as np

try:
    import torch
    import torch.nn as nn
except ImportError:
    sys.exit("ppo_3v1.py needs PyTorch for Python (not a dependency of uavpursuit: bash scripts/setup.sh "
             "--python-bench installs Debian's python3-torch; run it with /usr/bin/python3)")

import uavpursuit as up


def mlp(i, o, h, out_gain):
    layers = [nn.Linear(i, h), nn.Tanh(), nn.Linear(h, h), nn.Tanh(), nn.Linear(h, o)]
    for l in layers:
        if isinstance(l, nn.Linear):
            nn.init.orthogonal_(l.weight, np.sqrt(2))
            nn.init.zeros_(l.bias)
    nn.init.orthogonal_(layers[-1].weight, out_gain)
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    def __init__(self, obs_dim, act_dim=3):
        super().__init__()
        self.pi = mlp(obs_dim, act_dim, 64, 0.01)
        self.v = mlp(obs_dim, 1, 128, 1.0)
        self.log_std = nn.Parameter(torch.full((act_dim,), -0.5))

    def dist(self, obs):
        return torch.distributions.Normal(self.pi(obs), self.log_std.exp())

    def value(self, obs):
        return self.v(obs).squeeze(-1)


def evaluate(model, scenario, episodes, seed):
    """Success rate and mean capture time of the mean action on `uavpursuit eval --seed seed`'s episodes."""
    env = up.VecEnv(scenario, num_envs=episodes, autoreset=False)
    obs, info = env.reset(seeds=up.eval_seeds(seed, episodes))
    success, cap_t = np.zeros(episodes, bool), np.full(episodes, np.nan)
    while not info["done"].all():
        with torch.no_grad():
            a = model.pi(torch.from_numpy(obs)).clamp(-1, 1).numpy()
        obs, _, _, _, info = env.step(a)
        ep = info["episodes"]
        if ep is not None:
            success[ep["env"]] = ep["success"]
            cap_t[ep["env"]] = ep["capture_time_s"]
    return success.mean(), np.nanmean(cap_t) if success.any() else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="3v1_fan")
    ap.add_argument("--minutes", type=float, default=5.0, help="wall-time budget of the training")
    ap.add_argument("--envs", type=int, default=64, help="batched envs")
    ap.add_argument("--horizon", type=int, default=64, help="decisions per env per update")
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--minibatch", type=int, default=4096, help="agent-samples per gradient step")
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--lam", type=float, default=0.95)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="env threads (and torch intra-op threads)")
    ap.add_argument("--eval-episodes", type=int, default=100)
    ap.add_argument("--eval-every", type=float, default=60.0, help="seconds between evaluations")
    ap.add_argument("--out", default="", help="write the curve here (CSV)")
    args = ap.parse_args()

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    env = up.VecEnv(args.scenario, num_envs=args.envs, seed=args.seed, threads=args.threads)
    B, N, D, T = env.num_envs, env.num_pursuers, env.obs_dim, args.horizon
    model = ActorCritic(D)
    opt = torch.optim.Adam(model.parameters(), lr=args.lr, eps=1e-5)

    obs_buf = torch.zeros(T, B, N, D)
    act_buf, logp_buf = torch.zeros(T, B, N, 3), torch.zeros(T, B, N)
    rew_buf, done_buf, val_buf, mask_buf = (torch.zeros(T, B, N) for _ in range(4))

    curve, rows = [], []
    window = []  # (success, team_reward) of recent training episodes
    ev = evaluate(model, args.scenario, args.eval_episodes, 1000)
    print(f"{'time_s':>7} {'updates':>7} {'decisions':>10} {'episodes':>8} {'train_success':>13} "
          f"{'team_return':>11} {'eval_success':>12} {'eval_capture_s':>14}")

    def report(t, updates, steps, episodes, ev):
        s = np.mean([w[0] for w in window]) if window else float("nan")
        r = np.mean([w[1] for w in window]) if window else float("nan")
        e_s, e_t = ev if ev else (float("nan"), float("nan"))
        print(f"{t:7.0f} {updates:7d} {steps:10d} {episodes:8d} {s:13.3f} {r:11.1f} {e_s:12.3f} {e_t:14.1f}",
              flush=True)
        rows.append(dict(time_s=round(t, 1), updates=updates, decisions=steps, episodes=episodes,
                         train_success=s, team_return=r, eval_success=e_s, eval_capture_s=e_t))

    report(0, 0, 0, 0, ev)
    obs, _ = env.reset()
    start = last_eval = last_print = time.time()
    updates = steps = episodes = 0
    while time.time() - start < 60 * args.minutes:
        # ---- rollout: T decisions of B envs ----
        for t in range(T):
            o = torch.from_numpy(obs)
            obs_buf[t].copy_(o)
            mask_buf[t] = o[..., 7]  # own "alive" feature: this pursuer acts
            with torch.no_grad():
                d = model.dist(o)
                a = d.sample()
                logp_buf[t], val_buf[t] = d.log_prob(a).sum(-1), model.value(o)
            act_buf[t] = a
            obs, rew, term, trunc, info = env.step(a.clamp(-1, 1).numpy())
            r = torch.from_numpy(rew).clone()
            alive = torch.from_numpy(info["alive"])
            cut = torch.from_numpy(trunc & ~term)
            if cut.any():  # time limit: bootstrap from the final observation
                with torch.no_grad():
                    r[cut] += args.gamma * model.value(torch.from_numpy(info["final_obs"][cut.numpy()])) * alive[cut]
            rew_buf[t] = r
            done_buf[t] = (torch.from_numpy(term | trunc)[:, None] | ~alive).float()
            ep = info["episodes"]
            if ep is not None:
                episodes += len(ep["env"])
                window.extend(zip(ep["success"].tolist(), ep["team_reward"].tolist()))
                del window[:-200]
        steps += T * B
        # ---- GAE ----
        with torch.no_grad():
            next_v = model.value(torch.from_numpy(obs))
        adv = torch.zeros(T, B, N)
        last = torch.zeros(B, N)
        for t in reversed(range(T)):
            nonterm = 1.0 - done_buf[t]
            delta = rew_buf[t] + args.gamma * next_v * nonterm - val_buf[t]
            last = delta + args.gamma * args.lam * nonterm * last
            adv[t] = last
            next_v = val_buf[t]
        ret = adv + val_buf
        # ---- PPO update on the samples of acting pursuers ----
        m = mask_buf.reshape(-1) > 0
        b_obs, b_act = obs_buf.reshape(-1, D)[m], act_buf.reshape(-1, 3)[m]
        b_logp, b_adv, b_ret = logp_buf.reshape(-1)[m], adv.reshape(-1)[m], ret.reshape(-1)[m]
        b_adv = (b_adv - b_adv.mean()) / (b_adv.std() + 1e-8)
        n = b_obs.shape[0]
        for _ in range(args.epochs):
            for idx in torch.randperm(n).split(args.minibatch):
                d = model.dist(b_obs[idx])
                ratio = (d.log_prob(b_act[idx]).sum(-1) - b_logp[idx]).exp()
                pg = -torch.min(ratio * b_adv[idx], ratio.clamp(1 - args.clip, 1 + args.clip) * b_adv[idx]).mean()
                vf = 0.5 * (model.value(b_obs[idx]) - b_ret[idx]).pow(2).mean()
                opt.zero_grad()
                (pg + 0.5 * vf).backward()
                nn.utils.clip_grad_norm_(model.parameters(), 0.5)
                opt.step()
        updates += 1
        now = time.time()
        if now - last_eval >= args.eval_every:
            last_eval = last_print = now
            report(now - start, updates, steps, episodes, evaluate(model, args.scenario, args.eval_episodes, 1000))
        elif now - last_print >= 20:
            last_print = now
            report(now - start, updates, steps, episodes, None)
    report(time.time() - start, updates, steps, episodes, evaluate(model, args.scenario, args.eval_episodes, 1000))
    first, final = rows[0]["eval_success"], rows[-1]["eval_success"]
    print(f"eval success (episodes of `uavpursuit eval --seed 1000`, mean action): untrained {first:.3f} -> "
          f"trained {final:.3f}")
    if args.out:
        with open(args.out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
