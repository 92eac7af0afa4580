"""The figures on matplotlib: the paper's Figures 1 and 2 and the singular values of the check."""

from __future__ import annotations

import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

import ddgame.plot  # noqa: E402


@pytest.fixture(scope="module")
def sweep(paper):
    return paper.sweep(50)


def test_gains_is_figure_1(sweep, tmp_path):
    fig = ddgame.plot.gains(sweep)
    assert isinstance(fig, matplotlib.figure.Figure)
    axes = fig.get_axes()
    assert len(axes) == 4  # K and L panels for each of the two players
    assert len(axes[0].get_lines()) == 8 + 1  # eight K components and the selected horizon
    assert axes[0].get_title(loc="left").startswith("player 1: K^i_1(T)")
    fig.savefig(tmp_path / "gains.png")
    plt.close(fig)


def test_costs_is_figure_2(sweep, tmp_path):
    fig = ddgame.plot.costs(sweep)
    (ax,) = fig.get_axes()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "player 1" in labels and "player 2: J^i(x1), known game" in labels
    assert "divergent" in labels
    fig.savefig(tmp_path / "costs.png")
    plt.close(fig)


def test_singular_values_of_the_check(paper, tmp_path):
    fig = ddgame.plot.singular_values(paper.check())
    (ax,) = fig.get_axes()
    assert ax.get_yscale() == "log"
    assert "rank 9" in ax.get_title()
    fig.savefig(tmp_path / "sv.png")
    plt.close(fig)


def test_a_report_draws_both(paper):
    report = paper.report(t_max=10)
    for fig in (
        ddgame.plot.gains(report),
        ddgame.plot.costs(report),
        ddgame.plot.singular_values(report),
    ):
        assert isinstance(fig, matplotlib.figure.Figure)
        plt.close(fig)
