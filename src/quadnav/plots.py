"""Figures: 3D pictures of worlds, inflated voxels and paths, saved as PNG.

Matplotlib is imported lazily with the non-interactive Agg backend, so importing
quadnav never opens a window and works on machines without a display.
"""

from __future__ import annotations

import dataclasses
import os
import re
import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from quadnav.io import atomic_path
from quadnav.worlds import World

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D

    from quadnav.grid import VoxelGrid

__all__ = ["DENSE_SHARE", "NEAR_PATH_M", "ROCK_NOTE", "draw_world", "new_figure",
           "plain_log_labels", "plot_world", "preload_in_background", "save_figure",
           "show_paths_through_rock", "solid_share", "surface_near"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _preload() -> None:
    _pyplot()
    import mpl_toolkits.mplot3d  # noqa: F401  (the 3D axes)
    from matplotlib import font_manager
    from matplotlib.figure import Figure

    font_manager.findfont("DejaVu Sans")
    # Lay out and render one label off screen (the font's first glyphs, the Agg canvas).
    probe = Figure(figsize=(1, 1))
    probe.text(0, 0, "10⁻² 0.5")
    probe.canvas.draw()


_SUPERSCRIPTS = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _plain_math(label: str) -> str:
    """A log-axis tick label of matplotlib's mathtext (``$\\mathdefault{2\\times10^{-1}}$``)
    as plain Unicode text (``2×10⁻¹``)."""
    if not (label.startswith("$") and label.endswith("$")):
        return label
    body = label[1:-1]
    if body.startswith("\\mathdefault{") and body.endswith("}"):
        body = body[len("\\mathdefault{"):-1]
    body = body.replace("\\times", "×").replace("\\;", " ")
    return re.sub(r"\^\{([^}]*)\}", lambda m: m.group(1).translate(_SUPERSCRIPTS), body)


def plain_log_labels(axis: Any) -> None:
    """Label a log ``axis``'s ticks as matplotlib does (``10²``, ``2×10¹``), in plain
    text instead of mathtext: laying out mathtext labels costs ~25 ms each (about
    half of a loss figure's time), plain text next to nothing."""
    from matplotlib.ticker import LogFormatterSciNotation

    class PlainLogFormatter(LogFormatterSciNotation):
        def __call__(self, x: float, pos: int | None = None) -> str:
            return _plain_math(super().__call__(x, pos))

    axis.set_major_formatter(PlainLogFormatter(10.0))
    axis.set_minor_formatter(PlainLogFormatter(10.0, labelOnlyBase=False))


def preload_in_background() -> threading.Thread:
    """Import matplotlib and find its font in a daemon thread, so that a command which
    ends with figures pays for neither while a long computation that releases the
    GIL (the learner's fit) runs. The figures' own code imports as usual; Python's
    import lock makes it wait for this thread if it is not done yet."""
    thread = threading.Thread(target=_preload, name="quadnav-preload-plots", daemon=True)
    thread.start()
    return thread


def new_figure(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] = (8, 6), **kwargs: Any
) -> tuple[Figure, Any]:
    """A figure and axes from the Agg backend (``plt.subplots`` arguments)."""
    return _pyplot().subplots(nrows, ncols, figsize=figsize, **kwargs)


def _box_faces(extents: Sequence[float]) -> list[list[tuple[float, float, float]]]:
    x0, x1, y0, y1, z0, z1 = extents
    c = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = [(0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 3, 7, 4)]
    return [[c[i] for i in f] for f in faces]


MAX_DRAWN_POINTS = 500_000
"""Inflated voxels drawn at most (evenly thinned beyond): about 2 s of matplotlib."""


def _centres_in_blocks(world: World, grid: VoxelGrid) -> np.ndarray:
    """``grid.shape`` bools: voxels whose centre lies in a block (faces included).

    One window per block, a voxel of slack each side, then the exact comparison
    on the window's centres: O(blocks + voxels), not O(blocks x voxels).
    """
    inside = np.zeros(grid.shape, dtype=bool)
    shape = np.asarray(grid.shape)
    for block in world.blocks:
        first = np.maximum(np.floor((block.lower - grid.origin) / grid.resolution).astype(int)
                           - 1, 0)
        last = np.minimum(np.ceil((block.upper - grid.origin) / grid.resolution).astype(int)
                          + 1, shape)
        if np.any(last <= first):
            continue
        axes = [grid.origin[k] + (np.arange(first[k], last[k]) + 0.5) * grid.resolution
                for k in range(3)]
        hit = [(a >= block.lower[k]) & (a <= block.upper[k]) for k, a in enumerate(axes)]
        inside[first[0]:last[0], first[1]:last[1], first[2]:last[2]] |= (
            hit[0][:, None, None] & hit[1][None, :, None] & hit[2][None, None, :])
    return inside


def draw_world(
    ax: Axes3D,
    world: World,
    *,
    grid: VoxelGrid | None = None,
    show_inflated: bool = False,
    block_alpha: float = 0.35,
) -> None:
    """Draw a world's blocks, start and goal on a 3D axes, with equal axis scales.

    With ``show_inflated`` (and a ``grid``), the occupied voxels that are not inside
    a block — the safety margin — are drawn as small grey points.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if world.blocks:
        # One collection for all blocks: a collection per block costs matplotlib
        # ~5 ms each (150 s for 20,000 blocks; one collection: ~5 s).
        faces = [face for block in world.blocks for face in _box_faces(block.extents)]
        colors = [(*block.color, block_alpha) for block in world.blocks for _ in range(6)]
        ax.add_collection3d(Poly3DCollection(
            faces, facecolors=colors, edgecolors=[(0.2, 0.2, 0.2, 0.6)], linewidths=0.5))
    if show_inflated and grid is not None:
        margin = grid.index_to_point(np.argwhere(grid.occupied & ~_centres_in_blocks(world, grid)))
        # Voxels whose centre overhangs the bounds are occupied too (docs/design.md, Grid),
        # but they are no margin of a block: not drawn.
        margin = margin[np.all(margin <= world.upper + 1e-9, axis=1)]
        if len(margin) > MAX_DRAWN_POINTS:  # an even thinning keeps the picture and the time
            margin = margin[:: -(-len(margin) // MAX_DRAWN_POINTS)]
        ax.scatter(*margin.T, s=4, c="0.55", alpha=0.35, depthshade=False,
                   label=f"inflated voxels (margin {grid.margin} m)")
    if world.start is not None:  # RotorPy's worlds have no start or goal
        ax.scatter(*world.start, s=70, c="tab:green", marker="o", label="start",
                   depthshade=False, edgecolors="k")
    if world.goal is not None:
        ax.scatter(*world.goal, s=110, c="gold", marker="*", label="goal",
                   depthshade=False, edgecolors="k")
    lo, hi = world.lower, world.upper
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    _space_ticks(ax, lo, hi)


_THIN_AXIS = 0.15
"""Below this share of the world's longest side an axis keeps one tick (its top)."""


def _space_ticks(ax: Axes3D, lo: np.ndarray, hi: np.ndarray) -> None:
    """Ticks per axis in proportion to its length in the true-proportion box, so that a
    short axis (a world 12 m long and 3 m high, or a flat one) keeps readable labels; an
    axis under :data:`_THIN_AXIS` of the longest keeps its top tick, its bottom in the label."""
    from matplotlib.ticker import MaxNLocator

    extents = hi - lo
    longest = float(extents.max())
    for k, (axis, name) in enumerate(((ax.xaxis, "x"), (ax.yaxis, "y"), (ax.zaxis, "z"))):
        share = float(extents[k]) / longest if longest > 0 else 1.0
        label = f"{name} (m)"
        if share < _THIN_AXIS:
            axis.set_ticks([float(hi[k])])
            label = f"{name} (m, from {float(lo[k]):g})"
        else:
            axis.set_major_locator(MaxNLocator(nbins=max(3, round(7 * share)),
                                               steps=[1, 2, 2.5, 5, 10]))
        axis.set_label_text(label)


DENSE_SHARE = 0.5
"""Share of the bounds' volume in blocks above which a figure with paths draws, instead
of the blocks, the obstacle surface near the paths (a world of solid rock hides them)."""
NEAR_PATH_M = 1.0
"""How near a path the obstacle surface of a dense world is drawn (m)."""
ROCK_NOTE = f"rock surface within {NEAR_PATH_M:g} m of a path, as points"
"""What a figure of a dense world says it shows (:func:`show_paths_through_rock`)."""


def solid_share(world: World) -> float:
    """The blocks' summed volume over the bounds' (overlaps counted twice)."""
    volume = sum(float(np.prod(b.upper - b.lower)) for b in world.blocks)
    return volume / float(np.prod(world.upper - world.lower))


def surface_near(world: World, paths: Sequence[np.ndarray], distance: float) -> np.ndarray:
    """``(n, 3)`` centres (m) of the obstacles' surface voxels (occupied, with a free face
    neighbour) within ``distance`` m (Chebyshev) of a point of ``paths``; voxels of
    0.25 m, coarser for a world longer than 50 m (200 voxels a side at most)."""
    from scipy.ndimage import binary_dilation

    from quadnav.grid import VoxelGrid

    resolution = max(0.25, float(np.max(world.upper - world.lower)) / 200)
    grid = VoxelGrid.from_world(world, resolution, 0.0)
    on_path = np.zeros(grid.shape, dtype=bool)
    for path in paths:
        index = np.clip(grid.point_to_index(path), 0, np.asarray(grid.shape) - 1)
        on_path[tuple(index.T)] = True
    near = binary_dilation(on_path, np.ones((3, 3, 3), dtype=bool),
                           iterations=max(1, round(distance / resolution)))
    surface = grid.occupied & near & binary_dilation(~grid.occupied)
    return grid.index_to_point(np.argwhere(surface)).reshape(-1, 3)


def show_paths_through_rock(ax: Axes3D, world: World, paths: Sequence[np.ndarray]) -> World:
    """For a world more than :data:`DENSE_SHARE` solid, with a path to show: draw on
    ``ax`` the obstacle surface within :data:`NEAR_PATH_M` of ``paths`` as points, and
    return the world without its blocks, to draw in their place (its bounds, start and
    goal); else return ``world`` itself."""
    if not (world.blocks and any(len(p) for p in paths) and solid_share(world) > DENSE_SHARE):
        return world
    surface = surface_near(world, paths, NEAR_PATH_M)  # points: the paths show through
    ax.scatter(*surface.T, s=3, color=world.blocks[0].color, alpha=0.2, depthshade=False,
               linewidths=0)
    return dataclasses.replace(world, blocks=())


def plot_world(
    world: World,
    *,
    grid: VoxelGrid | None = None,
    paths: dict[str, np.ndarray] | None = None,
    show_inflated: bool = False,
    title: str | None = None,
) -> Figure:
    """A 3D figure of a world with optional inflated voxels and labelled metric paths.

    ``paths`` maps a legend label to an ``(n, 3)`` array of metric points (m).
    """
    fig = _pyplot().figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    drawn = [np.asarray(p, dtype=float).reshape(-1, 3) for p in (paths or {}).values()]
    shown = show_paths_through_rock(ax, world, drawn)
    draw_world(ax, shown, grid=grid, show_inflated=show_inflated)
    colors = ["tab:blue", "tab:orange", "tab:purple", "tab:cyan", "tab:brown"]
    for i, (label, path) in enumerate((paths or {}).items()):
        p = np.asarray(path, dtype=float)
        ax.plot(*p.T, "-o", color=colors[i % len(colors)], lw=2, ms=3, label=label)
    if ax.get_legend_handles_labels()[0]:  # a world without start, goal or paths has none
        ax.legend(loc="upper left", fontsize=8)
    title = title if title is not None else f"world {world.name!r}"
    ax.set_title(title if shown is world else f"{title}\n({ROCK_NOTE})")
    ax.view_init(elev=35, azim=-60)
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> None:
    """Save a figure atomically (format from the suffix) and close it."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        _pyplot().close(fig)
