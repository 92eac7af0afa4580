"""Results of the commands: the command line's JSON documents as Python objects.

Every attribute is a key of the document that ``ddgame <command> --format json`` prints, nested
as there; matrices and vectors are numpy float64 arrays (a ``null`` entry of a vector, a number
that was not finite, is NaN there), and ``to_dict()`` gives the document itself, key for key and
number for number (non-finite numbers as ``None``, as the command line writes ``null``).

The Python objects are built on first access, so a result that is only passed on costs nothing
beyond the engine's own document.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any, Callable, Dict, Generic, List, Optional, Sequence, Tuple, TypeVar, overload

import numpy as np

__all__ = [
    "CheckResult",
    "Probe",
    "SolveResult",
    "Stage",
    "PlayerValue",
    "KnownResult",
    "KnownInfiniteResult",
    "SweepResult",
    "HorizonResult",
    "PlayResult",
    "PlayTrajectory",
    "ReportResult",
    "VerifyResult",
]

#: (name, inputs) of each player, in order: what the figures and frames label rows with.
PlayersMeta = Tuple[Tuple[str, int], ...]


def _matrix(rows: Any) -> np.ndarray:
    a = np.array(rows, dtype=np.float64)
    if a.ndim != 2:
        a = a.reshape(len(rows), -1) if len(rows) else np.zeros((0, 0))
    return a


def _vector(values: Any) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in values], dtype=np.float64)


T = TypeVar("T")


class _Key(Generic[T]):
    """An attribute that is the document's key of the same name, converted on first read
    (``convert`` is not applied to ``None``, the document's ``null``)."""

    def __init__(self, doc: str, convert: Optional[Callable[[Any], T]] = None):
        self.__doc__ = doc
        self._convert = convert
        self._name = ""

    def __set_name__(self, owner: Any, name: str) -> None:
        self._name = name

    @overload
    def __get__(self, obj: None, owner: Any = None) -> _Key[T]: ...

    @overload
    def __get__(self, obj: object, owner: Any = None) -> T: ...

    def __get__(self, obj: Any, owner: Any = None) -> Any:
        if obj is None:
            return self
        return obj._get(self._name, self._convert)

    def __set__(self, obj: Any, value: Any) -> None:
        raise AttributeError(f"{self._name}: a result is read-only")


class _Node:
    """A part of a document: its keys as attributes, ``to_dict()`` the part itself."""

    _keys: Tuple[str, ...] = ()

    def __init__(self, raw: Dict[str, Any]):
        self._raw_dict = raw
        self._cache: Dict[str, Any] = {}

    def _raw(self) -> Dict[str, Any]:
        return self._raw_dict

    def _get(self, key: str, convert: Optional[Callable[[Any], Any]] = None) -> Any:
        try:
            return self._cache[key]
        except KeyError:
            pass
        v = self._raw()[key]
        if convert is not None and v is not None:
            v = convert(v)
        self._cache[key] = v
        return v

    def to_dict(self) -> Dict[str, Any]:
        """This part of the command line's JSON document (a fresh copy)."""
        return copy.deepcopy(self._raw())

    def to_json(self, indent: Optional[int] = 2) -> str:
        """This part as JSON text."""
        return json.dumps(self._raw(), indent=indent, ensure_ascii=False)

    def keys(self) -> List[str]:
        """The document's keys, in its order (each one an attribute)."""
        return list(self._raw().keys())

    def __getstate__(self) -> Dict[str, Any]:
        return {"raw": self._raw()}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self._raw_dict = state["raw"]
        self._cache = {}

    def __repr__(self) -> str:
        shown = []
        for k in self._keys:
            v = self._raw().get(k)
            if isinstance(v, (list, dict)):
                continue
            shown.append(f"{k}={v!r}")
        return f"{type(self).__name__}({', '.join(shown)})"


class _Result(_Node):
    """A whole document, held by the engine until an attribute is read (or, for the parts of a
    report, the part of the report's document)."""

    _kind = ""

    def __init__(
        self,
        doc: Any,
        players: Optional[PlayersMeta] = None,
        raw: Optional[Dict[str, Any]] = None,
    ):
        self._doc = doc
        self._players = players
        self._raw_dict = raw  # type: ignore[assignment]
        self._cache = {}

    def _raw(self) -> Dict[str, Any]:
        if self._raw_dict is None:
            self._raw_dict = self._doc.to_dict()
        return self._raw_dict

    def to_dict(self) -> Dict[str, Any]:
        """The command line's JSON document: the same keys, the same numbers to the last bit
        (non-finite numbers as ``None``, the command line's ``null``). A fresh copy each call."""
        if self._doc is None:
            return copy.deepcopy(self._raw())
        return self._doc.to_dict()

    def to_json(self, indent: Optional[int] = 2) -> str:
        """The command line's JSON text, byte for byte (``indent`` applies only to the parts of
        a report: the command line always pretty-prints)."""
        if self._doc is None:
            return _Node.to_json(self, indent)
        return self._doc.to_json()

    @property
    def kind(self) -> str:
        """The command: ``check``, ``solve``, ``known``, ``known-infinite``, ``sweep``, ``play``
        or ``report``."""
        return self._kind if self._doc is None else self._doc.kind

    def __getstate__(self) -> Dict[str, Any]:
        state: Dict[str, Any] = {"doc": self._doc, "players": self._players}
        if self._doc is None:
            state["raw"] = self._raw()
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self._doc = state["doc"]
        self._players = state["players"]
        self._raw_dict = state.get("raw")  # type: ignore[assignment]
        self._cache = {}


# ---------------------------------------------------------------------------------------------
# check


class Probe(_Node):
    """One probed depth L of the block Hankel matrix H_L (an entry of ``CheckResult.probes``)."""

    _keys = ("depth", "rows", "columns", "rank", "expected_rank", "gap_ratio")

    def __init__(self, raw: Dict[str, Any], singular_values: Optional[np.ndarray] = None):
        super().__init__(raw)
        self._sigma = singular_values

    depth = _Key[int]("""L.""")

    rows = _Key[int]("""(m + p)L, the rows of H_L.""")

    columns = _Key[int]("""The columns of the mosaic H_L.""")

    rank = _Key[int]("""The numerical rank of H_L.""")

    expected_rank = _Key[Optional[int]]("""mL + n, once n is known.""")

    threshold = _Key[float]("""Singular values at or below this count as zero.""")

    sigma_max = _Key[float]("""σ_1.""")

    sigma_last_kept = _Key[Optional[float]]("""σ_r.""")

    sigma_first_dropped = _Key[Optional[float]]("""σ_{r+1}.""")

    gap_ratio = _Key[Optional[float]]("""σ_r / σ_{r+1}.""")

    @property
    def singular_values(self) -> Optional[np.ndarray]:
        """Every singular value of H_L, largest first (not in the printed document: the command
        line draws its figure from them)."""
        return self._sigma

    def __getstate__(self) -> Dict[str, Any]:
        return {"raw": self._raw(), "sigma": self._sigma}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        super().__setstate__(state)
        self._sigma = state["sigma"]


class CheckResult(_Result):
    """What ``ddgame check`` prints: the order, lag and t_limit the data show (Assumption 1)
    and whether the initial data lie on their behavior."""

    _keys = ("order", "lag", "t_limit", "initial_consistent", "initial_residual")

    _kind = "check"

    def __init__(
        self,
        doc: Any,
        players: Optional[PlayersMeta] = None,
        raw: Optional[Dict[str, Any]] = None,
        singular_values: Optional[List[np.ndarray]] = None,
    ):
        super().__init__(doc, players, raw)
        self._sigma = singular_values

    order = _Key[int]("""n, the state dimension the data show.""")

    lag = _Key[int]("""The smallest L with rank H_L − mL = n.""")

    t_limit = _Key[int]("""The longest horizon the data support.""")

    initial_consistent = _Key[bool](
        """Whether col(u_ini, y_ini) lies on the behavior of the data."""
    )

    initial_residual = _Key[float]("""Its relative distance from the behavior.""")

    initial_tolerance = _Key[float]("""The largest distance accepted.""")

    t_ini = _Key[int]("""T_ini.""")

    t_ini_sufficient = _Key[bool]("""T_ini ≥ lag (Assumption 1).""")

    t_limit_capped = _Key[bool](
        """True when the search hit the memory or depth cap (t_limit is then a lower bound)."""
    )

    limit_reason = _Key[str]("""Why the next depth fails.""")

    rank_tolerance = _Key[Any](
        """The rank tolerance used: ``{"kind": "default" | "relative" | "absolute", "value": t}`` (``value`` is ``None`` for the default rule)."""
    )

    @property
    def probes(self) -> List[Probe]:
        """Every depth probed, in the order probed."""

        def convert(items: List[Dict[str, Any]]) -> List[Probe]:
            sigma = self._singular_values()
            return [
                Probe(p, sigma[k] if sigma is not None and k < len(sigma) else None)
                for k, p in enumerate(items)
            ]

        return self._get("probes", convert)

    warnings = _Key[List[str]](
        """Things worth a look: fragile rank gaps, badly scaled data, inconsistent initial data.""",
        list,
    )

    def _singular_values(self) -> Optional[List[np.ndarray]]:
        if self._sigma is None and self._doc is not None:
            self._sigma = self._doc.singular_values()
        return self._sigma

    def __getstate__(self) -> Dict[str, Any]:
        state = super().__getstate__()
        state["sigma"] = self._sigma
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        super().__setstate__(state)
        self._sigma = state.get("sigma")


# ---------------------------------------------------------------------------------------------
# solve and known


class Stage(_Node):
    """K_t and L_t of one stage, all players' inputs stacked in player order."""

    _keys = ("stage",)

    stage = _Key[int]("""t, 1-based.""")

    k = _Key[np.ndarray](
        """K_t: m × d_{t−1} (solve: columns act on U_{t−1} = col(u_ini, y_ini, u_1, …, u_{t−1});
    known: m × n, acting on the state). ``k[i]`` is the gain row of input i.""",
        _matrix,
    )

    l = _Key[np.ndarray]("""L_t: m entries.""", _vector)


class PlayerValue(_Node):
    """V^i_1(U_0) = ½ U_0ᵀ P^i_1 U_0 + (S^i_1)ᵀ U_0 + w^i_1 of one player (Theorem 2)."""

    _keys = ("w",)

    p = _Key[np.ndarray]("""P^i_1 (d_0 × d_0, symmetric).""", _matrix)

    s = _Key[np.ndarray]("""S^i_1 (d_0 entries).""", _vector)

    w = _Key[float]("""w^i_1.""")


class SolveResult(_Result):
    """What ``ddgame solve --horizon T`` prints: Algorithm 1's K_t, L_t for t = 1..T and the
    costs J^{i*} at the initial data. ``stages[0].k`` holds K^{1*}, K^{2*}, … row by row."""

    _keys = ("horizon", "max_condition", "initial_residual")

    horizon = _Key[int]("""T.""")

    @property
    def stages(self) -> List[Stage]:
        """K_t, L_t for t = 1..T (``stages[t - 1]``)."""
        return self._get("stages", lambda items: [Stage(s) for s in items])

    cost = _Key[np.ndarray]("""J^{i*} per player at the initial data.""", _vector)

    max_condition = _Key[float]("""The largest κ₁(H̃_t) met.""")

    initial_residual = _Key[float](
        """The initial data's relative distance from the behavior of the data."""
    )

    @property
    def value(self) -> Optional[List[PlayerValue]]:
        """P^i_1, S^i_1, w^i_1 per player with ``with_value=True`` (None otherwise)."""
        return self._get("value", lambda items: [PlayerValue(v) for v in items])


class KnownResult(_Result):
    """What ``ddgame known --horizon T`` prints: the known-dynamics equilibrium K̄_t, L̄_t
    (state feedback, m × n) and the costs J^i(x1)."""

    _keys = ("horizon",)

    horizon = _Key[int]("""T.""")

    @property
    def stages(self) -> List[Stage]:
        """K̄_t, L̄_t for t = 1..T."""
        return self._get("stages", lambda items: [Stage(s) for s in items])

    cost = _Key[Optional[np.ndarray]]("""J^i(x_1) per player, when x_1 is known.""", _vector)


class KnownInfiniteResult(_Result):
    """What ``ddgame known --infinite`` prints: the infinite-horizon equilibrium associated with
    the limiting matrices of the known game."""

    _keys = ("iterations", "change")

    k = _Key[np.ndarray]("""K̄ (m × n).""", _matrix)

    l = _Key[np.ndarray]("""L̄ (m entries).""", _vector)

    cost = _Key[Optional[np.ndarray]](
        """J^i(x_1), when x_1 is known and every cost is finite.""", _vector
    )

    unbounded = _Key[List[bool]](
        """Players whose cost is unbounded (δ_i = 1 and a rest point off the reference).""", list
    )

    iterations = _Key[int]("""Steps of the finite-horizon recursion until it settled.""")

    change = _Key[float]("""The last relative change of (K̄, L̄, P̄, s̄, w̄).""")


# ---------------------------------------------------------------------------------------------
# sweep


class _ClosedLoop:
    """The stability of a closed loop (a horizon of a sweep, or a play)."""

    _get: Callable[..., Any]

    spectral_radius = _Key[float]("""The spectral radius of the closed loop on B_{T_ini}.""")

    divergent = _Key[bool]("""True when that radius is ≥ 1.""")


class HorizonResult(_ClosedLoop, _Node):
    """One horizon T of a sweep: K_1(T), L_1(T) and the closed loop they make."""

    _keys = ("horizon", "spectral_radius", "divergent", "change")

    horizon = _Key[int]("""T.""")

    k1 = _Key[np.ndarray](
        """K_1(T): m × T_ini(m + p), all players stacked (columns: the last T_ini inputs, then
    outputs, oldest first).""",
        _matrix,
    )

    l1 = _Key[np.ndarray]("""L_1(T).""", _vector)

    closed_loop_cost = _Key[np.ndarray](
        """J̃^i(T) per player (NaN where the document has ``null``: not finite).""", _vector
    )

    change = _Key[Optional[float]]("""max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ (None at the last horizon).""")


class SweepResult(_Result):
    """What ``ddgame sweep --t-max T`` prints: Algorithm 2 over T = 1..t_max, with the gains,
    the closed-loop costs and the convergence of every horizon (the paper's Figures 1 and 2:
    :func:`ddgame.plot.gains`, :func:`ddgame.plot.costs`)."""

    _keys = ("selected_horizon", "settled_horizon", "method", "tol", "steps", "message")
    _kind = "sweep"

    @property
    def horizons(self) -> List[HorizonResult]:
        """T = 1..t_max (``horizons[T - 1]``)."""
        return self._get("horizons", lambda items: [HorizonResult(h) for h in items])

    selected_horizon = _Key[Optional[int]](
        """Algorithm 2's stop: the first T with max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ ≤ ε."""
    )

    settled_horizon = _Key[Optional[int]](
        """The first T from which the change stays ≤ ε within the sweep."""
    )

    known_cost = _Key[Optional[np.ndarray]](
        """J^i(x1) of the infinite-horizon known game, when the problem gives the system and x1.""",
        _vector,
    )

    method = _Key[str]("""``window`` or ``backward``.""")

    tol = _Key[float]("""ε.""")

    steps = _Key[int]("""M, the closed-loop steps per horizon.""")

    message = _Key[str]("""The outcome in words.""")

    initial_residual = _Key[float](
        """The initial data's relative distance from the behavior of the data."""
    )

    @property
    def players(self) -> Optional[PlayersMeta]:
        """(name, inputs) of each player of the problem swept (not in the printed document)."""
        return self._players

    def to_frame(self, **labels: Any) -> "Any":
        """One pandas row per horizon: ``horizon``, the gains ``k1[r][c]`` and ``l1[r]``, the
        costs ``closed_loop_cost[i]``, the diagnostics (``spectral_radius``, ``divergent``,
        ``change``, ``selected_horizon``, ``settled_horizon``, ``initial_residual``) and
        ``known_cost[i]``; ``labels`` become leading constant columns."""
        import pandas as pd

        return pd.DataFrame(sweep_rows(self, labels))


def gain_columns(row: Dict[str, Any], k: List[List[float]], l1: List[float]) -> None:
    """Adds the columns ``k1[r][c]`` and ``l1[r]`` of first-stage gains to a frame row."""
    for r, krow in enumerate(k):
        for c, v in enumerate(krow):
            row[f"k1[{r}][{c}]"] = v
    for r, v in enumerate(l1):
        row[f"l1[{r}]"] = v


def sweep_rows(sweep: SweepResult, labels: Optional[Dict[str, Any]] = None) -> List[Dict[str, Any]]:
    """The rows of :meth:`SweepResult.to_frame`, as dicts."""
    doc = sweep._raw()
    rows = []
    known = doc.get("known_cost")
    for h in doc["horizons"]:
        row: Dict[str, Any] = dict(labels or {})
        row["horizon"] = h["horizon"]
        gain_columns(row, h["k1"], h["l1"])
        for i, v in enumerate(h["closed_loop_cost"]):
            row[f"closed_loop_cost[{i}]"] = math.nan if v is None else v
        row["spectral_radius"] = h["spectral_radius"]
        row["divergent"] = h["divergent"]
        row["change"] = math.nan if h["change"] is None else h["change"]
        row["selected_horizon"] = doc["selected_horizon"]
        row["settled_horizon"] = doc["settled_horizon"]
        row["initial_residual"] = doc["initial_residual"]
        if known is not None:
            for i, v in enumerate(known):
                row[f"known_cost[{i}]"] = v
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# play and report


class PlayTrajectory(_Node):
    """The inputs and outputs of a closed loop, one row per step."""

    u = _Key[np.ndarray]("""u_1 … u_M (M × m).""", _matrix)

    y = _Key[np.ndarray]("""y_1 … y_M (M × p).""", _matrix)


class PlayResult(_ClosedLoop, _Result):
    """What ``ddgame play --horizons T_1,…,T_N`` prints: receding-horizon play, each player i
    with its own horizon T_i (Theorem 4)."""

    _keys = ("horizons", "spectral_radius", "divergent")

    horizons = _Key[List[int]]("""T_i per player.""", list)

    closed_loop_cost = _Key[np.ndarray]("""J̃^i per player (NaN where not finite).""", _vector)

    trajectory = _Key[PlayTrajectory]("""The inputs and outputs played.""", PlayTrajectory)

    k = _Key[np.ndarray]("""The gains played: player i's rows are K^i_1(T_i).""", _matrix)

    l = _Key[np.ndarray]("""The constant part played: player i's entries of L_1(T_i).""", _vector)


class VerifyResult(_Result):
    """What ``ddgame verify`` prints: the Nash certificate of a strategy profile — each player's
    cost, best response and regret (what deviating alone would save), on the data-driven
    predictors and, when the problem gives its system, on the true system."""

    _kind = "verify"

    _keys = ("profile", "game", "horizon", "true_system_note")

    profile = _Key[str]("""``equilibrium``, ``receding`` or ``file``: where the profile came from.""")

    game = _Key[str]("""``finite`` (the T-stage game) or ``infinite`` (the discounted game).""")

    horizon = _Key[Optional[int]]("""T (None for a stationary profile from a file).""")

    @property
    def predictors(self) -> Dict[str, Any]:
        """The certificate on the data-driven predictors: ``players`` (each with ``cost``,
        ``best_response``, ``regret``, ``relative``), ``max_regret``, ``max_relative``."""
        return self._get("predictors")

    @property
    def true_system(self) -> Optional[Dict[str, Any]]:
        """The same certificate on the problem's true system, or None."""
        return self._get("true_system")

    true_system_note = _Key[Optional[str]]("""Why there is no true-system certificate, or None.""")


class ReportResult(_Result):
    """What ``ddgame report`` writes to report.json: the check and the sweep together."""

    @property
    def check(self) -> CheckResult:
        """What ``check`` prints."""
        return self._get(
            "check",
            lambda raw: CheckResult(None, self._players, raw, self._doc.singular_values()),
        )

    @property
    def sweep(self) -> SweepResult:
        """What ``sweep`` prints."""
        return self._get("sweep", lambda raw: SweepResult(None, self._players, raw))


def wrap(doc: Any, players: Optional[PlayersMeta] = None) -> _Result:
    """The result object of an engine document."""
    cls = {
        "check": CheckResult,
        "solve": SolveResult,
        "known": KnownResult,
        "known-infinite": KnownInfiniteResult,
        "sweep": SweepResult,
        "play": PlayResult,
        "report": ReportResult,
        "verify": VerifyResult,
    }[doc.kind]
    return cls(doc, players)


def _players_of(rows: Sequence[Any]) -> PlayersMeta:
    return tuple((str(name), int(inputs)) for name, inputs in rows)
