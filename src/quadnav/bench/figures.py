"""Benchmark figures: cost-ratio distributions, success rates, and a gallery of paths."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from quadnav.bench.runner import BenchRow
from quadnav.plots import ROCK_NOTE, draw_world, new_figure, show_paths_through_rock
from quadnav.worlds import World

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["cost_ratio_figure", "gallery_figure", "success_figure"]

_COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
           "tab:pink", "tab:olive", "tab:cyan", "tab:gray", "black", "gold", "navy", "lime",
           "maroon", "magenta"]
"""One colour per method, distinct for up to 16 methods (matplotlib's ten, then six more);
beyond that they repeat."""


def _order(rows: Sequence[BenchRow]) -> tuple[list[str], list[str]]:
    families = list(dict.fromkeys(r.family for r in rows))
    methods = list(dict.fromkeys(r.method for r in rows))
    return families, methods


def _color(methods: Sequence[str], method: str) -> str:
    return _COLORS[methods.index(method) % len(_COLORS)]


def _label(method: str) -> str:
    """A method's name in a figure: ``NAME:OPTION``, a path option cut to its file name
    (``sb3:runs/baselines-4min/dqn.zip`` → ``sb3:dqn.zip``)."""
    name, sep, option = method.partition(":")
    if not sep:
        return method
    return name + sep + option.replace("\\", "/").rsplit("/", 1)[-1]


def _labels(methods: Sequence[str]) -> list[str]:
    """The methods' figure names: :func:`_label`, or the full names where two would be
    the same (two runs' ``dqn.zip``)."""
    short = [_label(m) for m in methods]
    return short if len(set(short)) == len(short) else list(methods)


def cost_ratio_figure(rows: Sequence[BenchRow]) -> Figure:
    """Per family, a box per method of the successful rows' cost ÷ A* optimum
    (every row drawn as a point over it)."""
    families, methods = _order(rows)
    cols = min(len(families), 4)
    nrows = math.ceil(len(families) / cols)
    panel = max(3.4, 0.32 * len(methods))  # inches a family, wider for many methods
    # Constrained layout keeps the panels under the suptitle at any height (tight_layout
    # let the first row's titles run into it on a figure of five rows).
    fig, axes = new_figure(nrows, cols, figsize=(max(4.0, panel * cols), 3.9 * nrows),
                           squeeze=False, sharey=True, layout="constrained")
    for ax in axes.flat[len(families):]:
        ax.set_visible(False)
    rng = np.random.default_rng(0)  # jitter of the points only
    for ax, family in zip(axes.flat, families, strict=False):
        for x, method in enumerate(methods):
            ratios = [r.cost_ratio for r in rows if r.family == family and r.method == method
                      and r.success and math.isfinite(r.cost_ratio)]
            if not ratios:
                ax.text(x, 1.0, "no success", ha="center", va="bottom", fontsize=7,
                        color="0.4", rotation=90)
                continue
            color = _color(methods, method)
            ax.boxplot([ratios], positions=[x], widths=0.55, showfliers=False,
                       medianprops={"color": "k"}, boxprops={"color": color},
                       whiskerprops={"color": color}, capprops={"color": color})
            ax.scatter(x + rng.uniform(-0.18, 0.18, len(ratios)), ratios, s=6, color=color,
                       alpha=0.45, zorder=3)
        ax.axhline(1.0, color="0.6", lw=0.8, ls="--")
        ax.set_xticks(range(len(methods)), _labels(methods), rotation=35, ha="right",
                      fontsize=8)
        ax.set_title(family)
        ax.grid(axis="y", alpha=0.3)
    for row in axes:
        row[0].set_ylabel("cost ÷ A* optimum (successes)")
    fig.suptitle("Cost ratio per family and method")
    return fig


def success_figure(rows: Sequence[BenchRow]) -> Figure:
    """Per family a panel, in it a bar per method: success (light) and strict success
    (dark). Laid out as :func:`cost_ratio_figure` (at most four panels a row), so
    that many families and methods stay readable."""
    families, methods = _order(rows)
    labels = _labels(methods)
    cols = min(len(families), 4)
    nrows = math.ceil(len(families) / cols)
    panel = max(3.4, 0.32 * len(methods))  # inches a family, wider for many methods
    width = max(4.0, panel * cols)
    fig, axes = new_figure(nrows, cols, figsize=(width, 3.6 * nrows + 0.4), squeeze=False,
                           sharey=True, layout="constrained")  # as cost_ratio_figure's
    for ax in axes.flat[len(families):]:
        ax.set_visible(False)
    for ax, family in zip(axes.flat, families, strict=False):
        for x, method in enumerate(methods):
            group = [r for r in rows if r.family == family and r.method == method]
            if not group:
                continue
            color = _color(methods, method)
            success = 100 * np.mean([r.success for r in group])
            ax.bar(x, success, 0.8, color=color, alpha=0.4)
            ax.bar(x, 100 * np.mean([r.success_strict for r in group]), 0.8, color=color,
                   label=labels[x])
            if success == 0:  # no bar to see: say that the method ran and reached nothing
                ax.text(x, 1.0, "0 %", ha="center", va="bottom", fontsize=7, color="0.4")
        ax.set_xticks(range(len(methods)), labels, rotation=35, ha="right", fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_title(family)
        ax.grid(axis="y", alpha=0.3)
    for row in axes:
        row[0].set_ylabel("episodes reaching the goal (%)")
    # On one or two panels the title takes two lines, or it would be cut at the edges.
    fig.suptitle("Success per family and method" + ("\n" if width < 7 else " ")
                 + "(dark: with no collision)")
    return fig


def gallery_figure(worlds: Sequence[tuple[str, World]],
                   paths: Mapping[str, Mapping[str, np.ndarray]],
                   methods: Sequence[str], columns: int = 3) -> Figure:
    """One 3D panel per world with every method's path (m); ``paths[world][method]``.

    Paths often coincide (every full-map planner finds the optimum), so each
    method gets its own width and dash: the first drawn widest, later ones
    thinner on top of it.
    """
    from matplotlib.lines import Line2D

    count = max(len(worlds), 1)
    cols = min(columns if count <= 6 else 4, count)
    nrows = math.ceil(count / cols)
    fig, _ = new_figure(figsize=(5.0 * cols, 4.3 * nrows + 0.6))
    fig.clf()
    dashes = ["-", "--", "-.", ":"]

    def style(method: str) -> dict[str, object]:
        i = methods.index(method)
        return {"color": _color(methods, method), "ls": dashes[i % len(dashes)],
                "lw": max(4.0 - 0.8 * i, 1.2)}

    for index, (label, world) in enumerate(worlds):
        ax = fig.add_subplot(nrows, cols, index + 1, projection="3d")
        drawn = [np.asarray(p, dtype=float).reshape(-1, 3) for p in paths.get(label, {}).values()]
        shown = show_paths_through_rock(ax, world, drawn)
        title = label if shown is world else f"{label} ({ROCK_NOTE})"
        draw_world(ax, shown, block_alpha=0.15)
        for method in methods:
            path = paths.get(label, {}).get(method)
            if path is not None and len(path):
                ax.plot(*np.asarray(path).T, **style(method))
        ax.set_title(title, fontsize=9)
        ax.locator_params(axis="z", nbins=3)
        ax.view_init(elev=55, azim=-65)
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    handles = [Line2D([], [], **style(m)) for m in methods]  # type: ignore[arg-type]
    fig.suptitle("Travelled paths, seed 0 (green dot: start, star: goal)", y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.legend(handles, _labels(methods), loc="upper center",
               bbox_to_anchor=(0.5, 0.965), ncols=min(len(methods), 6), fontsize=9,
               frameon=False)
    return fig
