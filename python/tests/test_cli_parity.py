"""`to_dict()` is the command line's JSON document, key by key and number for number, for every
command on the bundled problems; `to_json()` is its text byte for byte; failures raise the
exception of the command line's exit status with its message."""

from __future__ import annotations

import json
import struct

import pytest
from conftest import PAPER, PROBLEM, cli, cli_error, cli_json, paper_simulation

import ddgame

PRINTED_D = PAPER / "problem-printed-d.json"


def bits_equal(a, b, path="$"):
    """Equal documents, floats compared by their bits (so -0.0 != 0.0 and NaN is caught)."""
    assert type(a) is type(b), f"{path}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{path}: keys {list(a)} vs {list(b)}"
        for k in a:
            bits_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: {len(a)} vs {len(b)} entries"
        for k, (x, y) in enumerate(zip(a, b)):
            bits_equal(x, y, f"{path}[{k}]")
    elif isinstance(a, float):
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


CASES = [
    # (name, CLI arguments after the file, Python call)
    ("check", ["check"], lambda p: p.check()),
    (
        "check l_max",
        ["check", "--l-max", "20", "--rank-tol", "1e-10"],
        lambda p: p.check(l_max=20, rank_tol=1e-10),
    ),
    ("solve", ["solve", "--horizon", "50"], lambda p: p.solve(50)),
    (
        "solve value",
        ["solve", "--horizon", "7", "--with-value"],
        lambda p: p.solve(7, with_value=True),
    ),
    ("known horizon", ["known", "--horizon", "50"], lambda p: p.known(horizon=50)),
    ("known infinite", ["known", "--infinite"], lambda p: p.known(infinite=True)),
    ("sweep window", ["sweep", "--t-max", "50"], lambda p: p.sweep(50)),
    (
        "sweep backward",
        ["sweep", "--t-max", "30", "--method", "backward", "--tol", "0.005", "--steps", "300"],
        lambda p: p.sweep(30, method="backward", tol=0.005, steps=300),
    ),
    (
        "play",
        ["play", "--horizons", "10,20", "--steps", "200"],
        lambda p: p.play([10, 20], steps=200),
    ),
    (
        "play divergent",
        ["play", "--horizons", "1,1", "--steps", "5000"],
        lambda p: p.play([1, 1], steps=5000),
    ),
    ("verify", ["verify", "--horizon", "20"], lambda p: p.verify(20)),
    (
        "verify receding",
        ["verify", "--horizon", "15", "--receding"],
        lambda p: p.verify(15, receding=True),
    ),
    (
        "sweep null costs",
        ["sweep", "--t-max", "2", "--steps", "5000"],
        lambda p: p.sweep(2, steps=5000),
    ),
]


@pytest.mark.parametrize("name,args,call", CASES, ids=[c[0] for c in CASES])
def test_every_command_prints_what_to_dict_gives(paper, name, args, call):
    text, doc = cli_json(args[0], PROBLEM, *args[1:])
    result = call(paper)
    bits_equal(result.to_dict(), doc)
    assert result.to_json() == text


def test_verify_certifies_a_solve_written_by_the_command_line(paper, tmp_path):
    path = tmp_path / "s.json"
    code, _, err = cli("solve", PROBLEM, "--horizon", "12", "-o", path)
    assert code == 0, err
    _, doc = cli_json("verify", PROBLEM, "--profile", path)
    result = paper.verify(profile=path)
    bits_equal(result.to_dict(), doc)
    assert result.profile == "file" and result.horizon == 12
    for player in result.predictors["players"]:
        assert abs(player["regret"]) <= 1e-10 * max(abs(player["cost"]), 1.0)


def test_the_printed_d_problem_projected(tmp_path):
    problem = ddgame.load(PRINTED_D)
    text, doc = cli_json("check", PRINTED_D)
    bits_equal(problem.check().to_dict(), doc)
    text, doc = cli_json("solve", PRINTED_D, "--horizon", "20", "--project-initial")
    bits_equal(problem.solve(20, project_initial=True).to_dict(), doc)
    text, doc = cli_json("sweep", PRINTED_D, "--t-max", "20", "--project-initial")
    assert problem.sweep(20, project_initial=True).to_json() == text


def test_report_is_report_json(paper, tmp_path):
    code, out, err = cli("report", PROBLEM, "--t-max", "30", "--out-dir", tmp_path)
    assert code == 0, err
    doc = json.loads((tmp_path / "report.json").read_text())
    report = paper.report(t_max=30)
    bits_equal(report.to_dict(), doc)
    assert report.to_json() == (tmp_path / "report.json").read_text()
    bits_equal(report.check.to_dict(), doc["check"])
    bits_equal(report.sweep.to_dict(), doc["sweep"])


@pytest.mark.parametrize("system", ["system.json", "system-printed-d.json"])
def test_simulate_gives_the_problem_file(system):
    args = [
        "--lengths",
        "500,120",
        "--seed",
        "1",
        "--range",
        "5",
        "--initial-state=-1,-1,-1",
        "--keep-initial-inputs",
    ]
    text, doc = cli_json("simulate", PAPER / system, *args)
    problem = paper_simulation([500, 120], system)
    bits_equal(problem.to_dict(), doc)
    assert problem.to_json() == text


def test_simulate_on_a_problem_matches_the_command_line(paper):
    text, doc = cli_json("simulate", PROBLEM, "--lengths", "300", "--seed", "4")
    sim = paper.simulate(300, seed=4)
    bits_equal(sim.to_dict(), doc)
    # The bundled problem is the justfile's simulation of its system.
    assert paper_simulation(500).to_json() == PROBLEM.read_text()


ERRORS = [
    (["solve", PRINTED_D, "--horizon", "50"], lambda: ddgame.load(PRINTED_D).solve(50), 2),
    (["solve", PROBLEM, "--horizon", "500"], lambda: ddgame.load(PROBLEM).solve(500), 2),
    (["sweep", PROBLEM, "--t-max", "200"], lambda: ddgame.load(PROBLEM).sweep(200), 2),
    (["play", PROBLEM, "--horizons", "3"], lambda: ddgame.load(PROBLEM).play([3]), 2),
    (["check", PROBLEM, "--rank-tol", "-1"], lambda: ddgame.load(PROBLEM).check(rank_tol=-1), 2),
    (
        ["sweep", PROBLEM, "--t-max", "5", "--steps", "0"],
        lambda: ddgame.load(PROBLEM).sweep(5, steps=0),
        2,
    ),
    (
        ["sweep", PROBLEM, "--t-max", "5", "--tol", "-0.5"],
        lambda: ddgame.load(PROBLEM).sweep(5, tol=-0.5),
        2,
    ),
    (
        ["solve", PROBLEM, "--horizon", "5", "--max-condition", "1.0001"],
        lambda: ddgame.load(PROBLEM).solve(5, max_condition=1.0001),
        1,
    ),
    (
        ["known", PROBLEM, "--infinite", "--max-iter", "3"],
        lambda: ddgame.load(PROBLEM).known(infinite=True, max_iter=3),
        1,
    ),
    (
        ["known", PAPER / "missing.json", "--horizon", "3"],
        lambda: ddgame.load(PAPER / "missing.json"),
        2,
    ),
    (["simulate", PROBLEM, "--lengths", "0"], lambda: ddgame.load(PROBLEM).simulate([0]), 2),
]


@pytest.mark.parametrize(
    "args,call,status", ERRORS, ids=[" ".join(map(str, e[0][:1] + e[0][2:])) for e in ERRORS]
)
def test_failures_raise_the_command_lines_message(args, call, status):
    code, message = cli_error(*args)
    assert code == status
    expected = ddgame.InputError if status == 2 else ddgame.NumericalError
    with pytest.raises(expected) as e:
        call()
    assert str(e.value) == message
    assert e.value.exit_status == status
    assert isinstance(e.value, ddgame.Error)
