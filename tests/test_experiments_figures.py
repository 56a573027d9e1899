"""Figures: axes, scales, labels and the across-seed statistics they draw."""

from __future__ import annotations

import numpy as np

from quadnav.experiments import figures
from quadnav.experiments.figures import _moving_mean
from quadnav.worlds import paper_world


def test_moving_mean_exact() -> None:
    values = np.array([0.0, 0.0, 3.0, 0.0, 0.0])
    assert _moving_mean(values, 3).tolist() == [0.0, 1.0, 1.0, 1.0, 0.0]
    assert _moving_mean(values, 1) is values


def test_loss_figure_geometric_mean_of_seeds() -> None:
    seeds = [np.array([1.0, 100.0, 1e-2]), np.array([100.0, 1.0, 1.0, 5.0])]
    fig = figures.loss_figure({"standard": seeds})
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    assert "epoch" in ax.get_xlabel() and "loss" in ax.get_ylabel()
    mean_line = [line for line in ax.get_lines() if line.get_label().startswith("standard")]
    assert len(mean_line) == 1  # the seeds' thin lines carry no legend entry
    np.testing.assert_allclose(mean_line[0].get_ydata(), [10.0, 10.0, 0.1])


def test_success_figure_mean_over_seeds() -> None:
    runs = {"persistent": [[True] * 5 + [False] * 5, [True] * 10]}
    ax = figures.success_figure(runs).axes[0]
    line = next(line for line in ax.get_lines() if line.get_label().startswith("persistent"))
    assert line.get_xdata().tolist() == [5, 10]
    assert line.get_ydata().tolist() == [100.0, 50.0]
    assert "%" in ax.get_ylabel() and ax.get_title()


def test_overview_has_three_panels() -> None:
    path = np.array([[-1.5, -1.5, 0.5], [2.0, 0.0, 1.5]])
    fig = figures.overview_figure(paper_world(), {"standard": [np.ones(3)]},
                                  {"standard": [[True] * 5]}, {"standard (seed 0)": path}, "t")
    assert len(fig.axes) == 3 and fig.axes[2].name == "3d"
    labels = [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    assert "standard (seed 0)" in labels
