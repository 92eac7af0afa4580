"""The paper's table through Python: K^{1*}, K^{2*}, L^{1*}, L^{2*} of the 50-stage game, from the
problem file and from numpy arrays, equal to `ddgame solve --horizon 50`."""

from __future__ import annotations

import numpy as np
from conftest import PROBLEM, cli_json, paper_arrays

import ddgame

# The paper's printed K^{1*}, K^{2*} (three decimals) and L^{1*}, L^{2*} (Section 5).
PAPER_K = np.array(
    [
        [0.079, 0.090, -0.335, 0.167, -0.129, 0.039, 0.067, 0.018],
        [0.182, 0.069, 1.217, 0.168, -0.108, -0.032, -0.231, -0.509],
    ]
)
PAPER_L = np.array([0.146, 0.064])


def test_the_paper_table_to_three_decimals(paper):
    eq = paper.solve(50)
    k1 = eq.stages[0].k
    assert k1.shape == (2, 8)
    np.testing.assert_array_equal(np.round(k1, 3), PAPER_K)
    np.testing.assert_array_equal(np.round(eq.stages[0].l, 3), PAPER_L)
    # K^{1*} is player 1's row, K^{2*} player 2's: result.stages[0].k[i].
    np.testing.assert_array_equal(eq.stages[0].k[1], k1[1])


def test_the_paper_table_equals_the_command_line(paper):
    _, doc = cli_json("solve", PROBLEM, "--horizon", "50")
    eq = paper.solve(50)
    first = doc["stages"][0]
    np.testing.assert_array_equal(eq.stages[0].k, np.array(first["k"]))
    np.testing.assert_array_equal(eq.stages[0].l, np.array(first["l"]))
    np.testing.assert_array_equal(eq.cost, np.array(doc["cost"]))
    assert eq.horizon == 50 and len(eq.stages) == 50
    assert eq.stages[49].k.shape == (2, 8 + 49 * 2)


def test_a_problem_built_from_numpy_arrays_solves_to_the_same_bits():
    problem = ddgame.Problem(**paper_arrays())
    _, doc = cli_json("solve", PROBLEM, "--horizon", "50")
    assert problem.solve(50).to_dict() == doc
    assert problem.sweep(50).to_dict() == ddgame.load(PROBLEM).sweep(50).to_dict()
    assert problem.to_dict() == ddgame.load(PROBLEM).to_dict()


def test_dicts_stand_for_players_and_the_system():
    parts = paper_arrays()
    parts["players"] = [
        {"inputs": p.inputs, "q": p.q, "r": p.r, "discount": p.discount, "reference": p.reference}
        for p in parts["players"]
    ]
    s = parts["system"]
    parts["system"] = {"a": s.a, "b": s.b, "c": s.c, "d": s.d, "x1": s.x1}
    parts["data"] = [{"u": u, "y": y} for u, y in parts["data"]]
    problem = ddgame.Problem(**parts)
    assert [p.name for p in problem.players] == ["player 1", "player 2"]
    assert problem.solve(50).to_dict() == ddgame.load(PROBLEM).solve(50).to_dict()


def test_the_known_game_and_the_sweep_approach_each_other(paper):
    known = paper.known(infinite=True)
    sweep = paper.sweep(50)
    assert sweep.settled_horizon == 10 and sweep.selected_horizon == 3
    np.testing.assert_allclose(sweep.horizons[-1].closed_loop_cost, known.cost, rtol=1e-5)
    np.testing.assert_allclose(sweep.known_cost, known.cost, rtol=0, atol=0)
