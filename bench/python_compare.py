#!/usr/bin/env python3
"""The same networks and update as src/uavpursuit/nn/modules.cc and rl/learner.cc, run from Python PyTorch
(Debian python3-torch, the same libtorch 1.13.1), for the comparison in docs/performance.md.
Usage: bash scripts/setup.sh --python-bench && /usr/bin/python3 bench/python_compare.py
(one intra-op thread, batch 256, 3v1 shapes)"""
import time
import torch
import torch.nn as tnn
import torch.nn.functional as F

torch.set_num_threads(1)
torch.manual_seed(0)
N, D, L, A, H, G, B = 3, 36, 18, 3, 64, 32, 256  # 3v1: obs 36, local 18; hidden 64; GRU 32/direction


def mlp(widths):
    return tnn.ModuleList([tnn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:])])


def run_mlp(layers, x):
    for k, l in enumerate(layers):
        x = l(x)
        if k + 1 < len(layers):
            x = torch.relu(x)
    return x


class BiGru(tnn.Module):
    """Explicit gates over the pursuer axis, exactly as BiGruImpl."""
    def __init__(self, inp, h):
        super().__init__()
        self.h = h
        mk = lambda *s: tnn.Parameter(torch.randn(*s) * 0.1)
        self.w_ih_fw, self.w_hh_fw, self.b_ih_fw, self.b_hh_fw = mk(3 * h, inp), mk(3 * h, h), mk(3 * h), mk(3 * h)
        self.w_ih_bw, self.w_hh_bw, self.b_ih_bw, self.b_hh_bw = mk(3 * h, inp), mk(3 * h, h), mk(3 * h), mk(3 * h)

    def direction(self, gi, w_hh, b_hh, reverse):
        b, n = gi.shape[0], gi.shape[1]
        h = torch.zeros(b, self.h)
        out = [None] * n
        w_t = w_hh.t()
        for s in range(n):
            t = n - 1 - s if reverse else s
            gx = gi[:, t]
            gh = torch.addmm(b_hh, h, w_t)
            x3, h3 = gx.chunk(3, 1), gh.chunk(3, 1)
            r = torch.sigmoid(x3[0] + h3[0])
            z = torch.sigmoid(x3[1] + h3[1])
            nn_ = torch.tanh(x3[2] + r * h3[2])
            h = nn_ + z * (h - nn_)
            out[t] = h
        return torch.stack(out, 1)

    def forward(self, x):
        b, n = x.shape[0], x.shape[1]
        flat = x.reshape(b * n, x.shape[2])
        gi_fw = torch.addmm(self.b_ih_fw, flat, self.w_ih_fw.t()).view(b, n, 3 * self.h)
        gi_bw = torch.addmm(self.b_ih_bw, flat, self.w_ih_bw.t()).view(b, n, 3 * self.h)
        return torch.cat([self.direction(gi_fw, self.w_hh_fw, self.b_hh_fw, False),
                          self.direction(gi_bw, self.w_hh_bw, self.b_hh_bw, True)], 2)


class BrnnActor(tnn.Module):
    def __init__(self):
        super().__init__()
        self.enc, self.gru, self.head = mlp([L, H, H]), BiGru(H, G), mlp([H + 2 * G, H, A])

    def forward(self, obs):
        e = torch.relu(run_mlp(self.enc, obs[:, :, :L]))
        return torch.tanh(run_mlp(self.head, torch.cat([e, self.gru(e)], 2)))


class BrnnCritic(tnn.Module):
    def __init__(self):
        super().__init__()
        self.enc, self.gru, self.head = mlp([D + A, H, H]), BiGru(H, G), mlp([H + 2 * G, H, 1])

    def forward(self, obs, act):
        e = torch.relu(run_mlp(self.enc, torch.cat([obs, act], 2)))
        return run_mlp(self.head, torch.cat([e, self.gru(e)], 2)).squeeze(2)


class MaddpgActor(tnn.Module):
    def __init__(self):
        super().__init__()
        self.nets = tnn.ModuleList([mlp([D, H, H, A]) for _ in range(N)])

    def forward(self, obs):
        return torch.tanh(torch.stack([run_mlp(n, obs[:, i]) for i, n in enumerate(self.nets)], 1))


class MaddpgCritic(tnn.Module):
    def __init__(self):
        super().__init__()
        self.nets = tnn.ModuleList([mlp([N * (D + A), 2 * H, H, 1]) for _ in range(N)])

    def forward(self, obs, act):
        joint = torch.cat([obs.reshape(obs.shape[0], -1), act.reshape(act.shape[0], -1)], 1)
        return torch.cat([run_mlp(n, joint) for n in self.nets], 1)


def masked_mean(x, m):
    return (x * m).sum() / m.sum().clamp(min=1.0)


def make(algo):
    if algo == "brnn":
        return BrnnActor(), BrnnCritic(), BrnnActor(), BrnnCritic(), False
    return MaddpgActor(), MaddpgCritic(), MaddpgActor(), MaddpgCritic(), True


def update(actor, critic, actor_t, critic_t, aopt, copt, per_agent, b, update_actor):
    obs, act, rew, nxt, term = b
    alive = (obs[:, :, 7] > 0.5).float()
    alive_n = (nxt[:, :, 7] > 0.5).float()
    with torch.no_grad():
        y = rew + 0.99 * (1.0 - term).unsqueeze(1) * alive_n * critic_t(nxt, actor_t(nxt))
    q = critic(obs, act)
    loss = masked_mean(F.huber_loss(q, y, reduction="none"), alive)
    copt.zero_grad()
    loss.backward()
    tnn.utils.clip_grad_norm_(critic.parameters(), 1.0)
    copt.step()
    if update_actor:
        # As the C++ learner: the critic's weights are frozen while the actor loss is built.
        for p in critic.parameters():
            p.requires_grad_(False)
        a = actor(obs)
        if not per_agent:
            q_pi = critic(obs, a)
        else:
            acts = []
            for i in range(N):
                onehot = torch.zeros(1, N, 1).index_fill_(1, torch.tensor([i]), 1.0)
                acts.append(act * (1.0 - onehot) + a * onehot)
            q_all = critic(obs.repeat(N, 1, 1), torch.cat(acts, 0))
            q_pi = torch.stack([q_all[i * B:(i + 1) * B, i] for i in range(N)], 1)
        aloss = -masked_mean(q_pi, alive) + 1e-3 * masked_mean(a.pow(2).sum(2), alive)
        aopt.zero_grad()
        aloss.backward()
        for p in critic.parameters():
            p.requires_grad_(True)
        tnn.utils.clip_grad_norm_(actor.parameters(), 1.0)
        aopt.step()
        with torch.no_grad():
            for t, s in ((actor_t, actor), (critic_t, critic)):
                for pt, ps in zip(t.parameters(), s.parameters()):
                    pt.mul_(0.99).add_(ps, alpha=0.01)


def timeit(fn, seconds=2.0):
    fn()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(10):
            fn()
        n += 10
    return 1e3 * (time.perf_counter() - t0) / n


obs = torch.rand(B, N, D)
obs[:, :, 7] = 1.0
batch = (obs, torch.rand(B, N, A) * 2 - 1, torch.rand(B, N), obs.clone(), torch.zeros(B))
for algo in ("brnn", "maddpg"):
    actor, critic, actor_t, critic_t, per_agent = make(algo)
    aopt = torch.optim.Adam(actor.parameters(), lr=3e-4)
    copt = torch.optim.Adam(critic.parameters(), lr=1e-3)
    with torch.no_grad():
        fwd = timeit(lambda: actor(obs))
    k = [0]

    def step():
        update(actor, critic, actor_t, critic_t, aopt, copt, per_agent, batch, k[0] % (2 if algo == "brnn" else 1) == 0)
        k[0] += 1
    upd = timeit(step)
    print(f"python {algo:6s} actor forward batch {B}: {fwd:7.3f} ms   update batch {B}: {upd:7.3f} ms")
