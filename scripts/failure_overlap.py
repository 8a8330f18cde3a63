#!/usr/bin/env python3
"""Which episodes each method of a study fails, and whether the methods fail the same ones.

Reads the per-episode files an experiment writes (OUT/eval/SCENARIO/METHOD/seedS.episodes.csv; every method
meets the same initial conditions) and prints each method's success, the episodes captured by at least one of
them (the union), and for every pair of methods the episodes both fail against the count expected if their
failures were independent (fails_a x fails_b / episodes). Counts near the expectation: the failures are not
hard starts but outcomes that move with any change of the policy (docs/results.md, hard 5v2).

    python3 scripts/failure_overlap.py OUT/eval/hard_5v2 [--methods a,b,c]
"""
import argparse
import csv
import glob
import os
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("eval_dir", help="an experiment's OUT/eval/SCENARIO directory")
    ap.add_argument("--methods", help="comma-separated method names (default: every directory)")
    a = ap.parse_args()
    names = a.methods.split(",") if a.methods else sorted(
        d for d in os.listdir(a.eval_dir) if os.path.isdir(os.path.join(a.eval_dir, d)) and d != "transfer")
    runs = {}
    for m in names:
        files = sorted(glob.glob(os.path.join(a.eval_dir, m, "*.episodes.csv")))
        if not files:
            sys.exit(f"{os.path.join(a.eval_dir, m)}: no *.episodes.csv (not a method of this study)")
        for f in files:  # one column per training seed of a learned method
            seed = os.path.basename(f).split(".")[0]
            with open(f, newline="") as fh:
                rows = list(csv.DictReader(fh))
            if not rows or "success" not in rows[0]:
                sys.exit(f"{f}: no success column")
            runs[m if len(files) == 1 else f"{m}/{seed}"] = [int(r["success"]) for r in rows]
    n = {len(v) for v in runs.values()}
    if len(n) != 1:
        sys.exit(f"{a.eval_dir}: the methods ran different episode counts {sorted(n)}")
    n = n.pop()
    width = max(len(k) for k in runs)
    for k, v in runs.items():
        print(f"{k:>{width}}  success {100 * sum(v) / n:5.1f} %  fails {n - sum(v)}")
    union = sum(max(v[i] for v in runs.values()) for i in range(n))
    print(f"captured by at least one: {union} of {n} ({100 * union / n:.1f} %)")
    print("both fail (expected if independent):")
    keys = list(runs)
    print(" " * width + "  " + " ".join(f"{k[:11]:>11}" for k in keys))
    for x in keys:
        fx = [1 - s for s in runs[x]]
        cells = []
        for y in keys:
            fy = [1 - s for s in runs[y]]
            both = sum(p * q for p, q in zip(fx, fy))
            cells.append(f"{both:4d} ({sum(fx) * sum(fy) / n:4.1f})")
        print(f"{x:>{width}}  " + " ".join(cells))


if __name__ == "__main__":
    main()
