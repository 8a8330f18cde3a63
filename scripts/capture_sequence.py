#!/usr/bin/env python3
"""How a team shares its evaders: first and second capture times and where the pursuers are before the first.

For every recorded episode with two or more evaders: the time of the first capture, of the second and the gap
between them; and `--before` seconds before the first capture (the recorded decision at or before that time),
how many active pursuers are nearer the evader that survives the first capture than the one captured, and how
far the nearest of them is from it. A team that splits keeps pursuers on the second evader while the first is
being caught; one that converges on one evader at a time has few there and a long gap.

Input: trajectory CSVs written by `uavpursuit eval --record F --record-episodes K` (columns episode, t_s, uav,
role, x_m, y_m, z_m, status). Stdlib only.

  build/uavpursuit eval --scenario scenarios/5v2.yaml --policy models/5v2/brnn/policy.pt --episodes 300 \\
      --seed 777 --record /tmp/a.csv --record-episodes 300
  scripts/capture_sequence.py shipped=/tmp/a.csv other=/tmp/b.csv
"""
import argparse
import collections
import csv
import math
import statistics
import sys


def load(path):
    """episode -> sorted list of (t, {uav: (x, y, z, role, status)})."""
    frames = collections.defaultdict(dict)
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        need = {"episode", "t_s", "uav", "role", "x_m", "y_m", "z_m", "status"}
        if reader.fieldnames is None or not need <= set(reader.fieldnames):
            sys.exit(f"{path}: not a trajectory CSV of `uavpursuit eval --record` (needs columns {sorted(need)})")
        for r in reader:
            key = (int(r["episode"]), float(r["t_s"]))
            frames[key][r["uav"]] = (float(r["x_m"]), float(r["y_m"]), float(r["z_m"]), r["role"], r["status"])
    episodes = collections.defaultdict(list)
    for (e, t), uavs in frames.items():
        episodes[e].append((t, uavs))
    for e in episodes:
        episodes[e].sort(key=lambda x: x[0])
    return episodes


def analyse(episodes, before_s):
    first, second, gap, nearer, nearest_m = [], [], [], [], []
    for frames in episodes.values():
        captured = {}  # evader -> first time seen not active
        for t, uavs in frames:
            for u, v in uavs.items():
                if v[3] == "evader" and v[4] != "active" and u not in captured:
                    captured[u] = t
        if not captured:
            continue
        order = sorted(captured.items(), key=lambda x: x[1])
        t1, caught = order[0][1], order[0][0]
        first.append(t1)
        if len(order) >= 2:
            second.append(order[1][1])
            gap.append(order[1][1] - t1)
        earlier = [fr for fr in frames if fr[0] <= t1 - before_s] or frames[:1]
        uavs = earlier[-1][1]
        others = [u for u, v in uavs.items() if v[3] == "evader" and u != caught and v[4] == "active"]
        pursuers = [v for v in uavs.values() if v[3] == "pursuer" and v[4] == "active"]
        if not others or not pursuers or caught not in uavs:
            continue
        o, c = uavs[others[0]], uavs[caught]
        d = lambda a, b: math.dist(a[:3], b[:3])
        nearer.append(sum(1 for p in pursuers if d(p, o) < d(p, c)))
        nearest_m.append(min(d(p, o) for p in pursuers))
    return first, second, gap, nearer, nearest_m


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", metavar="NAME=CSV")
    ap.add_argument("--before", type=float, default=5.0, help="seconds before the first capture (default 5)")
    args = ap.parse_args()
    mean = lambda v: statistics.fmean(v) if v else float("nan")
    print(f"{'run':<24} {'episodes':>8} {'1st capture s':>13} {'2nd capture s':>13} {'gap s':>7} "
          f"{'pursuers nearer the other':>26} {'nearest to it m':>16}")
    for spec in args.runs:
        if "=" not in spec:
            sys.exit(f"{spec}: expected NAME=CSV")
        name, path = spec.split("=", 1)
        first, second, gap, nearer, nearest_m = analyse(load(path), args.before)
        print(f"{name:<24} {len(first):>8} {mean(first):>13.1f} {mean(second):>13.1f} {mean(gap):>7.1f} "
              f"{mean(nearer):>26.2f} {mean(nearest_m):>16.0f}")


if __name__ == "__main__":
    main()
