#!/usr/bin/env python3
"""Straight-line intercept bound on capture time, from recorded trajectories.

For every recorded episode and every evader, the bound is the earliest recorded time t at which some pursuer,
flying a straight line from its initial position at full acceleration (n_x,max * g along the path, from its
initial speed up to v_max, no turn, no climb cost), could be within the capture radius of the evader's
*recorded* position at t. No pursuer policy can capture that evader path earlier, so the ratio
capture time / bound measures how much of a method's capture time is kinematic and how much is slack a better
policy could remove (against the same evader path; a different policy also changes how the evader flees).
The episode's bound is the largest over its evaders (capture time = the last capture).

Input: trajectory CSVs written by `uavpursuit eval --record F --record-episodes K` (header
episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status), evaluated on the same --seed so episode i is the same
initial condition in every file. Stdlib only.

  build/uavpursuit eval --scenario scenarios/3v1_triangle.yaml --episodes 400 --seed 777 \
      --record /tmp/tri_heur.csv --record-episodes 400
  build/uavpursuit eval --scenario scenarios/3v1_triangle.yaml --policy models/3v1_triangle_brnn/policy.pt \
      --episodes 400 --seed 777 --record /tmp/tri_brnn.csv --record-episodes 400
  scripts/intercept_bound.py heuristic=/tmp/tri_heur.csv brnn=/tmp/tri_brnn.csv
"""
import argparse
import collections
import csv
import math
import statistics
import sys

G_MPS2 = 9.80665


def reach_m(v0_mps, t_s, accel_mps2, vmax_mps):
    """Farthest distance flown in t_s from speed v0 with constant acceleration capped at vmax."""
    if accel_mps2 <= 0 or v0_mps >= vmax_mps:
        return min(v0_mps, vmax_mps) * t_s
    t_acc = (vmax_mps - v0_mps) / accel_mps2
    if t_s <= t_acc:
        return v0_mps * t_s + 0.5 * accel_mps2 * t_s * t_s
    return v0_mps * t_acc + 0.5 * accel_mps2 * t_acc * t_acc + vmax_mps * (t_s - t_acc)


def load(path):
    """episode -> sorted list of (t, {uav: row})."""
    eps = collections.defaultdict(lambda: collections.defaultdict(dict))
    need = ["episode", "t_s", "uav", "role", "x_m", "y_m", "z_m", "v_mps", "status"]
    try:
        f = open(path, newline="")
    except OSError as e:
        sys.exit(f"{path}: cannot open ({e.strerror})")
    with f:
        reader = csv.DictReader(f)
        if (reader.fieldnames or [])[:len(need)] != need:  # later versions add columns after these
            sys.exit(f"{path}: header must start with {','.join(need)} (a trajectory CSV of `uavpursuit eval --record`)")
        for line, r in enumerate(reader, start=2):
            try:
                eps[int(r["episode"])][float(r["t_s"])][r["uav"]] = r
            except ValueError as e:
                sys.exit(f"{path}:{line}: {e}")
    return {e: sorted(byt.items()) for e, byt in eps.items()}


def pos(r):
    return (float(r["x_m"]), float(r["y_m"]), float(r["z_m"]))


def episode_stats(frames, args):
    """(success, capture_time_s, bound_s) of one recorded episode."""
    t0, first = frames[0]
    pursuers = [(pos(r), float(r["v_mps"])) for r in first.values() if r["role"] == "pursuer"]
    evaders = sorted(u for u, r in first.items() if r["role"] == "evader")
    accel = args.nx_max * G_MPS2
    bound = 0.0
    success = True
    for ev in evaders:
        tb = None
        captured = False
        for t, rows in frames:
            r = rows.get(ev)
            if r is None:
                break
            pe = pos(r)
            if tb is None and any(math.dist(pe, p) - args.capture_radius_m <= reach_m(v, t - t0, accel, args.vmax_mps)
                                  for p, v in pursuers):
                tb = t - t0
            if r["status"] == "captured":
                captured = True
                break
            if r["status"] != "active":
                break
        success = success and captured
        # Captured with no pursuer in reach yet: the recorded capture beat the model (caught by the caller).
        bound = max(bound, tb if tb is not None else (math.inf if captured else frames[-1][0] - t0))
    return success, frames[-1][0] - t0, bound


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("runs", nargs="+", metavar="LABEL=CSV", help="trajectory CSVs of the same episodes")
    ap.add_argument("--vmax-mps", type=float, default=100.0, help="pursuer max speed (shipped scenarios: 100)")
    ap.add_argument("--nx-max", type=float, default=0.6, help="pursuer max longitudinal load factor (0.6)")
    ap.add_argument("--capture-radius-m", type=float, default=60.0, help="capture radius (60)")
    ap.add_argument("--tolerance-s", type=float, default=0.3,
                    help="slack for the recording interval in the capture >= bound check (0.3)")
    args = ap.parse_args()
    runs = {}
    for spec in args.runs:
        label, sep, path = spec.partition("=")
        if not sep or not label or not path:
            sys.exit(f"argument '{spec}': expected LABEL=CSV")
        runs[label] = {e: episode_stats(fr, args) for e, fr in load(path).items()}
        # A capture earlier than the bound means the recorded pursuers outflew v_max / n_x,max (wrong flags or a
        # broken model): the bound would be meaningless. Recording samples every decision, so allow one interval.
        bad = [e for e, (ok, t, b) in runs[label].items() if ok and t < b - args.tolerance_s]
        if bad:
            sys.exit(f"{path}: episode {bad[0]} captured at {runs[label][bad[0]][1]:.2f} s, before its bound "
                     f"{runs[label][bad[0]][2]:.2f} s ({len(bad)} episodes): check --vmax-mps/--nx-max/--capture-radius-m")
    common = set.intersection(*(set(r) for r in runs.values()))
    if not common:
        sys.exit("the files share no episode numbers")
    both = sorted(e for e in common if all(r[e][0] for r in runs.values()))
    print(f"{len(common)} common episodes; {len(both)} captured by every method "
          f"(v_max {args.vmax_mps:g} m/s, n_x,max {args.nx_max:g}, capture radius {args.capture_radius_m:g} m)")
    print(f"{'method':<12} {'success %':>9} {'capture s':>9} {'bound s':>8} {'ratio':>6}   "
          f"{'paired capture s':>16} {'paired bound s':>14}")
    for label, r in runs.items():
        succ = [e for e in common if r[e][0]]
        cap = statistics.mean(r[e][1] for e in succ) if succ else float("nan")
        bnd = statistics.mean(r[e][2] for e in succ) if succ else float("nan")
        ratio = statistics.mean(r[e][1] / max(r[e][2], 1e-9) for e in succ) if succ else float("nan")
        pc = statistics.mean(r[e][1] for e in both) if both else float("nan")
        pb = statistics.mean(r[e][2] for e in both) if both else float("nan")
        print(f"{label:<12} {100 * len(succ) / len(common):9.1f} {cap:9.2f} {bnd:8.2f} {ratio:6.3f}   "
              f"{pc:16.2f} {pb:14.2f}")


if __name__ == "__main__":
    main()
