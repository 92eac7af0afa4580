"""Results as Python objects: each key of the command line's document an attribute, nested,
matrices and vectors as numpy arrays."""

from __future__ import annotations

import math

import numpy as np

import ddgame


def test_solve_result(paper):
    eq = paper.solve(5, with_value=True)
    assert isinstance(eq, ddgame.SolveResult) and eq.kind == "solve"
    assert eq.keys() == list(eq.to_dict())
    assert [s.stage for s in eq.stages] == [1, 2, 3, 4, 5]
    for t, s in enumerate(eq.stages, start=1):
        assert s.k.shape == (2, 8 + 2 * (t - 1)) and s.k.dtype == np.float64
        assert s.l.shape == (2,)
    assert eq.cost.shape == (2,)
    assert len(eq.value) == 2 and eq.value[0].p.shape == (8, 8) and eq.value[0].s.shape == (8,)
    assert isinstance(eq.value[1].w, float)
    assert paper.solve(5).value is None
    d = eq.to_dict()
    d["stages"].clear()  # a fresh copy: the result is untouched
    assert len(eq.to_dict()["stages"]) == 5
    assert "horizon=5" in repr(eq)


def test_check_result(paper):
    c = paper.check()
    assert (c.order, c.lag, c.t_limit, c.t_ini) == (3, 2, 164, 2)
    assert c.initial_consistent and c.t_ini_sufficient and not c.t_limit_capped
    assert c.rank_tolerance == {"kind": "default", "value": None}
    assert isinstance(c.warnings, list)
    probe = c.probes[2]
    assert (probe.depth, probe.rows, probe.rank, probe.expected_rank) == (3, 12, 9, 9)
    assert probe.singular_values.shape == (12,)
    assert probe.singular_values[0] == probe.sigma_max
    assert c.probes[0].gap_ratio is None


def test_sweep_result_and_its_frame(paper):
    s = paper.sweep(12)
    assert s.method == "window" and s.tol == 0.01 and s.steps == 1000
    assert s.selected_horizon == 3 and s.settled_horizon == 10
    first = s.horizons[0]
    assert first.divergent and first.k1.shape == (2, 8)
    # null in the document (a cost that left the f64 range) is NaN in the array.
    long = paper.sweep(2, steps=5000)
    assert long.to_dict()["horizons"][0]["closed_loop_cost"][1] is None
    assert np.isnan(long.horizons[0].closed_loop_cost[1])
    assert (
        long.horizons[0].closed_loop_cost[0] == long.to_dict()["horizons"][0]["closed_loop_cost"][0]
    )
    assert s.horizons[-1].change is None
    assert s.known_cost.shape == (2,)
    frame = s.to_frame(seed=3)
    assert len(frame) == 12 and list(frame.columns[:2]) == ["seed", "horizon"]
    assert frame.loc[11, "k1[1][7]"] == s.horizons[11].k1[1, 7]
    assert math.isnan(long.to_frame().loc[0, "closed_loop_cost[1]"])
    assert frame.loc[4, "known_cost[1]"] == s.known_cost[1]


def test_known_and_play_results(paper):
    k = paper.known(horizon=4)
    assert isinstance(k, ddgame.KnownResult) and k.stages[0].k.shape == (2, 3)
    inf = paper.known(infinite=True)
    assert isinstance(inf, ddgame.KnownInfiniteResult) and inf.kind == "known-infinite"
    assert inf.k.shape == (2, 3) and inf.unbounded == [False, False] and inf.iterations > 0
    play = paper.play([10, 20], steps=40)
    assert play.horizons == [10, 20] and not play.divergent
    assert play.trajectory.u.shape == (40, 2) and play.trajectory.y.shape == (40, 2)
    assert play.k.shape == (2, 8) and play.closed_loop_cost.shape == (2,)


def test_report_result(paper):
    r = paper.report(t_max=10)
    assert isinstance(r.check, ddgame.CheckResult) and isinstance(r.sweep, ddgame.SweepResult)
    assert r.check.kind == "check" and r.sweep.kind == "sweep"
    assert r.check.t_limit == 164 and len(r.sweep.horizons) == 10
    assert r.sweep.players == (("player 1", 1), ("player 2", 1))
    assert r.check.probes[1].singular_values is not None
