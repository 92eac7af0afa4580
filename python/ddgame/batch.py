"""Batch studies: one study mapped over many problems, on one machine or on a Dask cluster.

A *study* says what to compute for each problem (:class:`Sweep`: Algorithm 2 over T = 1..t_max;
:class:`Solve`: Algorithm 1 for given horizons); the *problems* are :class:`ddgame.Problem`
objects, or :class:`Task` objects that build one where the study runs (a noisy copy of a problem
for one seed, a problem for one point of a parameter grid), so that only the recipe travels.
The results come back as one pandas DataFrame with one row per problem and horizon: the label
columns of the problem (a Task's parameters), ``horizon``, the gains ``k1[r][c]`` and
``l1[r]``, the costs and the diagnostics. The same call runs

- in this process: :func:`run`;
- on the process pool of this machine: :func:`run_local` (``concurrent.futures``);
- on a Dask cluster: :func:`run_dask` (``dask.distributed``: ``Client.map`` and ``gather``).

No scheduler of ddgame's own: the pools and the cluster schedule, ddgame computes.

Monte Carlo over noise seeds on a laptop, then the same on a cluster::

    import ddgame
    from ddgame import batch

    base = ddgame.load("testdata/paper/problem.json")
    tasks = [batch.Task(batch.with_output_noise, base, sigma=s, seed=k)
             for s in (1e-4, 1e-3) for k in range(100)]
    study = batch.Sweep(t_max=20, rank_abs_tol=0.05, project_initial=True)
    frame = batch.run_local(study, tasks, max_workers=2)

    from dask.distributed import Client
    client = Client("tcp://scheduler.example:8786")   # see run_dask for a real cluster
    frame = batch.run_dask(study, tasks, client)
    frame.groupby(["sigma", "horizon"])["closed_loop_cost[0]"].describe()

Each worker's engine uses a rayon thread pool of its own (one thread per core by default; set
``RAYON_NUM_THREADS=1`` in the workers' environment when they already fill the cores). Worker
processes of :func:`run_local` are started with ``spawn``: a process forked from one whose
engine already ran would inherit a thread pool without its threads.
"""

from __future__ import annotations

import functools
import itertools
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from ._errors import Error, InputError
from .problem import Problem
from .results import gain_columns, sweep_rows

__all__ = [
    "Sweep",
    "Solve",
    "Task",
    "grid",
    "with_output_noise",
    "run",
    "run_local",
    "run_dask",
    "frame",
]

Item = Union[Problem, "Task"]
Rows = List[Dict[str, Any]]


class Sweep:
    """The study ``problem.sweep(t_max, **options)``: one row per horizon T = 1..t_max with
    ``k1[r][c]``, ``l1[r]``, ``closed_loop_cost[i]``, ``spectral_radius``, ``divergent``,
    ``change``, ``selected_horizon``, ``settled_horizon``, ``initial_residual`` and, where the
    problem gives the system and x1, ``known_cost[i]``. With ``check=True`` also the data's
    ``order``, ``lag`` and ``t_limit`` (``problem.check()`` with the same data options).
    """

    def __init__(self, t_max: int, *, check: bool = False, **options: Any):
        self.t_max = t_max
        self.check = check
        self.options = options

    def __call__(self, problem: Problem) -> Rows:
        rows = sweep_rows(problem.sweep(self.t_max, **self.options))
        if self.check:
            data_keys = (
                "rank_tol",
                "rank_abs_tol",
                "initial_tol",
                "project_initial",
                "max_elements",
            )
            c = problem.check(**{k: v for k, v in self.options.items() if k in data_keys})
            for r in rows:
                r.update(order=c.order, lag=c.lag, t_limit=c.t_limit)
        return rows

    def __repr__(self) -> str:
        return f"Sweep(t_max={self.t_max}, check={self.check}, options={self.options})"


class Solve:
    """The study ``problem.solve(T, **options)`` for each T in ``horizons``: one row per
    horizon with the first-stage gains ``k1[r][c]``, ``l1[r]`` (K_1, L_1 of the T-stage game),
    the costs ``cost[i]`` (J^{i*}), ``max_condition`` and ``initial_residual``."""

    def __init__(self, horizons: Union[int, Sequence[int]], **options: Any):
        self.horizons = [horizons] if isinstance(horizons, (int, np.integer)) else list(horizons)
        self.options = options

    def __call__(self, problem: Problem) -> Rows:
        rows = []
        for T in self.horizons:
            doc = problem.solve(T, **self.options).to_dict()
            row: Dict[str, Any] = {"horizon": doc["horizon"]}
            gain_columns(row, doc["stages"][0]["k"], doc["stages"][0]["l"])
            for i, v in enumerate(doc["cost"]):
                row[f"cost[{i}]"] = math.nan if v is None else v
            row["max_condition"] = doc["max_condition"]
            row["initial_residual"] = doc["initial_residual"]
            rows.append(row)
        return rows

    def __repr__(self) -> str:
        return f"Solve(horizons={self.horizons}, options={self.options})"


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float, str, np.integer, np.floating))


class Task:
    """A problem to be built where the study runs: ``make(*args, **params)`` returns the
    :class:`ddgame.Problem`. The keyword parameters with scalar values (numbers, strings,
    bools) label the task's rows in the result frame, e.g. ``Task(with_output_noise, base,
    sigma=1e-3, seed=7)`` gives columns ``sigma`` and ``seed``. ``make`` must be importable by
    the workers (a module-level function; Dask also ships functions of ``__main__``)."""

    def __init__(self, make: Callable[..., Problem], /, *args: Any, **params: Any):
        self.make = make
        self.args = args
        self.params = params

    @property
    def labels(self) -> Dict[str, Any]:
        """The label columns: the scalar keyword parameters."""
        return {k: v for k, v in self.params.items() if _scalar(v)}

    def __call__(self) -> Problem:
        return self.make(*self.args, **self.params)

    def __repr__(self) -> str:
        name = getattr(self.make, "__name__", repr(self.make))
        return f"Task({name}, {self.labels})"


def grid(**axes: Iterable[Any]) -> List[Dict[str, Any]]:
    """The points of a parameter grid, the last axis fastest:
    ``grid(sigma=[1e-4, 1e-3], seed=range(3))`` is six dicts ``{"sigma": …, "seed": …}``."""
    names = list(axes)
    return [
        dict(zip(names, values)) for values in itertools.product(*(list(axes[n]) for n in names))
    ]


def with_output_noise(problem: Problem, sigma: float, seed: int) -> Problem:
    """A copy of ``problem`` whose offline outputs carry white Gaussian noise of standard
    deviation ``sigma`` (numpy's ``default_rng(seed)``, trajectory by trajectory); the inputs,
    costs, initial window and system stay as they are.

    Noisy data need a rank tolerance at the noise floor: pass ``rank_abs_tol`` of about
    1.5·sqrt(columns)·sigma to the study (columns: those of the Hankel matrices, about the
    number of samples), or keep the noise tiny. The noise-free initial window then lies a little
    off the behavior of the noisy data: pass ``project_initial=True`` (or an ``initial_tol`` at
    the noise level).
    """
    rng = np.random.default_rng(seed)
    data = []
    for u, y in problem.data:
        noisy = np.asfortranarray(y + sigma * rng.standard_normal(y.shape))
        data.append((u, noisy))
    return Problem(problem.t_ini, problem.players, data, problem.initial, problem.system)


def _label(k: int, item: Item, labels: Optional[Sequence[Dict[str, Any]]]) -> Dict[str, Any]:
    out: Dict[str, Any] = {"problem": k}
    if isinstance(item, Task):
        out.update(item.labels)
    if labels is not None:
        out.update(labels[k])
    return out


def _run_one(
    study: Callable[[Problem], Rows], item: Item, label: Dict[str, Any], errors: str
) -> Rows:
    """One problem of a study: its rows, each with the problem's labels first."""
    try:
        problem = item() if isinstance(item, Task) else item
        rows = study(problem)
    except Error as e:
        if errors == "raise":
            raise
        return [{**label, "error": str(e), "error_kind": e.kind}]
    return [{**label, **r, "error": None} for r in rows]


def frame(results: Iterable[Rows]) -> Any:
    """The rows of every problem, in order, as one pandas DataFrame."""
    import pandas as pd

    rows = [r for rows in results for r in rows]
    return pd.DataFrame(rows)


def _prepare(
    problems: Iterable[Item], labels: Optional[Sequence[Dict[str, Any]]], errors: str
) -> List[Item]:
    items = list(problems)
    if errors not in ("record", "raise"):
        raise InputError(f'errors: "{errors}" is neither "record" nor "raise"')
    if labels is not None and len(labels) != len(items):
        raise InputError(f"labels: {len(labels)} given for {len(items)} problems")
    for k, item in enumerate(items):
        if not isinstance(item, (Problem, Task)):
            raise InputError(f"problems[{k}]: expected a ddgame.Problem or a ddgame.batch.Task")
    return items


def run(
    study: Callable[[Problem], Rows],
    problems: Iterable[Item],
    *,
    labels: Optional[Sequence[Dict[str, Any]]] = None,
    errors: str = "record",
) -> Any:
    """The study on every problem in this process, one after the other: the reference that
    :func:`run_local` and :func:`run_dask` match row for row.

    ``labels`` (one dict per problem) adds label columns beside ``problem`` (the index) and a
    Task's parameters. ``errors="record"`` turns a problem's :class:`ddgame.Error` into one row
    with ``error`` and ``error_kind`` (the other rows have ``error`` None); ``"raise"`` raises it.
    """
    items = _prepare(problems, labels, errors)
    return frame(
        _run_one(study, item, _label(k, item, labels), errors) for k, item in enumerate(items)
    )


def run_local(
    study: Callable[[Problem], Rows],
    problems: Iterable[Item],
    *,
    labels: Optional[Sequence[Dict[str, Any]]] = None,
    errors: str = "record",
    max_workers: Optional[int] = None,
    chunksize: int = 1,
) -> Any:
    """The study on the process pool of this machine (``concurrent.futures.ProcessPoolExecutor``
    with ``max_workers`` processes, started with ``spawn``): the same frame as :func:`run`.
    Problems and studies travel to the workers by pickle; a Task's ``make`` must be importable
    there (a module-level function). Arguments as :func:`run`; ``chunksize`` problems go to a
    worker at a time."""
    items = _prepare(problems, labels, errors)
    ctx = multiprocessing.get_context("spawn")
    one = functools.partial(_run_one, study, errors=errors)
    with ProcessPoolExecutor(max_workers=max_workers, mp_context=ctx) as pool:
        results = list(
            pool.map(
                one,
                items,
                [_label(k, item, labels) for k, item in enumerate(items)],
                chunksize=chunksize,
            )
        )
    return frame(results)


def run_dask(
    study: Callable[[Problem], Rows],
    problems: Iterable[Item],
    client: Any,
    *,
    labels: Optional[Sequence[Dict[str, Any]]] = None,
    errors: str = "record",
) -> Any:
    """The study on a Dask cluster: one task per problem with ``client.map``, the rows gathered
    in order (the same frame as :func:`run`).

    ``client`` is a ``dask.distributed.Client``. On one machine::

        from dask.distributed import Client, LocalCluster
        with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
            frame = ddgame.batch.run_dask(study, tasks, client)

    On a real cluster, start a scheduler and workers (``dask scheduler`` on one host, ``dask
    worker tcp://SCHEDULER:8786 --nworkers 1 --nthreads 1`` on each node, or dask-jobqueue on
    SLURM/PBS, or dask-kubernetes), with ddgame installed in every worker's environment (``pip
    install ./python`` from the repository, the same version as the client's), then connect::

        client = Client("tcp://SCHEDULER:8786")
        frame = ddgame.batch.run_dask(study, tasks, client)

    Prefer :class:`Task` over ready problems for large studies: each task then ships its recipe
    (the base problem once per task, or a path to a problem file that every worker can read)
    instead of data built on the client. A worker's engine fills its cores with rayon threads;
    with several worker processes per node give each ``RAYON_NUM_THREADS`` = cores / processes.
    Arguments as :func:`run`; a problem's failure is recorded (or raised) as there.
    """
    items = _prepare(problems, labels, errors)
    one = functools.partial(_run_one, study, errors=errors)
    futures = client.map(
        one,
        items,
        [_label(k, item, labels) for k, item in enumerate(items)],
        pure=False,
    )
    return frame(client.gather(futures))
