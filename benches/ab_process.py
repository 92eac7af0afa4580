#!/usr/bin/env python3
"""Whole-process A/B of `ddgame` binaries: paired, alternating runs of the same sweep.

Usage: benches/ab_process.py ROUNDS T_MAX BINARY[:VAR=VALUE...] BINARY[:VAR=VALUE...] ...

Each round runs every binary once, in a random order, on
`sweep testdata/paper/problem.json --t-max T_MAX --method backward --quiet`; VAR=VALUE pairs set
environment variables for that binary only; paths are absolute or relative to the repository
root. Prints per binary the fastest, first-quartile and
median wall time, and the median over rounds of its time divided by the first binary's in the
same round (the paired ratio, which the machine's drift between rounds does not move).
"""
import os
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def parse(spec):
    exe, *pairs = spec.split(":")
    env = dict(os.environ)
    for kv in pairs:
        k, v = kv.split("=", 1)
        env[k] = v
    return exe, env


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    rounds, t_max, specs = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
    configs = [parse(s) for s in specs]
    args = ["sweep", "testdata/paper/problem.json", "--t-max", t_max, "--method", "backward", "--quiet"]
    times = [[] for _ in configs]
    for _ in range(rounds):
        order = list(range(len(configs)))
        random.shuffle(order)
        for i in order:
            exe, env = configs[i]
            t = time.perf_counter()
            subprocess.run([exe] + args, stdout=subprocess.DEVNULL, env=env, cwd=ROOT, check=True)
            times[i].append(time.perf_counter() - t)
    for spec, ts in zip(specs, times):
        v = sorted(ts)
        paired = statistics.median(a / b for a, b in zip(ts, times[0]))
        print(f"{spec:<40} fastest {v[0] * 1e3:6.2f}  p25 {v[len(v) // 4] * 1e3:6.2f}  "
              f"median {v[len(v) // 2] * 1e3:6.2f} ms  paired ratio {paired:.3f}")


if __name__ == "__main__":
    main()
