#!/usr/bin/env python3
"""Paired comparison of two sets of evaluation runs on the same episodes (common random numbers).

Usage: scripts/paired_compare.py A_GLOB B_GLOB [--label-a A] [--label-b B]

Each glob names `episodes.csv` files written by `uavpursuit experiment` (DIR/eval/SCENARIO/METHOD/seedK.episodes.csv).
Files are paired in sorted order (seed1 with seed1, ...); within a pair,
episodes are matched by their `seed` column, so both sides must have been evaluated with the same eval seed.
Prints, pooled over the pairs: success of each side, the episodes both captured, the mean paired capture-time
difference B - A with a 95 % t interval, and a two-sided sign test on those differences.
Standard library only (no numpy), so it runs wherever python3 does.
"""
import csv
import glob
import math
import sys


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "seed" not in rows[0] or "success" not in rows[0]:
        sys.exit(f"{path}: not an episodes.csv (needs columns seed, success, capture_time_s)")
    return {r["seed"]: r for r in rows}


def t95(df):
    # Two-sided 95 % Student t quantiles; normal beyond 120 degrees of freedom.
    table = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
             10: 2.228, 15: 2.131, 20: 2.086, 30: 2.042, 60: 2.000, 120: 1.980}
    if df >= 120:
        return 1.96
    keys = sorted(k for k in table if k <= df)
    return table[keys[-1]]


def sign_test_p(pos, neg):
    n = pos + neg
    if n == 0:
        return 1.0
    k = min(pos, neg)
    # Two-sided exact binomial(n, 1/2) tail, in log space for large n.
    logs = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) - n * math.log(2) for i in range(k + 1)]
    m = max(logs)
    tail = math.exp(m) * sum(math.exp(v - m) for v in logs)
    return min(1.0, 2 * tail)


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    labels = {"a": "A", "b": "B"}
    for i, a in enumerate(argv):
        if a in ("--label-a", "--label-b") and i + 1 < len(argv):
            labels[a[-1]] = argv[i + 1]
            args.remove(argv[i + 1])
    if len(args) != 2:
        sys.exit(__doc__)
    fa, fb = sorted(glob.glob(args[0])), sorted(glob.glob(args[1]))
    if not fa or len(fa) != len(fb):
        sys.exit(f"need the same non-zero number of files on both sides: {len(fa)} vs {len(fb)}")
    succ_a = succ_b = n_ep = 0
    diffs = []
    for pa, pb in zip(fa, fb):
        a, b = load(pa), load(pb)
        if set(a) != set(b):
            sys.exit(f"{pa} and {pb}: different episode seeds (not evaluated on the same episodes)")
        for s, ra in a.items():
            rb = b[s]
            n_ep += 1
            succ_a += int(ra["success"])
            succ_b += int(rb["success"])
            if ra["success"] == "1" and rb["success"] == "1":
                diffs.append(float(rb["capture_time_s"]) - float(ra["capture_time_s"]))
    n = len(diffs)
    mean = sum(diffs) / n if n else float("nan")
    sd = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1)) if n > 1 else float("nan")
    half = t95(n - 1) * sd / math.sqrt(n) if n > 1 else float("nan")
    pos, neg = sum(d > 0 for d in diffs), sum(d < 0 for d in diffs)
    print(f"pairs of runs: {len(fa)}, episodes: {n_ep}")
    print(f"success {labels['a']}: {100.0 * succ_a / n_ep:.1f} %   {labels['b']}: {100.0 * succ_b / n_ep:.1f} %")
    print(f"capture time {labels['b']} - {labels['a']} over {n} episodes both captured: {mean:+.2f} s "
          f"[{mean - half:+.2f}, {mean + half:+.2f}] (95 % t), {labels['b']} faster in {neg}, slower in {pos}, "
          f"sign test p = {sign_test_p(pos, neg):.2g}")


if __name__ == "__main__":
    main(sys.argv[1:])
