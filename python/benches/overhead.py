"""The Python package's overhead: `Problem.solve(50)` of the paper's example against the same
`ddgame_engine::solve` called from Rust (benches/examples/engine_solve.rs), in alternating
rounds of one run. Prints each side's per-solve time and the ratio Python / Rust.

    cargo build --release -p ddgame-benches --example engine_solve
    python python/benches/overhead.py [--rounds 40] [--reps 50] [--horizon 50]

Run it in an environment with ddgame installed (`pip install ./python`), on an otherwise idle
machine: each round times REPS solves in this process, then REPS in a fresh Rust process (warmed
up by three solves first). The ratio that counts is the median over rounds of each round's
Python median / the next Rust round's median (paired, so that a load that comes and goes on a
shared machine falls on both sides); the sides' medians and best rounds are printed beside it.
"""

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import ddgame

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "testdata" / "paper" / "problem.json"


def rust_round(binary: Path, horizon: int, reps: int) -> list:
    out = subprocess.run(
        [str(binary), str(PROBLEM), str(horizon), str(reps)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return [float(t) for t in out.split()]


def python_round(problem: ddgame.Problem, horizon: int, reps: int) -> list:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        problem.solve(horizon)
        times.append(time.perf_counter() - t)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--reps", type=int, default=50)
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument(
        "--binary",
        type=Path,
        default=Path(
            os.environ.get(
                "ENGINE_SOLVE_BIN", ROOT / "target" / "release" / "examples" / "engine_solve"
            )
        ),
    )
    a = ap.parse_args()
    if not a.binary.exists():
        sys.exit(
            f"{a.binary} is missing: cargo build --release -p ddgame-benches --example engine_solve"
        )
    problem = ddgame.load(PROBLEM)
    # The same document on both sides (the first solve also warms this process up).
    assert problem.solve(a.horizon).horizon == a.horizon
    python_round(problem, a.horizon, 3)
    py, rs = [], []
    for _ in range(a.rounds):
        py.append(statistics.median(python_round(problem, a.horizon, a.reps)))
        rs.append(statistics.median(rust_round(a.binary, a.horizon, a.reps)))
    p, r = statistics.median(py), statistics.median(rs)
    paired = statistics.median(a / b for a, b in zip(py, rs))
    print(
        f"solve --horizon {a.horizon} of the paper's example, {a.rounds} rounds × {a.reps} solves"
    )
    print(f"  Python Problem.solve : {p * 1e3:8.3f} ms (best round {min(py) * 1e3:.3f} ms)")
    print(f"  Rust engine solve    : {r * 1e3:8.3f} ms (best round {min(rs) * 1e3:.3f} ms)")
    print(f"  ratio Python / Rust  : {paired:.3f} (paired rounds; of the medians {p / r:.3f},")
    print(f"                         of the best rounds {min(py) / min(rs):.3f})")


if __name__ == "__main__":
    main()
