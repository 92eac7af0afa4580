"""Arrays in every layout, read without a copy where the layout allows, and bad arguments raising
the right exception with the field named (never a crash of the interpreter)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import paper_arrays

import ddgame
from ddgame import _ddgame


def address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


@pytest.fixture
def parts():
    return paper_arrays()


@pytest.fixture(scope="module")
def reference():
    return ddgame.Problem(**paper_arrays()).solve(20).to_dict()


# ---------------------------------------------------------------------------------------------
# layouts


def test_fortran_ordered_float64_arrays_are_read_in_place(parts, reference):
    u, y = parts["data"][0]
    uf, yf = np.asfortranarray(u), np.asfortranarray(y)
    parts["data"] = [(uf, yf)]
    problem = ddgame.Problem(**parts)
    assert problem._game.data_pointers() == [(address(uf), address(yf))]
    assert problem.data[0][0] is uf and problem.data[0][1] is yf
    assert problem.solve(20).to_dict() == reference


def test_a_single_column_in_c_order_is_read_in_place(parts):
    # One player with one input and one output: u and y are single columns.
    u, y = parts["data"][0]
    uc = np.ascontiguousarray(u[:, :1])
    yc = np.ascontiguousarray(y[:, :1])
    assert uc.flags.c_contiguous and uc.flags.f_contiguous
    problem = ddgame.Problem(
        t_ini=2,
        players=[ddgame.Player(inputs=1, q=[[1.0]], r=[[[1.0]]], discount=0.9, reference=[0.0])],
        data=[(uc, yc)],
        initial=(np.zeros((2, 1)), np.zeros((2, 1))),
    )
    assert problem._game.data_pointers() == [(address(uc), address(yc))]


def test_other_layouts_are_copied_once_into_column_major_order(parts, reference):
    u, y = parts["data"][0]
    assert u.flags.c_contiguous and not u.flags.f_contiguous
    problem = ddgame.Problem(**parts)
    ((pu, py_),) = problem._game.data_pointers()
    cu, cy = problem.data[0]
    assert pu != address(u) and pu == address(cu) and cu.flags.f_contiguous
    assert py_ == address(cy) and cy.flags.f_contiguous
    np.testing.assert_array_equal(cu, u)
    assert not cu.flags.writeable  # the copy is the problem's own
    assert problem.solve(20).to_dict() == reference


def test_strided_views_and_other_dtypes_give_the_same_numbers(parts, reference):
    u, y = parts["data"][0]
    wide_u = np.zeros((u.shape[0], 4))
    wide_u[:, ::2] = u
    view = wide_u[:, ::2]
    assert not view.flags.c_contiguous and not view.flags.f_contiguous
    big_endian = y.astype(">f8")
    parts["data"] = [(view, big_endian)]
    assert ddgame.Problem(**parts).solve(20).to_dict() == reference
    # Integer data are converted exactly.
    ints = np.arange(1000, dtype=np.int32).reshape(500, 2) % 7 - 3
    parts["data"] = [(ints, y)]
    problem = ddgame.Problem(**parts)
    np.testing.assert_array_equal(problem.data[0][0], ints.astype(float))


def test_lists_and_dataframes_are_arrays_too(parts, reference):
    pd = pytest.importorskip("pandas")
    u, y = parts["data"][0]
    parts["data"] = [(u.tolist(), pd.DataFrame(y))]
    parts["initial"] = tuple(a.tolist() for a in parts["initial"])
    assert ddgame.Problem(**parts).solve(20).to_dict() == reference


def test_trajectories_of_different_lengths(parts):
    u, y = parts["data"][0]
    parts["data"] = [(u[:200], y[:200]), (u[200:450], y[200:450]), (u[450:], y[450:])]
    problem = ddgame.Problem(
        **parts,
    )
    assert [a.shape[0] for a, _ in problem.data] == [200, 250, 50]
    assert problem.check().order == 3


# ---------------------------------------------------------------------------------------------
# bad arrays


def raises_input(match: str):
    return pytest.raises(ddgame.InputError, match=match)


def test_nan_names_the_field_and_the_entry(parts):
    u, y = parts["data"][0]
    y = y.copy()
    y[17, 1] = np.nan
    parts["data"] = [(u, y)]
    with raises_input(r"^data\[0\]\.y: entry \[17\]\[1\] is not a finite number$"):
        ddgame.Problem(**parts)
    parts["data"] = [(u, y.copy())]
    parts["data"][0][1][17, 1] = 1.0
    q = parts["players"][1].q.copy()
    q[0, 0] = np.inf
    parts["players"][1] = ddgame.Player(1, q, parts["players"][1].r, 0.9, [0.4, -0.3])
    with raises_input(r"^players\[1\]\.q: entry \[0\]\[0\] is not a finite number$"):
        ddgame.Problem(**parts)


def test_wrong_shapes_name_the_field(parts):
    u, y = parts["data"][0]
    bad = dict(parts, data=[(u[:, :1], y)])
    with raises_input(r"^data\[0\]\.u: rows have 1 entries, expected m = Σ inputs = 2$"):
        ddgame.Problem(**bad)
    bad = dict(parts, data=[(u, y[:-1])])
    with raises_input(r"^data\[0\]: u has 500 rows but y has 499$"):
        ddgame.Problem(**bad)
    bad = dict(parts, data=[(u.ravel(), y)])
    with raises_input(
        r"^data\[0\]\.u: expected a 2-D array \(time steps × channels\), got an array of shape \(1000,\)$"
    ):
        ddgame.Problem(**bad)
    bad = dict(parts, initial=(parts["initial"][0][:1], parts["initial"][1]))
    with raises_input(r"^initial\.u: has 1 rows, expected t_ini = 2$"):
        ddgame.Problem(**bad)
    p0 = parts["players"][0]
    bad = dict(
        parts, players=[ddgame.Player(1, p0.q[0], p0.r, 0.8, p0.reference), parts["players"][1]]
    )
    with raises_input(r"^players\[0\]\.q: expected a 2-D array, got an array of shape \(2,\)$"):
        ddgame.Problem(**bad)
    s = parts["system"]
    bad = dict(parts, system=ddgame.System(s.a, s.b[:, :1], s.c, s.d))
    with raises_input(r"^system\.b: is 3×1, expected 3×2$"):
        ddgame.Problem(**bad)


def test_wrong_dtypes_name_the_field(parts):
    u, y = parts["data"][0]
    for bad_u in (u.astype(complex), u.astype(str), u.astype(object), u > 0):
        with raises_input(r"^data\[0\]\.u: an array of dtype \S+ is not real numbers"):
            ddgame.Problem(**dict(parts, data=[(bad_u, y)]))
    with raises_input(r"^players\[0\]\.discount: expected a number, got"):
        p0 = parts["players"][0]
        ddgame.Problem(
            **dict(
                parts,
                players=[ddgame.Player(1, p0.q, p0.r, "0.8", p0.reference), parts["players"][1]],
            )
        )
    with raises_input(r"^t_ini: expected an integer ≥ 0, got 2.5$"):
        ddgame.Problem(**dict(parts, t_ini=2.5))
    with raises_input(r"^data\[0\]\.u: expected a 2-D array \(time steps × channels\), got a"):
        ddgame.Problem(**dict(parts, data=[([[1, 2], [3]], y)]))


def test_rule_violations_read_as_in_the_problem_file(parts):
    p0 = parts["players"][0]
    q = np.array([[2.0, 0.3], [0.2, 2.0]])
    with raises_input(r"^players\[0\]\.q: is not symmetric"):
        ddgame.Problem(
            **dict(
                parts, players=[ddgame.Player(1, q, p0.r, 0.8, p0.reference), parts["players"][1]]
            )
        )
    with raises_input(r"^players\[0\]\.discount: is 1.5, must satisfy 0 < discount ≤ 1$"):
        ddgame.Problem(
            **dict(
                parts,
                players=[ddgame.Player(1, p0.q, p0.r, 1.5, p0.reference), parts["players"][1]],
            )
        )
    with raises_input(r"^players\[1\]\.r: has 1 matrices, expected one per player \(2\)$"):
        p1 = parts["players"][1]
        ddgame.Problem(
            **dict(parts, players=[p0, ddgame.Player(1, p1.q, p1.r[:1], 0.9, p1.reference)])
        )
    with raises_input(r"^data: at least one offline trajectory is needed$"):
        ddgame.Problem(**dict(parts, data=[]))


def test_malformed_structures_name_the_field(parts):
    p0 = {"inputs": 1, "q": np.eye(2), "r": [np.eye(1), np.eye(1)], "discount": 0.8}
    with raises_input(r"^players\[0\]\.reference: missing"):
        ddgame.Problem(**dict(parts, players=[p0, parts["players"][1]]))
    with raises_input(
        r"^players\[0\]\.qq: no such field \(fields: name, inputs, q, r, discount, reference, objective\)$"
    ):
        ddgame.Problem(
            **dict(parts, players=[dict(p0, reference=[0, 0], qq=1), parts["players"][1]])
        )
    with raises_input(r"^data\[0\]: expected a pair \(u, y\)"):
        ddgame.Problem(**dict(parts, data=[parts["data"][0][0]]))
    with raises_input(r"^players: expected a list of players$"):
        ddgame.Problem(**dict(parts, players="two"))
    with raises_input(r"^system: expected a System or a dict"):
        ddgame.Problem(**dict(parts, system=3))


# ---------------------------------------------------------------------------------------------
# bad options and the engine's guard


def test_unknown_options_are_refused_by_name(paper):
    with raises_input(r"^t_maxx: no such option \(options: .*\bt_max\b"):
        paper.sweep(10, t_maxx=3)
    with raises_input(r"^horizn: no such option"):
        paper.solve(10, horizn=3)


def test_option_values_of_the_wrong_type_name_the_option(paper):
    with raises_input(r"^horizon: invalid type: string \"x\", expected usize$"):
        paper.solve("x")
    with raises_input(r"^method: unknown variant `forward`, expected one of `auto`, `window`, `backward`$"):
        paper.sweep(10, method="forward")
    with raises_input(r"^rank_tol: NaN is not a finite number$"):
        paper.check(rank_tol=float("nan"))
    with raises_input(r"^horizon: invalid value: integer `-3`, expected usize$"):
        paper.solve(-3)
    # numpy scalars are numbers.
    assert paper.solve(np.int64(5)).horizon == 5
    assert paper.check(rank_tol=np.float64(1e-10)).order == 3


def test_a_panic_in_the_engine_becomes_an_exception():
    with pytest.raises(
        ddgame.Error, match=r"^internal error \(a bug in ddgame, please report it\): a test panic$"
    ) as e:
        _ddgame._panic_for_test()
    assert type(e.value) is ddgame.Error
    assert e.value.kind == "internal"
