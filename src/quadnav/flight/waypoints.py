"""From a planned path to sparse waypoints: line of sight in the inflated grid.

A straight segment is *free* when every point of it lies in a closed free voxel,
so that it keeps the grid's guarantee (more than the margin from every block).
:func:`segment_is_free` decides this exactly: it cuts the segment at every voxel
plane it crosses (the crossings an Amanatides–Woo traversal visits) and checks
the voxel holding each piece; a piece lying in a voxel plane may use the free
voxel on either side. :func:`prune_waypoints` then drops every waypoint whose
neighbours see each other (string pulling), keeping start and goal.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.planners import astar
>>> from quadnav.worlds import paper_world
>>> world = paper_world()
>>> grid = VoxelGrid.from_world(world)
>>> plan = astar(grid, (2, 2, 2), (16, 8, 6), start_point=world.start, goal_point=world.goal)
>>> keep = prune_waypoints(grid, plan.metric_path)
>>> len(plan.metric_path), len(keep)
(17, 6)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from quadnav.errors import QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.worlds import World

__all__ = [
    "InvalidPathError",
    "prune_waypoints",
    "segment_is_free",
    "segment_voxels",
    "validate_path",
]

_PLANE_TOL = 1e-9
"""Relative distance (in voxels) under which a coordinate counts as on a voxel plane."""


class InvalidPathError(QuadnavError, ValueError):
    """A path to fly is empty, malformed, leaves the grid, crosses an obstacle or
    does not join the world's start to its goal."""


def _crossed_cells(grid: VoxelGrid, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Voxel of every piece of segment ``a``–``b`` between consecutive plane crossings."""
    d = b - a
    cuts = [np.array([0.0, 1.0])]
    for k in range(3):
        if d[k] == 0.0:
            continue
        lo, hi = sorted((a[k], b[k]))
        first = math.ceil((lo - grid.origin[k]) / grid.resolution)
        last = math.floor((hi - grid.origin[k]) / grid.resolution)
        planes = grid.origin[k] + grid.resolution * np.arange(first, last + 1)
        t = (planes - a[k]) / d[k]
        cuts.append(t[(t > 0.0) & (t < 1.0)])
    t = np.unique(np.concatenate(cuts))
    mids = a + d * ((t[:-1] + t[1:]) / 2.0)[:, None]
    return grid.point_to_index(mids)


def _plane_axes(grid: VoxelGrid, a: np.ndarray, b: np.ndarray) -> list[int]:
    """Axes along which the whole segment lies in one voxel plane."""
    axes = []
    for k in range(3):
        if a[k] == b[k]:
            u = (a[k] - grid.origin[k]) / grid.resolution
            if abs(u - round(u)) < _PLANE_TOL:
                axes.append(k)
    return axes


def segment_voxels(
    grid: VoxelGrid, a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray
) -> np.ndarray:
    """The voxels that segment ``a``–``b`` (m) passes through, in order, as ``(k, 3)`` indices.

    A piece lying exactly in a voxel plane is reported in the voxel above the
    plane (the floor rule of :meth:`VoxelGrid.point_to_index`). Indices may lie
    outside the grid.

    >>> from quadnav.worlds import paper_world
    >>> grid = VoxelGrid.from_world(paper_world())
    >>> segment_voxels(grid, (-1.9, -1.9, 0.1), (-1.4, -1.9, 0.1)).tolist()
    [[0, 0, 0], [1, 0, 0], [2, 0, 0]]
    """
    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    cells = _crossed_cells(grid, pa, pb)
    keep = np.ones(len(cells), dtype=bool)
    keep[1:] = np.any(cells[1:] != cells[:-1], axis=1)
    return cells[keep]


def segment_is_free(
    grid: VoxelGrid, a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray
) -> bool:
    """Whether every point of segment ``a``–``b`` (m) lies in a closed free voxel of ``grid``.

    Exact up to floating-point rounding: no sampling, so a segment that clips
    the corner of an occupied voxel is caught however thin the clipped piece.

    >>> from quadnav.worlds import paper_world
    >>> grid = VoxelGrid.from_world(paper_world())
    >>> segment_is_free(grid, (-1.5, -1.5, 0.5), (2.0, 0.0, 1.5))  # straight through a pillar
    False
    >>> segment_is_free(grid, (-1.5, -1.5, 0.5), (0.625, -1.375, 0.625))
    True
    """
    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    cells = _crossed_cells(grid, pa, pb)
    # Along a plane the segment belongs to the voxels on both sides; one free is enough.
    shifts = np.zeros((1, 3), dtype=np.int64)
    axes = _plane_axes(grid, pa, pb)
    if axes:
        combos = list(itertools.product((0, -1), repeat=len(axes)))
        shifts = np.zeros((len(combos), 3), dtype=np.int64)
        shifts[:, axes] = combos
    candidates = cells[:, None, :] + shifts[None, :, :]
    inside = np.all((candidates >= 0) & (candidates < np.array(grid.shape)), axis=-1)
    clipped = np.clip(candidates, 0, np.array(grid.shape) - 1)
    occupied = grid.occupied[clipped[..., 0], clipped[..., 1], clipped[..., 2]]
    free = inside & ~occupied
    return bool(np.all(np.any(free, axis=1)))


def prune_waypoints(grid: VoxelGrid, path: np.ndarray) -> np.ndarray:
    """Indices of the waypoints of ``path`` (``(n, 3)``, m) worth keeping.

    Walks the path once from the start: a waypoint is dropped when the last
    kept waypoint sees the next one (:func:`segment_is_free`). Start and goal
    are always kept, so if every segment of ``path`` is free, every segment
    between kept waypoints is free too.

    >>> from quadnav.worlds import paper_world
    >>> grid = VoxelGrid.from_world(paper_world())
    >>> line = np.array([[-1.9, -1.9, 0.1], [-1.6, -1.9, 0.1], [-1.3, -1.9, 0.1]])
    >>> prune_waypoints(grid, line).tolist()
    [0, 2]
    """
    points = np.asarray(path, dtype=float)
    n = len(points)
    if n <= 2:
        return np.arange(n, dtype=np.int64)
    keep = [0]
    anchor = 0
    for j in range(1, n - 1):
        if not segment_is_free(grid, points[anchor], points[j + 1]):
            keep.append(j)
            anchor = j
    keep.append(n - 1)
    return np.array(keep, dtype=np.int64)


def validate_path(grid: VoxelGrid, world: World, path: Any) -> np.ndarray:
    """Check a path to fly and return it as an ``(n, 3)`` float array (m).

    The path must hold finite 3D points inside the world and the grid, its
    first point in the voxel of ``world.start`` and its last in that of
    ``world.goal``, and every segment free in the inflated grid. Repeated
    points are merged; when the ends are voxel centres rather than the exact
    start and goal, the exact points are added (a segment inside one free
    voxel is free), and when the exact start or goal does not see its
    neighbour, the path goes through the centre of its voxel.

    Raises
    ------
    InvalidPathError
        With a one-line message naming the first bad point or segment.
    """
    try:
        points = np.asarray(path, dtype=float)
    except (TypeError, ValueError):
        raise InvalidPathError("a path must be a list of [x, y, z] points in m") from None
    if points.size == 0:
        raise InvalidPathError("the path is empty; expected at least the start and the goal")
    if points.ndim != 2 or points.shape[1] != 3:
        raise InvalidPathError(
            f"a path must be a list of [x, y, z] points in m, got an array of shape "
            f"{list(points.shape)}"
        )
    if not np.all(np.isfinite(points)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(points), axis=1))[0])
        raise InvalidPathError(f"path point {bad} {points[bad].tolist()} is not finite")
    for i, p in enumerate(points):
        if not world.contains(p) or not grid.in_bounds(grid.point_to_index(p)):
            raise InvalidPathError(
                f"path point {i} {_fmt(p)} m leaves the world bounds {list(world.bounds)}"
            )
    start, goal = world.endpoints()
    for label, point, end in (("starts", start, 0), ("ends", goal, -1)):
        here = grid.point_to_index(points[end])
        if np.any(here != grid.point_to_index(point)):
            raise InvalidPathError(
                f"the path {label} at {_fmt(points[end])} m but the world's "
                f"{'start' if end == 0 else 'goal'} is {list(point)} m "
                f"(was it planned for another world?)"
            )
    points = np.vstack([start, points, goal])
    distinct = np.ones(len(points), dtype=bool)
    distinct[1:] = np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9
    points = points[distinct]
    points = _via_end_centres(grid, points)
    for i in range(len(points) - 1):
        if not segment_is_free(grid, points[i], points[i + 1]):
            raise InvalidPathError(
                f"path segment {_fmt(points[i])} -> {_fmt(points[i + 1])} m crosses an "
                f"obstacle inflated by {grid.margin} m"
            )
    return points


def _via_end_centres(grid: VoxelGrid, points: np.ndarray) -> np.ndarray:
    """Route the first and last segments through their end voxel's centre when the
    exact start (goal) does not see its neighbour: a planner's metric path swaps the
    end voxel centres for the exact points, and from an off-centre point a diagonal
    step can clip a third voxel. The centre is in the same free voxel, and a move
    between neighbouring voxel centres is always free when both voxels are."""
    if len(points) < 2:
        return points
    out = list(points)
    if not segment_is_free(grid, out[0], out[1]):
        out.insert(1, grid.index_to_point(grid.point_to_index(out[0])))
    if not segment_is_free(grid, out[-2], out[-1]):
        out.insert(len(out) - 1, grid.index_to_point(grid.point_to_index(out[-1])))
    return np.array(out)


def _fmt(point: np.ndarray) -> list[float]:
    return [round(float(v), 3) for v in point]
