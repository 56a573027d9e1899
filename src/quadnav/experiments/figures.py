"""The paper's three kinds of figure, for one run or for several seeds side by side.

1. Training loss over cumulative fit epochs (log scale).
2. Success rate per block of 5 episodes.
3. The best path in 3D over the world.

Each takes a mapping ``label → list of runs`` (one entry per seed): with one
seed the curve is drawn as it is; with several, the thin lines are the seeds,
the bold line their mean (for the loss a geometric mean, lightly smoothed) and the
band their spread (min–max of the loss, ±1 standard deviation of the success rate).

>>> import numpy as np
>>> fig = loss_figure({"standard": [np.array([1.0, 0.1, 0.01])]})
>>> fig.axes[0].get_yscale()
'log'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from quadnav.experiments.metrics import success_per_block
from quadnav.plots import draw_world, new_figure, plain_log_labels
from quadnav.worlds import World

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from quadnav.grid import VoxelGrid

__all__ = [
    "APPROACH_COLORS",
    "draw_loss",
    "draw_paths",
    "draw_success",
    "loss_figure",
    "overview_figure",
    "path_figure",
    "success_figure",
]

APPROACH_COLORS: dict[str, str] = {
    "standard": "tab:blue",
    "persistent": "tab:orange",
    "A* optimal": "tab:green",
}
"""Line colour of each approach, shared by every figure."""

_FALLBACK_COLORS = ("tab:purple", "tab:red", "tab:brown", "tab:cyan")
_LOSS_FLOOR = 1e-12  # a loss of exactly 0 cannot be drawn on a log axis


def _color(label: str, position: int) -> str:
    return APPROACH_COLORS.get(label, _FALLBACK_COLORS[position % len(_FALLBACK_COLORS)])


def _seeds_note(runs: Mapping[str, Sequence[Any]]) -> str:
    counts = {len(v) for v in runs.values()}
    if counts == {1} or not counts:
        return ""
    return f" ({'/'.join(str(c) for c in sorted(counts))} seeds: mean and spread)"


def _moving_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving mean over ``window`` samples (shorter at the two ends)."""
    if window <= 1:
        return values
    sums = np.concatenate(([0.0], np.cumsum(values)))
    index = np.arange(len(values))
    lo = np.maximum(index - window // 2, 0)
    hi = np.minimum(index + window - window // 2, len(values))
    return (sums[hi] - sums[lo]) / (hi - lo)


def draw_loss(ax: Any, curves: Mapping[str, Sequence[np.ndarray]]) -> None:
    """Loss per cumulative epoch on ``ax``: per seed, and their geometric mean and range."""
    for position, (label, runs) in enumerate(curves.items()):
        color = _color(label, position)
        losses = [np.maximum(np.asarray(c, dtype=float), _LOSS_FLOOR) for c in runs]
        losses = [c for c in losses if len(c)]
        if not losses:
            continue
        if len(losses) == 1:
            ax.plot(np.arange(1, len(losses[0]) + 1), losses[0], color=color, lw=1.2,
                    label=label)
            continue
        for curve in losses:
            ax.plot(np.arange(1, len(curve) + 1), curve, color=color, lw=0.5, alpha=0.25)
        common = min(len(c) for c in losses)
        logs = np.log(np.stack([c[:common] for c in losses]))
        # Seeds' episodes start at different epochs, so the raw mean jumps; smooth it
        # (in log space) over ~0.5 % of the epochs. The thin lines are the raw seeds.
        window = max(1, common // 200)
        epochs = np.arange(1, common + 1)
        low, high = _moving_mean(logs.min(axis=0), window), _moving_mean(logs.max(axis=0), window)
        ax.fill_between(epochs, np.exp(low), np.exp(high), color=color, alpha=0.2, lw=0)
        smoothing = f", smoothed over {window} epochs" if window > 1 else ""
        ax.plot(epochs, np.exp(_moving_mean(logs.mean(axis=0), window)), color=color, lw=1.8,
                label=f"{label} (geometric mean of {len(losses)} seeds{smoothing})")
    ax.set_yscale("log")
    plain_log_labels(ax.yaxis)
    ax.set_xlabel("cumulative training epoch")
    ax.set_ylabel("training loss (MSE of Q targets)")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8)


def draw_success(ax: Any, flags: Mapping[str, Sequence[Sequence[bool]]], block: int = 5) -> None:
    """Success rate (%) per block of ``block`` episodes on ``ax``; mean ± std over seeds."""
    for position, (label, runs) in enumerate(flags.items()):
        color = _color(label, position)
        rates = [100.0 * success_per_block(r, block) for r in runs if len(r)]
        if not rates:
            continue
        common = min(len(r) for r in rates)
        stack = np.stack([r[:common] for r in rates])
        ends = np.minimum(np.arange(1, common + 1) * block, min(len(r) for r in runs))
        mean = stack.mean(axis=0)
        if len(rates) > 1:
            spread = stack.std(axis=0)
            ax.fill_between(ends, np.clip(mean - spread, 0, 100), np.clip(mean + spread, 0, 100),
                            color=color, alpha=0.2, lw=0)
            label = f"{label} (mean ± std, {len(rates)} seeds)"
        ax.plot(ends, mean, "-o", color=color, lw=1.8, ms=4, label=label)
    ax.axhline(80, color="0.4", ls="--", lw=1, label="80 % (paper)")
    ax.set_ylim(-3, 103)
    ax.set_xlabel(f"episode (end of each block of {block})")
    ax.set_ylabel(f"success rate per {block} episodes (%)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def draw_paths(ax: Any, world: World, paths: Mapping[str, np.ndarray],
               grid: VoxelGrid | None = None) -> None:
    """World and labelled metric paths (``(n, 3)``, m) on a 3D ``ax``."""
    draw_world(ax, world, grid=grid)
    markers = {"standard": "o", "persistent": "s"}
    for position, (label, path) in enumerate(paths.items()):
        points = np.asarray(path, dtype=float).reshape(-1, 3)
        name = label.split(" (")[0]
        if label.startswith("A*"):  # wide and pale, so that equal paths drawn over it show
            ax.plot(*points.T, "--", color=_color(name, position), lw=4, alpha=0.5,
                    label=label)
        else:
            ax.plot(*points.T, "-", marker=markers.get(name, "o"), color=_color(name, position),
                    lw=1.6, ms=3.5, label=label)
    ax.legend(loc="upper left", fontsize=7)
    ax.view_init(elev=35, azim=-60)


def loss_figure(curves: Mapping[str, Sequence[np.ndarray]], title: str | None = None) -> Figure:
    """Figure 1: training loss over cumulative epochs, log scale."""
    fig, ax = new_figure(figsize=(7, 4.5))
    draw_loss(ax, curves)
    ax.set_title(title or "Training loss over cumulative epochs" + _seeds_note(curves))
    fig.tight_layout()
    return fig


def success_figure(flags: Mapping[str, Sequence[Sequence[bool]]], block: int = 5,
                   title: str | None = None) -> Figure:
    """Figure 2: success rate per block of ``block`` episodes."""
    fig, ax = new_figure(figsize=(7, 4.5))
    draw_success(ax, flags, block)
    ax.set_title(title or f"Goal reached, per block of {block} episodes" + _seeds_note(flags))
    fig.tight_layout()
    return fig


def path_figure(world: World, paths: Mapping[str, np.ndarray], title: str,
                grid: VoxelGrid | None = None) -> Figure:
    """Figure 3: labelled metric paths in 3D over the world."""
    fig = new_figure(figsize=(8, 6))[0]
    fig.clf()
    ax = fig.add_subplot(projection="3d")
    draw_paths(ax, world, paths, grid)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def overview_figure(
    world: World,
    curves: Mapping[str, Sequence[np.ndarray]],
    flags: Mapping[str, Sequence[Sequence[bool]]],
    paths: Mapping[str, np.ndarray],
    title: str,
    block: int = 5,
) -> Figure:
    """The three figures side by side in one wide figure."""
    fig = new_figure(figsize=(19, 5.6))[0]
    fig.clf()
    grid = fig.add_gridspec(1, 3, width_ratios=(1.0, 1.0, 1.2))
    loss_ax = fig.add_subplot(grid[0, 0])
    draw_loss(loss_ax, curves)
    loss_ax.set_title("Training loss")
    success_ax = fig.add_subplot(grid[0, 1])
    draw_success(success_ax, flags, block)
    success_ax.set_title(f"Success rate per {block} episodes")
    paths_ax = fig.add_subplot(grid[0, 2], projection="3d")
    draw_paths(paths_ax, world, paths)
    paths_ax.set_box_aspect(tuple(world.upper - world.lower), zoom=1.3)  # fill the panel
    paths_ax.set_title("Best paths")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
