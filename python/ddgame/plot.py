"""Figures on matplotlib (an optional dependency: ``pip install ./python[plot]``).

The paper's Figure 1 and Figure 2, and the singular values behind the rank decision, as the
command line draws them (``ddgame report``, ``sweep --plot``, ``check --plot``)::

    import ddgame, ddgame.plot
    problem = ddgame.load("testdata/paper/problem.json")
    sweep = problem.sweep(50)
    ddgame.plot.gains(sweep).savefig("gains.png")        # Figure 1
    ddgame.plot.costs(sweep).savefig("costs.png")        # Figure 2
    ddgame.plot.singular_values(problem.check()).savefig("singular_values.png")

Each function returns the matplotlib ``Figure`` (made with ``matplotlib.pyplot.figure``, so that
notebooks show it and ``pyplot.show()`` opens it; close it with ``pyplot.close(fig)``).
"""

from __future__ import annotations

import math
from typing import Any, List, Optional, Tuple

import numpy as np

from .results import CheckResult, ReportResult, SweepResult

__all__ = ["gains", "costs", "singular_values"]


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "ddgame.plot needs matplotlib: pip install matplotlib (or ./python[plot])"
        ) from e
    return plt


def _sweep(result: Any) -> SweepResult:
    return result.sweep if isinstance(result, ReportResult) else result


def _players(sweep: SweepResult) -> List[Tuple[str, int]]:
    if sweep.players is not None:
        return list(sweep.players)
    m = sweep.horizons[0].k1.shape[0] if sweep.horizons else 0
    return [(f"player {i + 1}", 1) for i in range(m)]


def gains(sweep: Any, *, figsize: Optional[Tuple[float, float]] = None) -> Any:
    """Figure 1: K^i_1(T) and L^i_1(T) against the horizon T, one row of two panels per player
    (its K components left, its L components right), Algorithm 2's selected horizon dashed.

    ``sweep`` is a :class:`ddgame.SweepResult` (or a report, whose sweep is drawn).
    """
    plt = _pyplot()
    sweep = _sweep(sweep)
    players = _players(sweep)
    hs = sweep.horizons
    t = np.array([h.horizon for h in hs])
    k1 = np.stack([h.k1 for h in hs])  # T × m × d0
    l1 = np.stack([h.l1 for h in hs])  # T × m
    n = len(players)
    fig = plt.figure(figsize=figsize or (10.0, 4.0 * n), layout="constrained")
    axes = fig.subplots(n, 2, squeeze=False)
    offset = 0
    for i, (name, inputs) in enumerate(players):
        ax_k, ax_l = axes[i]
        for r in range(offset, offset + inputs):
            for c in range(k1.shape[2]):
                label = f"K[{c + 1}]" if inputs == 1 else f"K[{r - offset + 1},{c + 1}]"
                ax_k.plot(t, k1[:, r, c], label=label, linewidth=1.8)
            ax_l.plot(
                t,
                l1[:, r],
                label="L" if inputs == 1 else f"L[{r - offset + 1}]",
                linewidth=1.8,
            )
        offset += inputs
        for ax, what in ((ax_k, "K"), (ax_l, "L")):
            if sweep.selected_horizon is not None:
                ax.axvline(sweep.selected_horizon, color="0.15", linestyle="--", linewidth=1.5)
            ax.set_xlabel("horizon T")
            ax.set_ylabel(f"{what}^i_1(T) components")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
        selected = (
            f" (dashed: selected T = {sweep.selected_horizon})"
            if sweep.selected_horizon is not None
            else ""
        )
        ax_k.set_title(f"{name}: K^i_1(T) and L^i_1(T) against the horizon T{selected}", loc="left")
    return fig


def costs(sweep: Any, *, figsize: Tuple[float, float] = (10.0, 6.0)) -> Any:
    """Figure 2: the closed-loop cost J̃^i(T) of the data-driven gains against the horizon T,
    each player's J^i(x1) of the infinite-horizon known game dashed (where the problem gives the
    system), divergent closed loops shaded, and costs far above the rest marked at the top edge.

    ``sweep`` is a :class:`ddgame.SweepResult` (or a report, whose sweep is drawn).
    """
    plt = _pyplot()
    sweep = _sweep(sweep)
    players = _players(sweep)
    hs = sweep.horizons
    t = np.array([h.horizon for h in hs], dtype=float)
    j = np.stack([h.closed_loop_cost for h in hs]) if hs else np.zeros((0, len(players)))
    divergent = np.array([h.divergent for h in hs], dtype=bool)
    known = sweep.known_cost
    finite = j[np.isfinite(j) & ~divergent[:, None]] if j.size else np.array([])
    # The scale of the settled costs: the median and spread of the later half, and the known game.
    ref = list(finite[len(finite) // 2 :]) + ([] if known is None else list(known))
    top = None
    if ref:
        top = 2.5 * max(np.nanmax(np.abs(ref)), 1e-300)
    fig = plt.figure(figsize=figsize, layout="constrained")
    ax = fig.subplots()
    for T in t[divergent]:
        ax.axvspan(T - 0.5, T + 0.5, color="tab:red", alpha=0.1, linewidth=0)
    colors = plt.rcParams["axes.prop_cycle"].by_key().get("color", ["C0", "C1"])
    for i, (name, _) in enumerate(players):
        color = colors[i % len(colors)]
        y = j[:, i].copy() if j.size else np.array([])
        show = np.isfinite(y) & ~divergent
        off = show & (y > top) if top is not None else np.zeros_like(show)
        y_plot = np.where(off, top, y) if top is not None else y
        ax.plot(t[show], y_plot[show], "-o", color=color, markersize=3.5, label=name)
        if off.any():
            ax.plot(t[off], y_plot[off], "^", color=color, markersize=7)
        if known is not None and i < len(known) and math.isfinite(known[i]):
            ax.axhline(known[i], color=color, linestyle="--", label=f"{name}: J^i(x1), known game")
    if top is not None and (j[np.isfinite(j)] > top).any():
        ax.plot([], [], "^", color="0.4", label="off scale")
        ax.set_ylim(top=top * 1.03)
    if divergent.any():
        edge = ax.get_ylim()[1]
        ax.plot(
            t[divergent],
            np.full(int(divergent.sum()), edge),
            "x",
            color="tab:red",
            markersize=8,
            clip_on=False,
            label="divergent",
        )
        ax.set_ylim(top=edge)
    ax.set_xlabel("horizon T")
    ax.set_ylabel("closed-loop cost J̃^i(T)")
    ax.set_title("closed-loop cost J̃^i(T) of the data-driven gains against the horizon T")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def _probe(check: CheckResult) -> Any:
    probes = check.probes
    if not probes:
        raise ValueError("the check result has no rank probe to plot")
    cut = [p for p in probes if p.rank < min(p.rows, p.columns)]
    return max(cut, key=lambda p: p.depth) if cut else probes[-1]


def singular_values(check: Any, *, figsize: Tuple[float, float] = (10.0, 6.0)) -> Any:
    """The singular values σ_k of the block Hankel matrix H_L around its rank cut (the deepest
    probe with a genuine cut, as ``ddgame check --plot`` draws it): kept and dropped values, the
    threshold, the rank cut and the gap σ_r/σ_{r+1}, and the expected rank mL + n.

    ``check`` is a :class:`ddgame.CheckResult` (or a report, whose check is drawn).
    """
    plt = _pyplot()
    if isinstance(check, ReportResult):
        check = check.check
    probe = _probe(check)
    sigma = probe.singular_values
    if sigma is None:
        raise ValueError("the check result carries no singular values")
    k = np.arange(1, len(sigma) + 1)
    r = probe.rank
    positive = np.where(sigma > 0, sigma, np.nan)
    fig = plt.figure(figsize=figsize, layout="constrained")
    ax = fig.subplots()
    ax.plot(k, positive, color="0.75", linewidth=0.8)
    ax.plot(k[:r], positive[:r], "o", color="tab:blue", markersize=5, label=f"kept (k ≤ {r})")
    if r < len(sigma):
        ax.plot(k[r:], positive[r:], "o", color="tab:orange", markersize=5, label="dropped")
    ax.axhline(
        probe.threshold, color="tab:red", linestyle="--", label=f"threshold {probe.threshold:.3e}"
    )
    if 0 < r < len(sigma):
        ax.axvline(r + 0.5, color="0.1", linestyle=":", linewidth=2, label=f"rank cut r = {r}")
        if probe.gap_ratio is not None:
            ax.plot([], [], " ", label=f"gap σ_r/σ_r+1 = {probe.gap_ratio:.3e}")
    if probe.expected_rank is not None:
        ax.axvline(
            probe.expected_rank + 0.5,
            color="tab:green",
            linestyle="--",
            linewidth=1,
            label=f"expected rank {probe.expected_rank}",
        )
    ax.set_yscale("log")
    ax.set_xlabel("index k")
    ax.set_ylabel("singular value σ_k")
    ax.set_title(
        f"singular values σ_k of the block Hankel matrix H_L (L = {probe.depth}), rank {r}"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
