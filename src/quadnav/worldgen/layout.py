"""What the procedural families share: a layout, its orientation, checked endpoints.

A family draws a :class:`Layout` in its own frame, ``[0, L] × [0, W] × [0, H]``
with ``L ≥ W`` (the start at the low-x end, the goal at the high-x end, as a
family likes them), and :func:`layout_family` turns that function into a
:class:`~quadnav.worldgen.families.FamilyGenerator`: it rotates the layout
onto the world's longer side, mirrors it at random in x and y, rounds it to
the millimetre, samples a start and a goal in the layout's regions with
clearance, and accepts the world only when A* joins them on the paper's grid
(0.25 m voxels, 0.2 m margin). All randomness comes from one
:class:`numpy.random.Generator`; ``max_tries`` bounds the draws.

>>> import numpy as np
>>> from quadnav.worldgen.sizes import SIZES
>>> def one_wall(dims, rng):
...     L, W, H = dims
...     door = float(rng.uniform(0.5, W - 1.5))
...     return Layout(
...         blocks=wall_x(L / 2, 0.2, (0.0, W), (0.0, H), holes=[(door, door + 1.0, 0.0, H)]),
...         start_region=(0.0, 1.0, 0.0, W, 0.0, H), goal_region=(L - 1.0, L, 0.0, W, 0.0, H))
>>> generate = layout_family(one_wall, "one_wall")
>>> world = generate(SIZES["paper"], np.random.default_rng(0))
>>> len(world.blocks), world.family, world.start is not None
(2, 'one_wall', True)
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from quadnav.errors import InfeasibleWorldError, NoPathError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen.sizes import WorldSize
from quadnav.worlds import Block, Extents, Point, World

__all__ = [
    "CLEARANCE_M",
    "Layout",
    "LayoutDraw",
    "box",
    "layout_family",
    "slab_z",
    "wall_x",
]

ROBOT_RADIUS_M = 0.25
"""The paper's robot radius."""
CLEARANCE_M = ROBOT_RADIUS_M + PAPER_MARGIN_M
"""Start and goal keep this from every block and from the bounds (the paper's r + m)."""
ENDPOINT_SAMPLES = 96
"""Candidate points drawn in each endpoint region per try."""

# Colours by role, so that a figure of any family reads the same way.
WALL = (0.55, 0.57, 0.62)
SLAB = (0.45, 0.55, 0.75)
TRAP = (0.85, 0.35, 0.25)
POLE = (0.35, 0.55, 0.25)
CRATE = (0.80, 0.60, 0.30)


@dataclass(frozen=True)
class Layout:
    """One draw of a family in its frame: blocks, and where the start and goal may go.

    Regions are boxes ``(xmin, xmax, ymin, ymax, zmin, zmax)`` in m; the
    endpoints are sampled inside them at :data:`CLEARANCE_M` from every block
    and from the bounds.
    """

    blocks: tuple[Block, ...]
    start_region: Extents
    goal_region: Extents


LayoutDraw = Callable[[tuple[float, float, float], np.random.Generator], Layout]
"""A family's drawing function: ``(L, W, H)`` in m with ``L ≥ W``, and a generator."""


def box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float,
        color: tuple[float, float, float] = WALL) -> Block:
    """A block from its extents, m."""
    return Block((float(x0), float(x1), float(y0), float(y1), float(z0), float(z1)), color)


def _slab_with_holes(
    extent_a: tuple[float, float], extent_b: tuple[float, float],
    holes: Sequence[tuple[float, float, float, float]],
) -> list[tuple[float, float, float, float]]:
    """Rectangles covering ``extent_a × extent_b`` minus the ``holes`` (a0, a1, b0, b1)."""
    a_cuts = sorted({extent_a[0], extent_a[1], *(
        min(max(v, extent_a[0]), extent_a[1]) for h in holes for v in h[:2])})
    b_cuts = sorted({extent_b[0], extent_b[1], *(
        min(max(v, extent_b[0]), extent_b[1]) for h in holes for v in h[2:])})
    pieces = []
    for a0, a1 in itertools.pairwise(a_cuts):
        run: tuple[float, float] | None = None  # cells merged along b
        for b0, b1 in itertools.pairwise(b_cuts):
            am, bm = (a0 + a1) / 2, (b0 + b1) / 2
            open_cell = any(h[0] < am < h[1] and h[2] < bm < h[3] for h in holes)
            if open_cell:
                if run is not None:
                    pieces.append((a0, a1, *run))
                run = None
            else:
                run = (b0, b1) if run is None else (run[0], b1)
        if run is not None:
            pieces.append((a0, a1, *run))
    return pieces


Span = tuple[float, float]
Hole = tuple[float, float, float, float]


def wall_x(x: float, thickness: float, y: Span, z: Span, holes: Sequence[Hole] = (),
           color: tuple[float, float, float] = WALL) -> list[Block]:
    """A wall across x centred at ``x`` (``thickness`` m) over ``y`` × ``z``, with
    rectangular ``holes`` ``(y0, y1, z0, z1)``, as the fewest boxes of a grid cut."""
    return [box(x - thickness / 2, x + thickness / 2, a0, a1, b0, b1, color)
            for a0, a1, b0, b1 in _slab_with_holes(y, z, holes)]


def slab_z(z: float, thickness: float, x: Span, y: Span, holes: Sequence[Hole] = (),
           color: tuple[float, float, float] = SLAB) -> list[Block]:
    """A horizontal slab centred at height ``z`` over ``x`` × ``y``, with ``holes``
    ``(x0, x1, y0, y1)``."""
    return [box(a0, a1, b0, b1, z - thickness / 2, z + thickness / 2, color)
            for a0, a1, b0, b1 in _slab_with_holes(x, y, holes)]


# ------------------------------------------------------------------ orientation
def _frame(size: WorldSize) -> tuple[tuple[float, float, float], bool]:
    """The family frame's ``(L, W, H)`` and whether x and y swap to reach the world."""
    sx, sy, sz = size.size_m
    return ((sx, sy, sz), False) if sx >= sy else ((sy, sx, sz), True)


def _to_world(extents: Extents, size: WorldSize, dims: tuple[float, float, float],
              swap: bool, flip: tuple[bool, bool]) -> Extents:
    x0, x1, y0, y1, z0, z1 = extents
    length, width, _ = dims
    if flip[0]:
        x0, x1 = length - x1, length - x0
    if flip[1]:
        y0, y1 = width - y1, width - y0
    if swap:
        x0, x1, y0, y1 = y0, y1, x0, x1
    lo = size.lower
    shifted = (x0 + lo[0], x1 + lo[0], y0 + lo[1], y1 + lo[1], z0 + lo[2], z1 + lo[2])
    bounds = size.bounds
    clipped = [min(max(v, bounds[2 * (k // 2)]), bounds[2 * (k // 2) + 1])
               for k, v in enumerate(shifted)]
    r = [round(v, 3) for v in clipped]
    return (r[0], r[1], r[2], r[3], r[4], r[5])


def _world_blocks(layout: Layout, size: WorldSize, dims: tuple[float, float, float],
                  swap: bool, flip: tuple[bool, bool]) -> tuple[Block, ...]:
    blocks = []
    for block in layout.blocks:
        e = _to_world(block.extents, size, dims, swap, flip)
        if e[0] < e[1] and e[2] < e[3] and e[4] < e[5]:  # rounding can close a sliver
            blocks.append(Block(e, block.color))
    return tuple(blocks)


# -------------------------------------------------------------------- endpoints
def _candidates(world: World, grid: VoxelGrid, region: Extents,
                rng: np.random.Generator) -> np.ndarray:
    """Points of ``region`` with clearance from blocks and bounds, in free voxels."""
    lo = np.maximum(np.array(region[0::2]), world.lower + CLEARANCE_M)
    hi = np.minimum(np.array(region[1::2]), world.upper - CLEARANCE_M)
    if np.any(lo > hi):
        return np.empty((0, 3))
    points = np.round(rng.uniform(lo, hi, size=(ENDPOINT_SAMPLES, 3)), 3)
    if world.blocks:
        blo = np.array([b.extents[0::2] for b in world.blocks])
        bhi = np.array([b.extents[1::2] for b in world.blocks])
        gap = np.maximum(0.0, np.maximum(blo[None] - points[:, None], points[:, None] - bhi[None]))
        near = np.sqrt((gap**2).sum(axis=2)).min(axis=1)
        points = points[near >= CLEARANCE_M]
    index = grid.point_to_index(points)
    inside = np.all((index >= 0) & (index < np.array(grid.shape)), axis=1)
    points, index = points[inside], index[inside]
    return points[~grid.occupied[tuple(index.T)]]


def _endpoints(world: World, start_region: Extents, goal_region: Extents,
               rng: np.random.Generator) -> tuple[Point, Point] | None:
    """A start and a goal in their regions joined by an A* path, or ``None``."""
    grid = VoxelGrid.from_world(world, PAPER_RESOLUTION_M, PAPER_MARGIN_M)
    starts = _candidates(world, grid, start_region, rng)
    goals = _candidates(world, grid, goal_region, rng)
    if not len(starts) or not len(goals):
        return None
    # Free voxels joined by 26-connected moves share a label: a cheap filter before A*.
    labels, _ = ndimage.label(~grid.occupied, structure=np.ones((3, 3, 3), dtype=bool))
    goal_labels = labels[tuple(grid.point_to_index(goals).T)]
    for start in starts:
        label = labels[tuple(grid.point_to_index(start))]
        matching = goals[goal_labels == label]
        if not len(matching):
            continue
        goal = matching[0]
        try:
            astar(grid, grid.point_to_index(start), grid.point_to_index(goal))
        except NoPathError:  # pragma: no cover - the labels say a path exists
            continue
        return _point(start), _point(goal)
    return None


def _point(p: np.ndarray) -> Point:
    return (float(p[0]), float(p[1]), float(p[2]))


# ---------------------------------------------------------------------- family
def layout_family(
    draw: LayoutDraw,
    name: str,
    *,
    min_size_m: tuple[float, float, float] = (3.0, 2.0, 1.5),
) -> Callable[..., World]:
    """A family generator from a drawing function (see the module docstring).

    ``min_size_m`` is the smallest ``(L, W, H)`` of the family frame the
    family can fill; a smaller size raises
    :class:`~quadnav.errors.InfeasibleWorldError` at once, as does a family
    whose ``max_tries`` draws all fail.
    """

    def generate(size: WorldSize, rng: np.random.Generator, *, max_tries: int = 1000) -> World:
        dims, swap = _frame(size)
        if any(d < m for d, m in zip(dims, min_size_m, strict=True)):
            raise InfeasibleWorldError(
                f"world family {name!r} needs at least {_fmt(min_size_m)} m (long side × "
                f"short side × height), got {_fmt(dims)} m")
        for _ in range(max_tries):
            layout = draw(dims, rng)
            flip = (bool(rng.integers(2)), bool(rng.integers(2)))
            world = World(size.bounds, _world_blocks(layout, size, dims, swap, flip),
                          name=name, family=name)
            endpoints = _endpoints(
                world,
                _to_world(layout.start_region, size, dims, swap, flip),
                _to_world(layout.goal_region, size, dims, swap, flip),
                rng,
            )
            if endpoints is not None:
                return world.with_endpoints(*endpoints)
        raise InfeasibleWorldError(
            f"world family {name!r}: no draw of {_fmt(dims)} m joined a start and a goal "
            f"within {max_tries} tries")

    generate.__name__ = generate.__qualname__ = f"{name}_family"
    generate.__doc__ = draw.__doc__
    return generate


def _fmt(dims: Sequence[float]) -> str:
    return "×".join(f"{d:g}" for d in dims)
