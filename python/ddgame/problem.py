"""The problem: a game with unknown dynamics, its offline data and its initial window.

A :class:`Problem` is what a problem file describes (see docs/problem-file.md), built in code from
numpy arrays or pandas DataFrames, or read with :func:`ddgame.load`. Its methods are the commands
of the ``ddgame`` command line, with the command line's options as keyword arguments of the same
names (``--rank-abs-tol`` is ``rank_abs_tol``).

**Arrays are not copied where the layout allows.** A float64 array whose memory is column-major
contiguous (Fortran order, or a single column) is read in place by the engine for the offline
data; any other array (C order, strided views, integer or float32 dtypes) is copied once, straight
into column-major order. The problem keeps the arrays it reads alive. Do not mutate an array
given to a problem while one of its methods runs (the engine reads it without the interpreter's
lock); to change the data, build a new problem.
"""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _ddgame
from ._errors import InputError
from .results import (
    CheckResult,
    KnownInfiniteResult,
    KnownResult,
    PlayersMeta,
    PlayResult,
    ReportResult,
    SolveResult,
    SweepResult,
    VerifyResult,
    wrap,
)

__all__ = ["Player", "System", "Problem", "load", "simulate"]

ArrayLike = Any
PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True, eq=False)
class Player:
    """One player of the game: J^i = ½ Σ_t δ_i^{t−1} [(y_t − l^i_t)ᵀ Q^i (y_t − l^i_t) +
    Σ_j (u^j_t)ᵀ R^{ij} u^j_t], the fields of ``players[i]`` in the problem file.

    - ``inputs``: m_i, the number of inputs the player controls;
    - ``q``: Q^i, p × p, symmetric positive semidefinite;
    - ``r``: R^{ij} for every player j, each m_j × m_j, symmetric; R^{ii} positive definite;
    - ``discount``: δ_i ∈ (0, 1];
    - ``reference``: l^i, one p-vector, or a 2-D array with one p-vector per stage (row t − 1);
    - ``name``: a label for reports and plots (default ``player i``).

    A dict with the same keys may stand for a Player wherever one is accepted.
    """

    inputs: int
    q: ArrayLike
    r: Sequence[ArrayLike]
    discount: float
    reference: ArrayLike
    name: Optional[str] = None


@dataclass(frozen=True, eq=False)
class System:
    """The known system x_{t+1} = A x_t + B u_t, y_t = C x_t + D u_t (for ``known``,
    ``simulate`` and the sweep's ``known_cost``), and x_1, the state matched with the initial
    window (optional). A dict with keys ``a``, ``b``, ``c``, ``d``, ``x1`` may stand for it."""

    a: ArrayLike
    b: ArrayLike
    c: ArrayLike
    d: ArrayLike
    x1: Optional[ArrayLike] = None


def _is_frame(x: Any) -> bool:
    pd = sys.modules.get("pandas")
    return pd is not None and isinstance(x, pd.DataFrame)


def _frame_array(x: Any) -> Any:
    """A DataFrame's values (all columns, in order); anything else as it is."""
    return x.to_numpy() if _is_frame(x) else x


def _names(columns: Sequence[Any]) -> str:
    shown = ", ".join(f'"{c}"' for c in list(columns)[:12])
    return shown + (f", … ({len(columns)} in all)" if len(columns) > 12 else "")


def _select(field: str, frame: Any, spec: Any, key: str) -> np.ndarray:
    """The columns `spec` of a DataFrame: header names, a half-open 0-based range
    [start, end] of positions, or an explicit list of positions ``{"indices": [4, 0]}``, as the
    problem file's ``u_columns``/``y_columns``."""
    where = f"{field}.{key}"
    if spec is None:
        raise InputError(
            f"{where}: a DataFrame needs {key} (column names, a range [start, end], or "
            '{"indices": [...]})'
        )
    width = frame.shape[1]
    if isinstance(spec, dict):
        if set(spec) != {"indices"}:
            raise InputError(f'{where}: a dict selection has the one key "indices"')
        indices = list(spec["indices"])
        for k in indices:
            if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 0:
                raise InputError(f"{where}: index {k!r} is not a 0-based column position")
            if k >= width:
                raise InputError(
                    f"{where} names column {k}, past the last column: the DataFrame has "
                    f"{width} columns (0-based 0..{max(width - 1, 0)})"
                )
        return frame.iloc[:, indices].to_numpy()
    if isinstance(spec, str):
        spec = [spec]
    spec = list(spec)
    if len(spec) == 2 and all(
        isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in spec
    ):
        start, end = int(spec[0]), int(spec[1])
        if start < 0 or start >= end:
            raise InputError(
                f"{where} [{start}, {end}] selects no column: a range [start, end] selects "
                "the 0-based columns start..end-1, so end must exceed start"
            )
        if end > width:
            raise InputError(
                f"{where} [{start}, {end}] reaches past the last column: the DataFrame has "
                f"{width} columns (0-based 0..{max(width - 1, 0)})"
            )
        return frame.iloc[:, start:end].to_numpy()
    if not spec:
        raise InputError(f"{where} lists no column names")
    columns = list(frame.columns)
    for name in spec:
        hits = [k for k, c in enumerate(columns) if c == name]
        if not hits:
            raise InputError(
                f'{where}: no column named "{name}" in the DataFrame (it has {_names(columns)})'
            )
        if len(hits) > 1:
            raise InputError(
                f'{where}: the column name "{name}" is ambiguous: columns {hits[0] + 1} and '
                f"{hits[1] + 1} of the DataFrame both carry it"
            )
    return frame.loc[:, spec].to_numpy()


def _pair(field: str, entry: Any, u_columns: Any, y_columns: Any) -> Union[Tuple[Any, Any], Any]:
    """One trajectory or window: (u, y), {"u", "y"}, a DataFrame with column selections, or
    {"frame": DataFrame, "u_columns": …, "y_columns": …}."""
    if _is_frame(entry):
        return (
            _select(field, entry, u_columns, "u_columns"),
            _select(field, entry, y_columns, "y_columns"),
        )
    if isinstance(entry, dict) and "frame" in entry:
        extra = set(entry) - {"frame", "u_columns", "y_columns"}
        if extra:
            raise InputError(
                f"{field}.{sorted(extra)[0]}: no such field (fields: frame, u_columns, y_columns)"
            )
        frame = entry["frame"]
        if not _is_frame(frame):
            raise InputError(f"{field}.frame: expected a pandas DataFrame")
        return (
            _select(field, frame, entry.get("u_columns", u_columns), "u_columns"),
            _select(field, frame, entry.get("y_columns", y_columns), "y_columns"),
        )
    if isinstance(entry, dict):
        return {k: _frame_array(v) for k, v in entry.items()}
    if isinstance(entry, (tuple, list)) and len(entry) == 2:
        return (_frame_array(entry[0]), _frame_array(entry[1]))
    return entry


def _player(p: Any) -> Any:
    if isinstance(p, Player):
        d = {
            "inputs": p.inputs,
            "q": _frame_array(p.q),
            "r": [_frame_array(r) for r in p.r] if isinstance(p.r, (list, tuple)) else p.r,
            "discount": p.discount,
            "reference": _frame_array(p.reference),
        }
        if p.name is not None:
            d["name"] = p.name
        return d
    return p


def _system(s: Any) -> Any:
    if isinstance(s, System):
        d = {"a": s.a, "b": s.b, "c": s.c, "d": s.d}
        if s.x1 is not None:
            d["x1"] = s.x1
        return {k: _frame_array(v) for k, v in d.items()}
    if isinstance(s, dict):
        return {k: _frame_array(v) for k, v in s.items()}
    return s


def _options(given: Dict[str, Any], **named: Any) -> Dict[str, Any]:
    out = {k: v for k, v in named.items() if v is not None}
    out.update(given)
    return out


class Problem:
    """A game with unknown dynamics and its data: what a problem file holds, validated.

    Parameters (the problem file's fields):

    - ``t_ini``: T_ini ≥ 1, the length of the initial window;
    - ``players``: a list of :class:`Player` (or dicts with the same keys);
    - ``data``: the offline trajectories, a list whose entries are each a pair ``(u, y)`` of 2-D
      arrays (time steps × channels: u is len × m with the players' inputs in player order, y is
      len × p; lengths may differ between trajectories), a dict ``{"u": …, "y": …}``, or a
      pandas DataFrame whose columns ``u_columns`` and ``y_columns`` select (header names, or a
      half-open range ``[start, end]`` of positions, as in the problem file's data files; per
      entry as ``{"frame": df, "u_columns": …, "y_columns": …}``);
    - ``initial``: the initial window ``(u_ini, y_ini)``, T_ini rows each, oldest first (or a
      dict, or a DataFrame with the same column selections);
    - ``system``: a :class:`System` or None.

    Arrays may be numpy arrays, DataFrames (all their columns) or anything numpy reads as an
    array of real numbers; see the module's notes on copies. Every broken rule raises
    :class:`ddgame.InputError` naming the field as the problem file does (``players[1].q``,
    ``data[0].u``, ``initial.y``, ``system.b``).

    Problems pickle (their arrays travel along), so they can be sent to worker processes.
    """

    def __init__(
        self,
        t_ini: int,
        players: Sequence[Union[Player, Dict[str, Any]]],
        data: Sequence[Any],
        initial: Any,
        system: Optional[Union[System, Dict[str, Any]]] = None,
        *,
        u_columns: Any = None,
        y_columns: Any = None,
    ):
        players_in = (
            [_player(p) for p in players] if isinstance(players, (list, tuple)) else players
        )
        data_in = (
            [_pair(f"data[{s}]", w, u_columns, y_columns) for s, w in enumerate(data)]
            if isinstance(data, (list, tuple))
            else data
        )
        initial_in = _pair("initial", initial, u_columns, y_columns)
        self._game = _ddgame.Game.build(t_ini, players_in, data_in, initial_in, _system(system))
        self._meta: Optional[PlayersMeta] = None

    @classmethod
    def _from_game(cls, game: Any) -> "Problem":
        p = cls.__new__(cls)
        p._game = game
        p._meta = None
        return p

    @classmethod
    def from_dict(cls, d: Dict[str, Any], base_dir: Optional[PathLike] = None) -> "Problem":
        """A problem from the problem file's content as Python objects (``json.load`` of a
        problem file); data files it names are read relative to ``base_dir``."""
        return cls.from_json(json.dumps(d), base_dir)

    @classmethod
    def from_json(cls, text: str, base_dir: Optional[PathLike] = None) -> "Problem":
        """A problem from the JSON text of a problem file; data files it names are read relative
        to ``base_dir`` (default: the current folder)."""
        base = None if base_dir is None else os.fspath(base_dir)
        return cls._from_game(_ddgame.Game.from_json(text, base))

    # -- the problem's parts ------------------------------------------------------------------

    @property
    def t_ini(self) -> int:
        """T_ini."""
        return self._game.t_ini

    @property
    def n_players(self) -> int:
        """N, the number of players."""
        return self._game.n_players

    @property
    def m(self) -> int:
        """m = Σ m_i, the number of inputs."""
        return self._game.m

    @property
    def p(self) -> int:
        """p, the number of outputs."""
        return self._game.p

    @property
    def players(self) -> List[Player]:
        """The players (matrices as new arrays)."""
        return [Player(**d) for d in self._game.players]

    @property
    def data(self) -> List[Tuple[np.ndarray, np.ndarray]]:
        """The offline trajectories as pairs (u, y): the arrays the engine reads (those given to
        the constructor when they were used without a copy; read-only copies otherwise)."""
        return [tuple(w) for w in self._game.data]  # type: ignore[misc]

    @property
    def initial(self) -> Tuple[np.ndarray, np.ndarray]:
        """The initial window (u_ini, y_ini)."""
        u, y = self._game.initial
        return (u, y)

    @property
    def system(self) -> Optional[System]:
        """The known system, or None."""
        s = self._game.system
        return None if s is None else System(**s)

    def _players_meta(self) -> PlayersMeta:
        if self._meta is None:
            self._meta = tuple((d["name"], d["inputs"]) for d in self._game.players)
        return self._meta

    def data_frames(
        self, u_columns: Optional[Sequence[str]] = None, y_columns: Optional[Sequence[str]] = None
    ) -> List[Any]:
        """The offline trajectories as pandas DataFrames, inputs then outputs, with columns
        named ``u_columns`` and ``y_columns`` (default ``u1 … um``, ``y1 … yp``): what
        ``Problem(..., data=frames, u_columns=..., y_columns=...)`` reads back."""
        import pandas as pd

        uc = list(u_columns) if u_columns is not None else [f"u{k + 1}" for k in range(self.m)]
        yc = list(y_columns) if y_columns is not None else [f"y{k + 1}" for k in range(self.p)]
        if len(uc) != self.m or len(yc) != self.p:
            raise InputError(
                f"data_frames: {len(uc)} input and {len(yc)} output names given, "
                f"m = {self.m} and p = {self.p} needed"
            )
        frames = []
        for u, y in self.data:
            frames.append(pd.DataFrame(np.hstack([u, y]), columns=uc + yc))
        return frames

    def to_dict(self) -> Dict[str, Any]:
        """The problem file of this problem as Python objects, every matrix inline and every
        player named (``json.dump`` it to get a file the command line reads)."""
        return self._game.to_dict()

    def to_json(self) -> str:
        """The problem file as JSON text, laid out as ``ddgame simulate`` writes it."""
        return self._game.to_json()

    def save(self, path: PathLike) -> None:
        """Writes the problem file (:meth:`to_json`) to ``path``."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.to_json())

    # -- the commands -------------------------------------------------------------------------

    def check(self, **options: Any) -> CheckResult:
        """``ddgame check``: the order, lag and t_limit the data show, the rank decision at every
        probed depth, and whether the initial data lie on the behavior of the data.

        Options: ``rank_tol``, ``rank_abs_tol``, ``initial_tol``, ``project_initial``,
        ``max_elements``, ``l_max`` (the command line's flags, with the same defaults).
        """
        return wrap(self._game.check(options), self._players_meta())  # type: ignore[return-value]

    def solve(self, horizon: int, **options: Any) -> SolveResult:
        """``ddgame solve --horizon T``: Algorithm 1, the feedback Nash equilibrium K_t, L_t of
        the T-stage game for t = 1..T and the costs J^{i*}.

        Options: ``max_condition``, ``with_value`` and the data options ``rank_tol``,
        ``rank_abs_tol``, ``initial_tol``, ``project_initial``, ``max_elements``.
        """
        return wrap(  # type: ignore[return-value]
            self._game.solve(_options(options, horizon=horizon)), self._players_meta()
        )

    def known(
        self, horizon: Optional[int] = None, infinite: bool = False, **options: Any
    ) -> Union[KnownResult, KnownInfiniteResult]:
        """``ddgame known --horizon T`` or ``--infinite``: the known-dynamics equilibrium from
        the problem's system (the oracle). Options: ``tol``, ``max_iter``, ``max_horizon``.
        """
        named = _options(options, horizon=horizon)
        named["infinite"] = infinite
        return wrap(self._game.known(named), self._players_meta())  # type: ignore[return-value]

    def sweep(
        self,
        t_max: int,
        *,
        method: Optional[str] = None,
        tol: Optional[float] = None,
        steps: Optional[int] = None,
        **options: Any,
    ) -> SweepResult:
        """``ddgame sweep --t-max T``: Algorithm 2 over T = 1..t_max: K_1(T), L_1(T), the
        closed-loop costs J̃^i(T) of "watch T steps, move one" and the convergence test.

        ``method`` is ``"window"`` (default, the one-pass recursion) or ``"backward"``
        (Algorithm 1 per horizon); ``tol`` is ε (default 0.01); ``steps`` is M (default 1000).
        Options: ``max_steps``, ``max_condition`` and the data options.
        """
        o = _options(options, t_max=t_max, method=method, tol=tol, steps=steps)
        return wrap(self._game.sweep(o), self._players_meta())  # type: ignore[return-value]

    def play(
        self, horizons: Sequence[int], steps: Optional[int] = None, **options: Any
    ) -> PlayResult:
        """``ddgame play --horizons T_1,…,T_N``: receding-horizon play, player i watching T_i
        steps (Theorem 4), for ``steps`` steps (default 1000). Options: ``max_steps``,
        ``max_condition`` and the data options.
        """
        o = _options(options, horizons=list(horizons), steps=steps)
        return wrap(self._game.play(o), self._players_meta())  # type: ignore[return-value]

    def verify(
        self,
        horizon: Optional[int] = None,
        *,
        receding: bool = False,
        profile: Optional[PathLike] = None,
        **options: Any,
    ) -> VerifyResult:
        """``ddgame verify --horizon T``: the Nash certificate — each player's regret, what it
        could save by deviating alone — of Algorithm 1's equilibrium of the T-stage game, of the
        receding-horizon profile of horizon T (``receding=True``), or of the profile in a JSON
        file (``profile=PATH``: the layout of ``solve``'s output). Options: ``method``,
        ``max_condition`` and the data options.
        """
        o = _options(options, horizon=horizon)
        o["receding"] = receding
        if profile is not None:
            o["profile"] = os.fspath(profile)
        return wrap(self._game.verify(o), self._players_meta())  # type: ignore[return-value]

    def report(self, t_max: int = 50, **options: Any) -> ReportResult:
        """``ddgame report``'s computations (report.json): the check and the sweep together.
        Figures: :mod:`ddgame.plot`. Options: those of :meth:`sweep` and the data options.
        """
        o = _options(options, t_max=t_max)
        return wrap(self._game.report(o), self._players_meta())  # type: ignore[return-value]

    def simulate(
        self, lengths: Union[int, Sequence[int]], seed: int = 0, **options: Any
    ) -> "Problem":
        """``ddgame simulate``: a new problem, this one with its data and initial data replaced
        by a simulation of its system (trajectory s from inputs drawn with seed + s).

        Options: ``range`` (inputs uniform on [−range, range], default 5), ``initial_state``,
        ``keep_initial_inputs``, ``max_samples``.
        """
        o = _options(options, lengths=_lengths(lengths), seed=seed)
        return Problem._from_game(self._game.simulate(o))

    # -- Python protocols ---------------------------------------------------------------------

    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        return (Problem._from_game, (self._game,))

    def __repr__(self) -> str:
        lengths = [u.shape[0] for u, _ in self._game.data]
        return (
            f"Problem(t_ini={self.t_ini}, players={self.n_players}, m={self.m}, p={self.p}, "
            f"data lengths={lengths}, system={'yes' if self._game.system is not None else 'no'})"
        )


def _lengths(lengths: Union[int, Iterable[int]]) -> List[Any]:
    if isinstance(lengths, (int, np.integer)):
        return [lengths]
    return list(lengths)


def load(path: PathLike) -> Problem:
    """Reads and validates a problem file (data files it names relative to its folder), as every
    command of the command line does: ``ddgame.load("testdata/paper/problem.json").solve(50)``."""
    return Problem._from_game(_ddgame.Game.load(os.fspath(path)))


def simulate(
    path: PathLike, lengths: Union[int, Sequence[int]], seed: int = 0, **options: Any
) -> Problem:
    """``ddgame simulate FILE``: the problem file at ``path`` (which needs a ``system`` but no
    data yet) with its data and initial data replaced by a simulation of its system. Options as
    :meth:`Problem.simulate`."""
    o = _options(options, lengths=_lengths(lengths), seed=seed)
    return Problem._from_game(_ddgame.Game.simulate_file(os.fspath(path), o))
