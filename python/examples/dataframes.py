"""A DataFrame round trip: offline data simulated from the paper's system, out as pandas
frames, written to CSV, read back with pandas into a new problem (columns chosen by name as in
the problem file's data files), and also named by a problem file that the command line reads;
every route gives the same equilibrium, bit for bit, and the sweep comes back as a frame.

    python python/examples/dataframes.py
"""

import json
import tempfile
from pathlib import Path

import pandas as pd

import ddgame

ROOT = Path(__file__).resolve().parents[2]

# Two trajectories of different lengths from the paper's known system.
problem = ddgame.simulate(ROOT / "testdata" / "paper" / "system.json", [300, 200], seed=7)
reference = problem.solve(30).to_dict()

with tempfile.TemporaryDirectory() as tmp:
    tmp = Path(tmp)
    frames = problem.data_frames(u_columns=["u1", "u2"], y_columns=["y1", "y2"])
    for s, frame in enumerate(frames):
        frame.insert(0, "t", range(1, len(frame) + 1))  # a column the problem does not use
        frame.to_csv(tmp / f"w{s}.csv", index=False)
    print(frames[0].head(3).to_string())

    # Back from CSV through pandas: DataFrames with columns selected by name.
    read = [pd.read_csv(tmp / f"w{s}.csv") for s in range(len(frames))]
    again = ddgame.Problem(
        problem.t_ini,
        problem.players,
        read,
        problem.initial,
        problem.system,
        u_columns=["u1", "u2"],
        y_columns=["y1", "y2"],
    )
    assert again.solve(30).to_dict() == reference

    # The same CSV files named by a problem file, as the command line reads them.
    spec = problem.to_dict()
    spec["data"] = [
        {"file": f"w{s}.csv", "u_columns": ["u1", "u2"], "y_columns": ["y1", "y2"]}
        for s in range(len(frames))
    ]
    (tmp / "problem.json").write_text(json.dumps(spec, indent=2))
    from_file = ddgame.load(tmp / "problem.json")
    assert from_file.solve(30).to_dict() == reference

    # Results out as a frame, through CSV and back.
    sweep = again.sweep(30).to_frame(source="csv")
    sweep.to_csv(tmp / "sweep.csv", index=False)
    back = pd.read_csv(tmp / "sweep.csv")
    pd.testing.assert_frame_equal(back, sweep, check_dtype=False)

print(sweep[["horizon", "k1[0][0]", "l1[0]", "closed_loop_cost[0]", "divergent"]].tail(3))
print("frames -> CSV -> frames, and CSV named by a problem file: the same equilibrium, bit for bit")
