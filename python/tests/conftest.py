"""Shared fixtures: the repository's paths, the release binary of the command line, the paper's
problem, and one 2-worker Dask LocalCluster for the batch tests."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path
from typing import Tuple

import pytest

import ddgame

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "examples"))
import paper as paper_example  # noqa: E402 - examples/paper.py, found through the path above

PAPER = ROOT / "testdata" / "paper"
PROBLEM = PAPER / "problem.json"


def ddgame_bin() -> Path:
    """The command line's release binary: $DDGAME_BIN (set by .ci/run), else target/release."""
    path = Path(os.environ.get("DDGAME_BIN") or ROOT / "target" / "release" / "ddgame")
    if not path.exists():
        pytest.fail(
            f"the ddgame binary is not at {path}: build it with `cargo build --release -p "
            "ddgame-cli` or point DDGAME_BIN at it"
        )
    return path


def cli(*args: str) -> Tuple[int, str, str]:
    """Runs the command line: (exit status, stdout, stderr)."""
    r = subprocess.run(
        [str(ddgame_bin()), *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    return r.returncode, r.stdout, r.stderr


def cli_json(*args: str) -> Tuple[str, dict]:
    """The command line's JSON output (text and parsed); fails the test on a non-zero exit."""
    code, out, err = cli(*args)
    assert code == 0, f"ddgame {' '.join(args)} exited {code}: {err}"
    return out, json.loads(out)


def cli_error(*args: str) -> Tuple[int, str]:
    """The command line's exit status and message (what follows `error: `)."""
    code, out, err = cli(*args)
    assert code != 0, f"ddgame {' '.join(args)} succeeded"
    lines = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(lines) == 1, err
    return code, lines[0][len("error: ") :]


def paper_simulation(lengths, system: str = "system.json") -> ddgame.Problem:
    """The justfile's simulation of the paper's system (`just testdata`), for any lengths."""
    return ddgame.simulate(
        PAPER / system,
        lengths,
        seed=1,
        range=5,
        initial_state=[-1, -1, -1],
        keep_initial_inputs=True,
    )


@pytest.fixture(scope="session")
def paper() -> ddgame.Problem:
    return ddgame.load(PROBLEM)


@pytest.fixture(scope="session")
def cluster():
    """A Dask LocalCluster with 2 worker processes of one thread each, and its client."""
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def paper_arrays() -> dict:
    """The paper's problem file read with json into numpy arrays (examples/paper.py's parts),
    the offline data in C order, so that they are copied: the parts of a Problem."""
    import numpy as np

    parts = paper_example.parts(PROBLEM)
    parts["data"] = [(np.ascontiguousarray(u), np.ascontiguousarray(y)) for u, y in parts["data"]]
    return parts
