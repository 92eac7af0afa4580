"""Writes the peer problem files of this folder (numpy only): python3 generate.py

duopoly.json: QuantEcon's lecture "Markov Perfect Equilibrium", duopoly with a0 = 10, a1 = 2,
beta = 0.96, gamma = 12. State x = (1, q1, q2), u_i = q_{i,t+1} - q_{i,t}, y = x (C = I, D = 0).
Firm i maximizes sum_t beta^t (p q_i - gamma u_i^2), p = a0 - a1 (q1 + q2); as a ddgame payoff
1/2 sum [y'Q^i y + u_i R^ii u_i]: Q^i = -2 R_i (nnash's R_i) and R^ii = -2 gamma.

judd.json: the Judd (1990) inventory game of QuantEcon's test suite (test_lqnash.py, test_nnash),
beta = 1, the constant kept as the third state. nnash's loss terms x'r x + 2x'w u_i + u_i'q u_i
+ u_j's u_j + 2u_j'm u_i are payoffs there (q negative definite); with y = (x, u_1, u_2) they
are 1/2 y'Q^i y + 1/2 u_i'R^ii u_i, Q^i = 2 [[r, w, 0], [w', 0, m'], [0, m, s]] (player 1's
blocks; player 2's mirrored) and R^ii = 2q.

Offline data start from states whose constant entry is 1 (so the data excite it) with inputs
uniform in [-1, 1] from a fixed seed.
"""
import json
import numpy as np


def simulate(a, b, c, d, x0, u):
    x, ys = x0.copy(), []
    for ut in u:
        ys.append(c @ x + d @ ut)
        x = a @ x + b @ ut
    return np.array(ys), x


def rows(m):
    return [list(map(float, r)) for r in np.atleast_2d(m)]


def duopoly():
    a0, a1, beta, gamma = 10.0, 2.0, 0.96, 12.0
    a = np.eye(3)
    b = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    c, d = np.eye(3), np.zeros((3, 2))
    r1 = np.array([[0, -a0 / 2, 0], [-a0 / 2, a1, a1 / 2], [0, a1 / 2, 0]])
    r2 = np.array([[0, 0, -a0 / 2], [0, 0, a1 / 2], [-a0 / 2, a1 / 2, a1]])
    rng = np.random.default_rng(29)
    u = rng.uniform(-1, 1, (400, 2))
    y, _ = simulate(a, b, c, d, np.array([1.0, 0.5, -0.5]), u)
    u_ini = np.array([[0.1, -0.2]])
    x0 = np.array([1.0, 0.9, 1.7])
    y_ini, x1 = simulate(a, b, c, d, x0, u_ini)
    players = [
        {"name": f"firm {i + 1}", "inputs": 1, "objective": "maximize",
         "q": rows(-2 * r), "r": [[[-2 * gamma if j == i else 0.0]] for j in range(2)],
         "discount": beta, "reference": [0.0, 0.0, 0.0]}
        for i, r in enumerate([r1, r2])
    ]
    return {
        "t_ini": 1, "players": players,
        "data": [{"u": rows(u), "y": rows(y)}],
        "initial": {"u": rows(u_ini), "y": rows(y_ini)},
        "system": {"a": rows(a), "b": rows(b), "c": rows(c), "d": rows(d), "x1": list(map(float, x1))},
    }


def judd():
    delta = 0.02
    dd = np.array([[-1, 0.5], [0.5, -1]])
    bb = np.array([25, 25])
    c1 = c2 = np.array([1, -2, 1])
    e1 = e2 = np.array([10, 10, 3])
    d1 = 1 - delta
    a = np.array([[d1, 0, -d1 * bb[0]], [0, d1, -d1 * bb[1]], [0, 0, 1]])
    b1 = d1 * np.array([[1, -dd[0, 0]], [0, -dd[1, 0]], [0, 0]])
    b2 = d1 * np.array([[0, -dd[0, 1]], [1, -dd[1, 1]], [0, 0]])
    r1 = -np.array([[0.5 * c1[2], 0, 0.5 * c1[1]], [0, 0, 0], [0.5 * c1[1], 0, c1[0]]])
    r2 = -np.array([[0, 0, 0], [0, 0.5 * c2[2], 0.5 * c2[1]], [0, 0.5 * c2[1], c2[0]]])
    q1 = np.array([[-0.5 * e1[2], 0], [0, dd[0, 0]]])
    q2 = np.array([[-0.5 * e2[2], 0], [0, dd[1, 1]]])
    s = np.zeros((2, 2))
    w1 = np.array([[0, 0], [0, 0], [-0.5 * e1[1], bb[0] / 2.0]])
    w2 = np.array([[0, 0], [0, 0], [-0.5 * e2[1], bb[1] / 2.0]])
    m1 = m2 = np.array([[0, 0], [0, dd[0, 1] / 2.0]])
    b = np.hstack([b1, b2])
    c = np.vstack([np.eye(3), np.zeros((4, 3))])
    d = np.vstack([np.zeros((3, 4)), np.eye(4)])
    z32, z22 = np.zeros((3, 2)), np.zeros((2, 2))
    # y = (x, u1, u2); player 1: [[r1, w1, 0], [w1', 0, m1'], [0, m1, s]].
    lam1 = np.block([[r1, w1, z32], [w1.T, z22, m1.T], [z32.T, m1, s]])
    # player 2: [[r2, 0, w2], [0, s, m2], [w2', m2', 0]].
    lam2 = np.block([[r2, z32, w2], [z32.T, s, m2], [w2.T, m2.T, z22]])
    rng = np.random.default_rng(1990)
    u = rng.uniform(-1, 1, (200, 4))
    y, _ = simulate(a, b, c, d, np.array([0.5, -0.5, 1.0]), u)
    u_ini = np.array([[0.1, -0.2, 0.3, 0.0]])
    x0 = np.array([1.0, 1.0, 1.0])
    y_ini, x1 = simulate(a, b, c, d, x0, u_ini)
    players = [
        {"name": f"firm {i + 1}", "inputs": 2, "objective": "maximize",
         "q": rows(2 * lam), "r": [rows(2 * q) if j == i else rows(z22) for j in range(2)],
         "discount": 1.0, "reference": [0.0] * 7}
        for i, (lam, q) in enumerate([(lam1, q1), (lam2, q2)])
    ]
    return {
        "t_ini": 1, "players": players,
        "data": [{"u": rows(u), "y": rows(y)}],
        "initial": {"u": rows(u_ini), "y": rows(y_ini)},
        "system": {"a": rows(a), "b": rows(b), "c": rows(c), "d": rows(d), "x1": list(map(float, x1))},
    }


if __name__ == "__main__":
    for name, make in [("duopoly", duopoly), ("judd", judd)]:
        with open(f"{name}.json", "w") as f:
            json.dump(make(), f, indent=1)
            f.write("\n")
