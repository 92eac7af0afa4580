"""pandas DataFrames wherever arrays are accepted, columns chosen as in the problem file's data
files (`u_columns`/`y_columns`: header names, a range [start, end] or {"indices": [...]})."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PROBLEM, paper_arrays

import ddgame

pd = pytest.importorskip("pandas")


@pytest.fixture
def frame():
    u, y = paper_arrays()["data"][0]
    return pd.DataFrame(
        {"t": np.arange(500), "u1": u[:, 0], "y1": y[:, 0], "u2": u[:, 1], "y2": y[:, 1]}
    )


@pytest.fixture(scope="module")
def reference():
    return ddgame.load(PROBLEM).solve(30).to_dict()


def test_columns_by_name(frame, reference):
    parts = paper_arrays()
    parts["data"] = [frame]
    problem = ddgame.Problem(**parts, u_columns=["u1", "u2"], y_columns=["y1", "y2"])
    assert problem.solve(30).to_dict() == reference


def test_columns_per_entry_and_by_range(frame, reference):
    parts = paper_arrays()
    ordered = frame[["t", "u1", "u2", "y1", "y2"]]
    parts["data"] = [{"frame": ordered, "u_columns": [1, 3], "y_columns": ["y1", "y2"]}]
    assert ddgame.Problem(**parts).solve(30).to_dict() == reference


def test_columns_by_an_index_list(frame, reference):
    parts = paper_arrays()
    # The frame's columns are t, u1, y1, u2, y2: u is columns 1 and 3, y columns 2 and 4.
    by_index = {"frame": frame, "u_columns": {"indices": [1, 3]}, "y_columns": {"indices": [2, 4]}}
    parts["data"] = [by_index]
    assert ddgame.Problem(**parts).solve(30).to_dict() == reference
    parts["data"] = [{"frame": frame, "u_columns": {"indices": [1, 5]}, "y_columns": [2, 4]}]
    with pytest.raises(ddgame.InputError, match=r"names column 5, past the last column"):
        ddgame.Problem(**parts)


def test_the_initial_window_from_frames(frame, reference):
    parts = paper_arrays()
    u_ini, y_ini = parts["initial"]
    parts["initial"] = (pd.DataFrame(u_ini), pd.DataFrame(y_ini))
    parts["data"] = [frame]
    problem = ddgame.Problem(**parts, u_columns=["u1", "u2"], y_columns=["y1", "y2"])
    assert problem.solve(30).to_dict() == reference


def test_data_frames_round_trip(paper, reference):
    frames = paper.data_frames()
    assert list(frames[0].columns) == ["u1", "u2", "y1", "y2"]
    parts = paper_arrays()
    parts["data"] = frames
    back = ddgame.Problem(**parts, u_columns=["u1", "u2"], y_columns=["y1", "y2"])
    assert back.solve(30).to_dict() == reference
    named = paper.data_frames(u_columns=["a", "b"], y_columns=["c", "d"])
    assert list(named[0].columns) == ["a", "b", "c", "d"]


def test_a_csv_written_from_a_frame_reads_back_through_the_problem_file(paper, tmp_path, reference):
    paper.data_frames()[0].to_csv(tmp_path / "w.csv", index=False)
    d = json.loads(paper.to_json())
    d["data"] = [{"file": "w.csv", "u_columns": ["u1", "u2"], "y_columns": ["y1", "y2"]}]
    (tmp_path / "p.json").write_text(json.dumps(d))
    assert ddgame.load(tmp_path / "p.json").solve(30).to_dict() == reference
    assert ddgame.Problem.from_dict(d, base_dir=tmp_path).solve(30).to_dict() == reference


def test_missing_columns_name_the_field(frame):
    parts = paper_arrays()
    parts["data"] = [frame]
    with pytest.raises(
        ddgame.InputError,
        match=r'^data\[0\]\.y_columns: no column named "y3" in the DataFrame \(it has "t", "u1", "y1", "u2", "y2"\)$',
    ):
        ddgame.Problem(**parts, u_columns=["u1", "u2"], y_columns=["y1", "y3"])
    with pytest.raises(
        ddgame.InputError, match=r"^data\[0\]\.u_columns: a DataFrame needs u_columns"
    ):
        ddgame.Problem(**parts, y_columns=["y1", "y2"])
    with pytest.raises(
        ddgame.InputError,
        match=r"^data\[0\]\.u_columns \[3, 9\] reaches past the last column: the DataFrame has 5 columns",
    ):
        ddgame.Problem(**parts, u_columns=[3, 9], y_columns=["y1", "y2"])
    with pytest.raises(
        ddgame.InputError, match=r"^data\[0\]\.u: rows have 1 entries, expected m = Σ inputs = 2$"
    ):
        ddgame.Problem(**parts, u_columns=["u1"], y_columns=["y1", "y2"])


def test_non_numeric_columns_name_the_field(frame):
    parts = paper_arrays()
    frame["u2"] = frame["u2"].astype(str)
    parts["data"] = [frame]
    with pytest.raises(
        ddgame.InputError, match=r"^data\[0\]\.u: an array of dtype object is not real numbers"
    ):
        ddgame.Problem(**parts, u_columns=["u1", "u2"], y_columns=["y1", "y2"])
