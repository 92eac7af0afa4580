"""The paper's Section 5 example end to end from numpy: the problem built from arrays read with
numpy from testdata/paper/problem.json, Algorithm 2 swept to T = 50, and the strategy of the
50-stage game printed: K^{1*}, K^{2*}, L^{1*}, L^{2*} (the paper's table).

    python python/examples/paper.py
"""

import json
from pathlib import Path

import numpy as np

import ddgame

ROOT = Path(__file__).resolve().parents[2]


def parts(path: Path) -> dict:
    """The arguments of ddgame.Problem from a problem file read with json: every matrix a numpy
    array, the offline data in Fortran order (which the engine reads in place)."""
    spec = json.loads(path.read_text())
    players = [
        ddgame.Player(
            inputs=p["inputs"],
            q=np.array(p["q"]),
            r=[np.array(r) for r in p["r"]],
            discount=p["discount"],
            reference=np.array(p["reference"]),
            name=p["name"],
        )
        for p in spec["players"]
    ]
    data = [(np.asfortranarray(w["u"]), np.asfortranarray(w["y"])) for w in spec["data"]]
    initial = (np.array(spec["initial"]["u"]), np.array(spec["initial"]["y"]))
    system = ddgame.System(**{k: np.array(v) for k, v in spec["system"].items()})
    return dict(t_ini=spec["t_ini"], players=players, data=data, initial=initial, system=system)


def main() -> None:
    problem = ddgame.Problem(**parts(ROOT / "testdata" / "paper" / "problem.json"))
    print(problem)

    check = problem.check()
    print(f"data: order n = {check.order}, lag = {check.lag}, t_limit = {check.t_limit}")

    sweep = problem.sweep(50)
    print(f"sweep T = 1..50: {sweep.message}")

    at_50 = sweep.horizons[49]
    np.set_printoptions(precision=3, suppress=True, floatmode="fixed")
    for i, p in enumerate(problem.players):
        print(f"{p.name}: K^{i + 1}* = {at_50.k1[i]}   L^{i + 1}* = {at_50.l1[i]:.3f}")
    print(f"closed-loop cost J~^i(50) = {at_50.closed_loop_cost}")
    print(f"known game J^i(x1)        = {sweep.known_cost}")

    # The paper's printed table, to its three decimals.
    PAPER_K = [
        [0.079, 0.090, -0.335, 0.167, -0.129, 0.039, 0.067, 0.018],
        [0.182, 0.069, 1.217, 0.168, -0.108, -0.032, -0.231, -0.509],
    ]
    assert np.array_equal(np.round(at_50.k1, 3), PAPER_K)
    assert np.array_equal(np.round(at_50.l1, 3), [0.146, 0.064])
    # The 50-stage game solved by Algorithm 1 has the same first-stage strategy.
    np.testing.assert_allclose(problem.solve(50).stages[0].k, at_50.k1, rtol=1e-9, atol=1e-12)
    print("the paper's K^{1*}, K^{2*}, L^{1*}, L^{2*}: reproduced")


if __name__ == "__main__":
    main()
