"""A* and Dijkstra on the 26-connected voxel grid.

A* (Hart, Nilsson & Raphael 1968) with the Euclidean distance as heuristic, which
is consistent for step costs 1, √2 and √3, so the first expansion of the goal is
optimal. Dijkstra is the same search with a zero heuristic. The search runs in a
numba-compiled kernel over flat voxel indices with a binary heap and lazy
deletion; ties in ``f`` go to the larger ``g`` (deeper node), which expands fewer
voxels on open maps.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.worlds import paper_world
>>> grid = VoxelGrid.from_world(paper_world())
>>> round(astar(grid, (2, 2, 2), (16, 8, 6)).cost, 2)
18.93
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numba
import numpy as np

from quadnav.errors import NoPathError
from quadnav.grid import ACTIONS, NULL_ACTION, IndexLike, VoxelGrid
from quadnav.planners.result import PlanResult

__all__ = ["NEIGHBOR_OFFSETS", "astar", "dijkstra", "path_cost", "search_occupancy"]

NEIGHBOR_OFFSETS: np.ndarray = np.ascontiguousarray(np.delete(ACTIONS, NULL_ACTION, axis=0))
"""The 26 moves of the grid graph (every action except the null move)."""
NEIGHBOR_OFFSETS.setflags(write=False)
_NEIGHBOR_COSTS = np.linalg.norm(NEIGHBOR_OFFSETS, axis=1)


@numba.njit(cache=True, inline="always")
def _heap_less(fk: np.ndarray, gk: np.ndarray, a: int, b: int) -> bool:
    return fk[a] < fk[b] or (fk[a] == fk[b] and gk[a] > gk[b])


@numba.njit(cache=True, inline="always")
def _heap_swap(fk: np.ndarray, gk: np.ndarray, nodes: np.ndarray, a: int, b: int) -> None:
    fk[a], fk[b] = fk[b], fk[a]
    gk[a], gk[b] = gk[b], gk[a]
    nodes[a], nodes[b] = nodes[b], nodes[a]


@numba.njit(cache=True)
def _search_kernel(
    occupied: np.ndarray,
    start: int,
    goal: int,
    heuristic_weight: float,
    offsets: np.ndarray,
    costs: np.ndarray,
) -> tuple[np.ndarray, float, int]:
    nx, ny, nz = occupied.shape
    n = nx * ny * nz
    occ = occupied.ravel()
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    gx, gy, gz = goal // (ny * nz), (goal // nz) % ny, goal % nz

    capacity = 1024
    fk = np.empty(capacity)
    gk = np.empty(capacity)
    nodes = np.empty(capacity, dtype=np.int64)
    size = 0

    g[start] = 0.0
    sx, sy, sz = start // (ny * nz), (start // nz) % ny, start % nz
    fk[0] = heuristic_weight * math.sqrt((sx - gx) ** 2 + (sy - gy) ** 2 + (sz - gz) ** 2)
    gk[0] = 0.0
    nodes[0] = start
    size = 1
    expanded = 0
    n_off = offsets.shape[0]

    while size > 0:
        # Pop the minimum.
        node = nodes[0]
        g_node = gk[0]
        size -= 1
        if size > 0:
            fk[0], gk[0], nodes[0] = fk[size], gk[size], nodes[size]
            i = 0
            while True:
                left = 2 * i + 1
                if left >= size:
                    break
                best = left
                if left + 1 < size and _heap_less(fk, gk, left + 1, left):
                    best = left + 1
                if _heap_less(fk, gk, best, i):
                    _heap_swap(fk, gk, nodes, best, i)
                    i = best
                else:
                    break
        if closed[node] or g_node > g[node]:
            continue  # a stale entry (lazy deletion)
        closed[node] = True
        expanded += 1
        if node == goal:
            break
        x, y, z = node // (ny * nz), (node // nz) % ny, node % nz
        for k in range(n_off):
            ax, ay, az = x + offsets[k, 0], y + offsets[k, 1], z + offsets[k, 2]
            if ax < 0 or ay < 0 or az < 0 or ax >= nx or ay >= ny or az >= nz:
                continue
            nb = (ax * ny + ay) * nz + az
            if occ[nb] or closed[nb]:
                continue
            g_new = g_node + costs[k]
            if g_new < g[nb]:
                g[nb] = g_new
                parent[nb] = node
                h = heuristic_weight * math.sqrt((ax - gx) ** 2 + (ay - gy) ** 2 + (az - gz) ** 2)
                if size == capacity:
                    capacity *= 2
                    fk2 = np.empty(capacity)
                    gk2 = np.empty(capacity)
                    nodes2 = np.empty(capacity, dtype=np.int64)
                    fk2[:size] = fk[:size]
                    gk2[:size] = gk[:size]
                    nodes2[:size] = nodes[:size]
                    fk, gk, nodes = fk2, gk2, nodes2
                i = size
                fk[i], gk[i], nodes[i] = g_new + h, g_new, nb
                size += 1
                while i > 0:
                    up = (i - 1) // 2
                    if _heap_less(fk, gk, i, up):
                        _heap_swap(fk, gk, nodes, i, up)
                        i = up
                    else:
                        break

    if not closed[goal]:
        return np.empty(0, dtype=np.int64), np.inf, expanded
    length = 1
    node = goal
    while node != start:
        node = parent[node]
        length += 1
    path = np.empty(length, dtype=np.int64)
    node = goal
    for i in range(length - 1, -1, -1):
        path[i] = node
        node = parent[node]
    return path, g[goal], expanded


def search_occupancy(
    occupied: np.ndarray,
    start: IndexLike,
    goal: IndexLike,
    heuristic_weight: float = 1.0,
) -> tuple[np.ndarray, float, int]:
    """Low-level search on a bool occupancy array without input checks.

    Returns ``(voxel_path, cost, nodes_expanded)``; an empty ``(0, 3)`` path and
    ``inf`` cost when the goal cannot be reached.
    """
    shape = occupied.shape
    s = int(np.ravel_multi_index(tuple(int(v) for v in start), shape))
    t = int(np.ravel_multi_index(tuple(int(v) for v in goal), shape))
    flat, cost, expanded = _search_kernel(
        np.ascontiguousarray(occupied, dtype=np.bool_), s, t, float(heuristic_weight),
        NEIGHBOR_OFFSETS, _NEIGHBOR_COSTS,
    )
    path = np.stack(np.unravel_index(flat, shape), axis=1).astype(np.int64)
    return path, float(cost), int(expanded)


def path_cost(voxel_path: np.ndarray) -> float:
    """Length in voxels of a voxel path (sum of its step lengths)."""
    steps = np.diff(np.asarray(voxel_path, dtype=float), axis=0)
    return float(np.linalg.norm(steps, axis=1).sum())


def _plan(
    grid: VoxelGrid,
    start: IndexLike,
    goal: IndexLike,
    heuristic_weight: float,
    name: str,
    start_point: Sequence[float] | None,
    goal_point: Sequence[float] | None,
) -> PlanResult:
    s = grid.check_free(start, "start")
    t = grid.check_free(goal, "goal")
    began = time.perf_counter()
    path, cost, expanded = search_occupancy(grid.occupied, s, t, heuristic_weight)
    elapsed = time.perf_counter() - began
    if len(path) == 0:
        raise NoPathError(
            f"no collision-free path from voxel {list(s)} to voxel {list(t)} "
            f"({expanded} voxels reachable)"
        )
    metric = grid.index_to_point(path)
    if start_point is not None:
        metric[0] = start_point
    if goal_point is not None:
        metric[-1] = goal_point
    cost_m = float(np.linalg.norm(np.diff(metric, axis=0), axis=1).sum())
    return PlanResult(path, metric, cost, cost_m, expanded, elapsed, name)


def astar(
    grid: VoxelGrid,
    start: IndexLike,
    goal: IndexLike,
    *,
    start_point: Sequence[float] | None = None,
    goal_point: Sequence[float] | None = None,
) -> PlanResult:
    """Shortest 26-connected path between two free voxels by A* (Euclidean heuristic).

    Parameters
    ----------
    grid
        Occupancy to plan in; a move may enter any free in-grid voxel.
    start, goal
        Voxel indices ``(i, j, k)``.
    start_point, goal_point
        Optional metric points that replace the first and last voxel centres of
        the metric path (the world's exact start and goal).

    Raises
    ------
    InvalidPointError
        If start or goal lies outside the grid or in an occupied voxel.
    NoPathError
        If the goal cannot be reached.
    """
    return _plan(grid, start, goal, 1.0, "astar", start_point, goal_point)


def dijkstra(
    grid: VoxelGrid,
    start: IndexLike,
    goal: IndexLike,
    *,
    start_point: Sequence[float] | None = None,
    goal_point: Sequence[float] | None = None,
) -> PlanResult:
    """Shortest 26-connected path by Dijkstra's algorithm (A* with a zero heuristic).

    Same parameters, result and errors as :func:`astar`.
    """
    return _plan(grid, start, goal, 0.0, "dijkstra", start_point, goal_point)
