"""A noise study on a Dask LocalCluster: the paper's problem with white noise added to the
offline outputs in numpy, three noise levels × a dozen seeds, each swept to T = 20 on a
2-worker cluster with default options (the engine estimates the noise level and decides ranks
against it), gathered into one pandas frame and summarized.

    python python/examples/noise_study.py
"""

from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster

import ddgame
from ddgame import batch

ROOT = Path(__file__).resolve().parents[2]
LEVELS = [1e-2, 3e-2, 1e-1]
SEEDS = range(12)
T_MAX = 20


def noisy(path: str, sigma: float, seed: int) -> ddgame.Problem:
    """The problem at `path` with N(0, σ²) noise on every offline output (runs in a worker)."""
    base = ddgame.load(path)
    rng = np.random.default_rng(seed)
    data = [(u, y + sigma * rng.standard_normal(y.shape)) for u, y in base.data]
    return ddgame.Problem(base.t_ini, base.players, data, base.initial, base.system)


def main() -> None:
    path = str(ROOT / "testdata" / "paper" / "problem.json")
    study = batch.Sweep(T_MAX, steps=500)
    tasks = [batch.Task(noisy, path, sigma=s, seed=k) for s in LEVELS for k in SEEDS]
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as cluster,
        Client(cluster) as client,
    ):
        frame = batch.run_dask(study, tasks, client)
    assert frame["error"].isna().all(), frame["error"].dropna().tolist()
    assert len(frame) == len(tasks) * T_MAX

    clean = ddgame.load(path).sweep(T_MAX, steps=500)
    k_clean = clean.horizons[-1].k1
    last = frame[frame.horizon == T_MAX].copy()
    k_cols = [f"k1[{r}][{c}]" for r in range(k_clean.shape[0]) for c in range(k_clean.shape[1])]
    last["gain error"] = np.linalg.norm(last[k_cols].to_numpy() - k_clean.ravel(), axis=1)
    summary = last.groupby("sigma").agg(
        problems=("seed", "count"),
        cost_1=("closed_loop_cost[0]", "median"),
        cost_2=("closed_loop_cost[1]", "median"),
        gain_error=("gain error", "median"),
    )
    print(f"{len(tasks)} noisy problems on a 2-worker LocalCluster, T = 1..{T_MAX}")
    print(f"noise-free: J~(T={T_MAX}) = {clean.horizons[-1].closed_loop_cost}")
    print(summary.to_string(float_format=lambda x: f"{x:.6g}"))
    # The gains move away from the noise-free ones as the noise grows.
    errors = summary["gain_error"].to_numpy()
    assert errors[0] < errors[-1]


if __name__ == "__main__":  # the cluster's worker processes import this file
    main()
