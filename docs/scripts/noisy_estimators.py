#!/usr/bin/env python3
"""Gain error and ε-Nash gap against the noise level, per estimator: docs/figures/noisy-estimators.svg.

For each σ, estimator and seed: `ddgame simulate` the paper's system (2000 samples, the
command of `just testdata` with `--output-noise σ`), `ddgame sweep --t-max 50 --estimator E`,
and read at T = 50
  * the gain error ‖K_1(50) − K_1^exact(50)‖_F / ‖K_1^exact(50)‖_F against the same record
    without noise, and
  * the relative ε-Nash gap on the true system, max_i (best deviation's saving) / |J^i|
    (`true_system.horizons[49].relative_regret`).
The figure shows the median over the seeds with the range as a band; the numbers are also
written as CSV beside it. Needs numpy and matplotlib; run from the repository root:

    cargo build --release -p ddgame-cli
    python3 docs/scripts/noisy_estimators.py [--seeds 5] [--samples 2000]
"""

import argparse
import csv
import json
import os
import subprocess
import tempfile

import numpy as np

ESTIMATORS = ["cut", "ls", "bcls", "iv", "ident"]
SIGMAS = [1e-3, 3e-3, 1e-2, 3e-2, 1e-1]


def run(binary, *args):
    out = subprocess.run([binary, *args], check=True, capture_output=True, text=True)
    return out.stdout


def simulate(binary, path, samples, seed, sigma):
    run(binary, "simulate", "testdata/paper/system.json", "--lengths", str(samples),
        "--seed", str(seed), "--range", "5", "--initial-state=-1,-1,-1",
        "--keep-initial-inputs", "--output-noise", repr(sigma), "-o", path)


def last_horizon(binary, path, estimator):
    doc = json.loads(run(binary, "sweep", path, "--t-max", "50", "--estimator", estimator))
    k = np.array(doc["horizons"][-1]["k1"])
    gap = max(doc["true_system"]["horizons"][-1]["relative_regret"])
    return k, gap


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", default="target/release/ddgame")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--out", default="docs/figures/noisy-estimators")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        clean, noisy = os.path.join(tmp, "clean.json"), os.path.join(tmp, "noisy.json")
        for seed in range(1, a.seeds + 1):
            simulate(a.binary, clean, a.samples, seed, 0.0)
            exact, _ = last_horizon(a.binary, clean, "cut")
            for sigma in SIGMAS:
                simulate(a.binary, noisy, a.samples, seed, sigma)
                for e in ESTIMATORS:
                    k, gap = last_horizon(a.binary, noisy, e)
                    err = np.linalg.norm(k - exact) / np.linalg.norm(exact)
                    rows.append({"sigma": sigma, "estimator": e, "seed": seed,
                                 "gain_error": err, "relative_gap": gap})
    with open(a.out + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, a.out + ".svg", a.samples)


def plot(rows, path, samples):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for key, ax, label in [("gain_error", axes[0], "relative gain error of K₁(50)"),
                           ("relative_gap", axes[1], "relative ε-Nash gap on the true system")]:
        for e in ESTIMATORS:
            stats = []
            for s in SIGMAS:
                v = [r[key] for r in rows if r["estimator"] == e and r["sigma"] == s]
                stats.append((np.median(v), min(v), max(v)))
            med, lo, hi = map(np.array, zip(*stats))
            ax.plot(SIGMAS, med, marker="o", label=e)
            ax.fill_between(SIGMAS, lo, hi, alpha=0.15)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("σ (relative to the RMS of the clean outputs)")
        ax.set_title(label, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
    axes[0].legend(title="--estimator")
    fig.suptitle(f"The paper's system, {samples} noisy samples, sweep --t-max 50 "
                 "(median and range over the seeds)", fontsize=10)
    fig.savefig(path)


if __name__ == "__main__":
    main()
