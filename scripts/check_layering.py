#!/usr/bin/env python3
"""Folder-level include graph of src/uavpursuit: prints it and fails (exit 1) on any cycle.

Usage: scripts/check_layering.py [SRC_DIR]   (default: src/uavpursuit beside this script)
A folder may include its own files and those of folders that do not (transitively) include it back.
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"uavpursuit/([a-z_]+)/')


def graph(src):
    edges = {}
    for folder in sorted(os.listdir(src)):
        path = os.path.join(src, folder)
        if not os.path.isdir(path):
            continue
        deps = edges.setdefault(folder, {})
        for root, _, files in os.walk(path):
            for name in files:
                if not name.endswith((".h", ".cc")):
                    continue
                f = os.path.join(root, name)
                with open(f, encoding="utf-8") as fh:
                    for line in fh:
                        m = INCLUDE.match(line)
                        if m and m.group(1) != folder:
                            deps.setdefault(m.group(1), os.path.relpath(f, src))
    return edges


def find_cycle(edges):
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for d in sorted(edges.get(n, {})):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state:
                c = visit(d)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(edges):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "src", "uavpursuit")
    edges = graph(src)
    for n in sorted(edges):
        print(f"{n:8s} -> {', '.join(sorted(edges[n])) or '(nothing)'}")
    cycle = find_cycle(edges)
    if cycle:
        hops = [f"{a} -> {b} ({edges[a][b]})" for a, b in zip(cycle, cycle[1:])]
        print("include cycle: " + "; ".join(hops), file=sys.stderr)
        return 1
    print("no folder-level include cycle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
