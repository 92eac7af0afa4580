"""Batch studies: the process pool and a 2-worker Dask LocalCluster give the serial results, row
for row; among them the issue's 200-problem noise study."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from conftest import paper_simulation

import ddgame
from ddgame import batch

pd = pytest.importorskip("pandas")

SIGMA = 1e-3


@pytest.fixture(scope="module")
def small():
    """The paper's system with 200 samples: a problem small enough for studies of hundreds."""
    return paper_simulation(200)


def noise_tol(problem: ddgame.Problem, sigma: float) -> float:
    """The rank tolerance at the noise floor: about 1.5·sqrt(columns)·σ."""
    columns = sum(u.shape[0] for u, _ in problem.data)
    return 1.5 * math.sqrt(columns) * sigma


def equal_frames(a, b):
    pd.testing.assert_frame_equal(
        a.reset_index(drop=True), b.reset_index(drop=True), check_exact=True
    )


def test_grid_is_the_cartesian_product():
    g = batch.grid(sigma=[1e-4, 1e-3], seed=range(3))
    assert (
        len(g) == 6 and g[0] == {"sigma": 1e-4, "seed": 0} and g[-1] == {"sigma": 1e-3, "seed": 2}
    )


def test_noise_is_added_to_the_outputs_only(small):
    noisy = batch.with_output_noise(small, 0.1, seed=5)
    (u0, y0), (u1, y1) = small.data[0], noisy.data[0]
    assert u1 is u0
    assert 0.05 < np.std(y1 - y0) < 0.2
    again = batch.with_output_noise(small, 0.1, seed=5)
    np.testing.assert_array_equal(again.data[0][1], y1)


def test_a_sweep_study_serially(small):
    tasks = [
        batch.Task(batch.with_output_noise, small, sigma=s, seed=k)
        for s in (1e-5, 1e-4)
        for k in range(2)
    ]
    study = batch.Sweep(
        8, steps=100, check=True, rank_abs_tol=noise_tol(small, 1e-4), project_initial=True
    )
    frame = batch.run(study, tasks)
    assert len(frame) == 4 * 8
    assert list(frame.columns[:4]) == ["problem", "sigma", "seed", "horizon"]
    assert frame["error"].isna().all()
    assert (frame["order"] == 3).all()
    one = small.sweep(8, steps=100, rank_abs_tol=noise_tol(small, 1e-4), project_initial=True)
    assert frame.loc[frame.problem == 0, "closed_loop_cost[1]"].iloc[-1] == pytest.approx(
        one.horizons[-1].closed_loop_cost[1], rel=1e-3
    )


def test_a_solve_study_and_labels(paper):
    frame = batch.run(batch.Solve([10, 50]), [paper], labels=[{"name": "paper"}])
    assert list(frame["horizon"]) == [10, 50]
    assert frame.loc[1, "k1[0][2]"] == paper.solve(50).stages[0].k[0, 2]
    assert frame.loc[1, "cost[1]"] == paper.solve(50).cost[1]
    assert (frame["name"] == "paper").all()


def test_failures_are_recorded_or_raised(small):
    study = batch.Sweep(500)
    frame = batch.run(study, [small])
    assert len(frame) == 1 and frame.loc[0, "error_kind"] == "input"
    assert frame.loc[0, "error"].startswith("--t-max 500:")
    with pytest.raises(ddgame.InputError):
        batch.run(study, [small], errors="raise")
    with pytest.raises(ddgame.InputError, match=r"^problems\[0\]: expected"):
        batch.run(study, ["not a problem"])


def test_the_process_pool_matches_the_serial_run(small):
    tasks = [batch.Task(batch.with_output_noise, small, sigma=SIGMA, seed=k) for k in range(6)]
    study = batch.Sweep(6, steps=100, rank_abs_tol=noise_tol(small, SIGMA), project_initial=True)
    serial = batch.run(study, tasks)
    pooled = batch.run_local(study, tasks, max_workers=2, chunksize=2)
    equal_frames(pooled, serial)


def test_dask_matches_the_serial_run(cluster, small, paper):
    items = [paper] + [
        batch.Task(batch.with_output_noise, small, sigma=SIGMA, seed=k) for k in range(4)
    ]
    study = batch.Sweep(6, steps=100, rank_abs_tol=noise_tol(small, SIGMA), project_initial=True)
    equal_frames(batch.run_dask(study, items, cluster), batch.run(study, items))


def test_a_200_problem_noise_study_on_a_2_worker_local_cluster(cluster, small):
    """The issue's must-show: 200 noisy problems (noise added to the outputs in numpy) on a
    2-worker LocalCluster finish and match the serial results."""
    assert len(cluster.scheduler_info()["workers"]) == 2
    tasks = [batch.Task(batch.with_output_noise, small, sigma=SIGMA, seed=k) for k in range(200)]
    study = batch.Sweep(10, steps=200, rank_abs_tol=noise_tol(small, SIGMA), project_initial=True)
    t0 = time.perf_counter()
    distributed = batch.run_dask(study, tasks, cluster)
    t1 = time.perf_counter()
    serial = batch.run(study, tasks)
    t2 = time.perf_counter()
    assert len(distributed) == 200 * 10
    assert distributed["error"].isna().all(), distributed["error"].dropna().iloc[0]
    assert sorted(set(distributed["seed"])) == list(range(200))
    equal_frames(distributed, serial)
    # The noisy games stay near the noise-free one at T = 10.
    clean = small.sweep(10, steps=200).horizons[-1].closed_loop_cost
    last = distributed[distributed.horizon == 10]
    np.testing.assert_allclose(last["closed_loop_cost[0]"].median(), clean[0], rtol=0.05)
    print(f"200 problems: {t1 - t0:.1f} s on the cluster, {t2 - t1:.1f} s serially")
