"""Problems, results and errors pickle, so they travel to worker processes."""

from __future__ import annotations

import pickle
import struct

import numpy as np
import pytest
from conftest import paper_arrays

import ddgame


def roundtrip(x):
    return pickle.loads(pickle.dumps(x, protocol=pickle.HIGHEST_PROTOCOL))


def test_a_loaded_problem_round_trips(paper):
    back = roundtrip(paper)
    assert isinstance(back, ddgame.Problem)
    assert back.to_json() == paper.to_json()
    assert back.solve(30).to_dict() == paper.solve(30).to_dict()
    # The data arrive as column-major arrays and are read in place again.
    u, y = back.data[0]
    assert u.flags.f_contiguous
    assert back._game.data_pointers() == [
        (u.__array_interface__["data"][0], y.__array_interface__["data"][0])
    ]


def test_a_problem_from_arrays_round_trips_with_its_system_and_references():
    parts = paper_arrays()
    p1 = parts["players"][1]
    per_stage = np.column_stack([np.linspace(0, 1, 40), np.linspace(1, 0, 40)])
    parts["players"][1] = ddgame.Player(p1.inputs, p1.q, p1.r, p1.discount, per_stage, name="B")
    problem = ddgame.Problem(**parts)
    back = roundtrip(problem)
    assert back.to_dict() == problem.to_dict()
    np.testing.assert_array_equal(back.players[1].reference, per_stage)
    assert back.players[1].name == "B"
    assert back.system is not None
    assert back.solve(30).to_dict() == problem.solve(30).to_dict()


def bits(doc):
    if isinstance(doc, dict):
        return {k: bits(v) for k, v in doc.items()}
    if isinstance(doc, list):
        return [bits(v) for v in doc]
    if isinstance(doc, float):
        return struct.pack("<d", doc)
    return doc


@pytest.mark.parametrize(
    "call",
    [
        lambda p: p.check(),
        lambda p: p.solve(12, with_value=True),
        lambda p: p.known(horizon=9),
        lambda p: p.known(infinite=True),
        lambda p: p.sweep(20),
        lambda p: p.play([1, 1], steps=50),
        lambda p: p.report(t_max=15),
    ],
    ids=["check", "solve", "known", "known-infinite", "sweep", "play", "report"],
)
def test_every_result_round_trips_bit_for_bit(paper, call):
    result = call(paper)
    back = roundtrip(result)
    assert type(back) is type(result)
    assert back.kind == result.kind
    assert bits(back.to_dict()) == bits(result.to_dict())
    assert back.to_json() == result.to_json()


def test_results_keep_what_the_document_does_not_print(paper):
    check = roundtrip(paper.check())
    np.testing.assert_array_equal(
        check.probes[2].singular_values, paper.check().probes[2].singular_values
    )
    sweep = roundtrip(paper.sweep(10))
    assert sweep.players == (("player 1", 1), ("player 2", 1))
    report = paper.report(t_max=10)
    _ = report.check.probes  # built before pickling
    part = roundtrip(report.check)
    assert part.to_dict() == report.to_dict()["check"]
    assert part.probes[0].singular_values is not None
    assert roundtrip(report.sweep).to_dict() == report.to_dict()["sweep"]


def test_errors_round_trip(paper):
    with pytest.raises(ddgame.InputError) as e:
        paper.solve(500)
    back = roundtrip(e.value)
    assert type(back) is ddgame.InputError and str(back) == str(e.value)
