"""ddgame: feedback Nash equilibria of N-player linear-quadratic games with unknown dynamics,
straight from input/output data (Huang, Yang, Cao, Mei), on ddgame's Rust engine.

The package mirrors the ``ddgame`` command line: a :class:`Problem` is a problem file (read with
:func:`load`, or built in code from numpy arrays and pandas DataFrames), its methods are the
commands (``check``, ``solve``, ``known``, ``sweep``, ``play``, ``simulate``, ``report``) with
the command line's options as keyword arguments of the same names, and each result's attributes
are the keys of the JSON document the command prints (``to_dict()`` is that document, number for
number). Failures raise :class:`InputError` (the command line's exit status 2) or
:class:`NumericalError` (exit status 1) with the command line's messages.

>>> import ddgame
>>> problem = ddgame.load("testdata/paper/problem.json")
>>> eq = problem.solve(50)
>>> eq.stages[0].k          # K^{1*} and K^{2*} of the 50-stage game, one row per player
>>> sweep = problem.sweep(50)
>>> ddgame.plot.gains(sweep)  # the paper's Figure 1 (needs matplotlib)

Every computation runs in the engine with the interpreter's lock released, so threads run
solves side by side; :mod:`ddgame.batch` maps studies over process pools and Dask clusters.
"""

from __future__ import annotations

from . import _ddgame, results
from ._errors import Error, InputError, NumericalError
from .problem import Player, Problem, System, load, simulate
from .results import *  # noqa: F403 - the result classes, listed in results.__all__

__version__: str = _ddgame.__version__

__all__ = [  # noqa: F405 - batch and plot load on first use (__getattr__)
    "Error",
    "InputError",
    "NumericalError",
    "Player",
    "Problem",
    "System",
    "load",
    "simulate",
    "batch",
    "plot",
]
__all__ += results.__all__


def __getattr__(name: str):  # the optional-dependency modules, imported on first use
    if name in ("plot", "batch"):
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
