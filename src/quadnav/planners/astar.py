"""A* and Dijkstra on the 26-connected voxel grid.

A* (Hart, Nilsson & Raphael 1968) with a consistent heuristic for step costs 1,
√2 and √3, so the first expansion of the goal is optimal: the 3D octile distance
by default, or the paper's Euclidean distance. Dijkstra is the same search with a
zero heuristic. The search runs in a numba-compiled kernel over flat voxel indices
with lazy deletion: A*'s open list is a binary heap (numba's ``heapq``), Dijkstra's
one FIFO queue per step length. Ties in ``f`` go to the larger ``g`` (deeper node),
which expands fewer voxels on open maps.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.worlds import paper_world
>>> grid = VoxelGrid.from_world(paper_world())
>>> round(astar(grid, (2, 2, 2), (16, 8, 6)).cost, 2)
18.93
"""

from __future__ import annotations

import functools
import heapq
import math
import time
from collections.abc import Sequence

import numba
import numpy as np

from quadnav.errors import NoPathError, QuadnavError
from quadnav.grid import ACTIONS, NULL_ACTION, IndexLike, VoxelGrid
from quadnav.planners.result import PlanResult, path_cost

__all__ = [
    "HEURISTICS", "NEIGHBOR_OFFSETS", "astar", "cost_to_go", "dijkstra", "path_cost",
    "search_occupancy",
]

NEIGHBOR_OFFSETS: np.ndarray = np.ascontiguousarray(np.delete(ACTIONS, NULL_ACTION, axis=0))
"""The 26 moves of the grid graph (every action except the null move)."""
NEIGHBOR_OFFSETS.setflags(write=False)
_NEIGHBOR_COSTS = np.linalg.norm(NEIGHBOR_OFFSETS, axis=1)


# Ties in f go to the larger g: the heap key is f − TIE_BREAK·g, a shift far below
# the smallest difference between two distinct path costs on the grid.
TIE_BREAK = 1e-9


OPEN, BLOCKED, CLOSED = 0, 1, 2
SQRT2_MINUS_1 = math.sqrt(2.0) - 1.0
SQRT3_MINUS_SQRT2 = math.sqrt(3.0) - math.sqrt(2.0)
HEURISTICS = {"euclidean": 0, "octile": 1}
"""Heuristics by name: the paper's Euclidean distance, or the 3D octile distance (the exact
shortest-path length on an empty 26-connected grid; tighter, still consistent)."""


@numba.njit(cache=True, inline="always")
def _heuristic(dx: int, dy: int, dz: int, kind: int) -> float:
    if kind == 0:
        return math.sqrt(dx * dx + dy * dy + dz * dz)
    a, b, c = abs(dx), abs(dy), abs(dz)
    if a < b:
        a, b = b, a
    if b < c:
        b, c = c, b
    if a < b:
        a, b = b, a
    return a + SQRT2_MINUS_1 * b + SQRT3_MINUS_SQRT2 * c


@numba.njit(cache=True)
def _pad_occupancy(occupied: np.ndarray) -> np.ndarray:
    # A copy padded with one layer of occupied voxels: neighbours then need no bounds
    # checks, and a move is one addition of a flat offset. One byte per voxel says
    # BLOCKED or CLOSED, so the inner loop tests a neighbour with a single load.
    nx, ny, nz = occupied.shape
    py, pz = ny + 2, nz + 2
    state = np.full((nx + 2) * py * pz, BLOCKED, dtype=np.uint8)
    for i in range(nx):
        for j in range(ny):
            base = ((i + 1) * py + j + 1) * pz + 1
            for k in range(nz):
                state[base + k] = BLOCKED if occupied[i, j, k] else OPEN
    return state


@numba.njit(cache=True, inline="always")
def _padded(node: int, ny: int, nz: int) -> int:
    # Flat index of voxel ``node`` in the grid padded by one voxel on every side.
    return ((node // (ny * nz) + 1) * (ny + 2) + (node // nz) % ny + 1) * (nz + 2) + node % nz + 1


@numba.njit(cache=True)
def _search(
    occupied: np.ndarray,
    start: int,
    goal: int,
    heuristic_weight: float,
    heuristic_kind: int,
    offsets: np.ndarray,
    costs: np.ndarray,
    fifo_queues: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Best-first search on the padded grid from flat voxel ``start``; stops when
    ``goal`` is expanded, or runs until the open list is empty when ``goal`` is -1.
    Dijkstra (``heuristic_weight`` 0) uses the FIFO queues unless ``fifo_queues`` is
    False (the benchmark's heap baseline). Returns padded ``(state, g, parent, expanded)``."""
    _, ny, nz = occupied.shape
    py, pz = ny + 2, nz + 2
    state = _pad_occupancy(occupied)
    n_off = offsets.shape[0]
    flat_offsets = np.empty(n_off, dtype=np.int32)
    for k in range(n_off):
        flat_offsets[k] = (offsets[k, 0] * py + offsets[k, 1]) * pz + offsets[k, 2]

    s = _padded(start, ny, nz)
    t = _padded(goal, ny, nz) if goal >= 0 else -1
    n = state.shape[0]
    g = np.full(n, np.inf)
    parent = np.empty(n, dtype=np.int32)  # read only where g is finite
    gx, gy, gz = t // (py * pz), (t // pz) % py, t % pz

    g[s] = 0.0
    sx, sy, sz = s // (py * pz), (s // pz) % py, s % pz
    # A*'s open list: numba's heapq on (key, voxel) tuples, faster than a hand-written
    # heap of two arrays (benchmarks/bench_planners.py measures both).
    open_list = [(heuristic_weight * _heuristic(sx - gx, sy - gy, sz - gz, heuristic_kind), s)]
    # Dijkstra's open list: one FIFO queue per step length (1, √2, √3). Voxels leave
    # in order of g, so each queue receives its keys g + step in order and stays
    # sorted; the next voxel is the least of the three heads. A voxel enters a queue
    # at most once (a later entry in the same queue could not lower its g), so n
    # slots per queue suffice.
    uniform = heuristic_weight == 0.0 and fifo_queues
    slots = n if uniform else 0
    fifo_keys = np.empty((3, slots))
    fifo_nodes = np.empty((3, slots), dtype=np.int32)
    head = np.zeros(3, dtype=np.int64)
    tail = np.zeros(3, dtype=np.int64)
    step_class = np.empty(n_off, dtype=np.int64)
    for k in range(n_off):
        step_class[k] = abs(offsets[k, 0]) + abs(offsets[k, 1]) + abs(offsets[k, 2]) - 1
    if uniform:
        open_list.clear()
        fifo_keys[0, 0], fifo_nodes[0, 0], tail[0] = 0.0, s, 1
    expanded = 0

    while True:
        if uniform:
            queue, least = -1, np.inf
            for q in range(3):
                if head[q] < tail[q] and fifo_keys[q, head[q]] < least:
                    queue, least = q, fifo_keys[q, head[q]]
            if queue < 0:
                break
            node = fifo_nodes[queue, head[queue]]
            head[queue] += 1
        else:
            if len(open_list) == 0:
                break
            _, node = heapq.heappop(open_list)
        if state[node] == CLOSED:
            continue  # a stale entry (lazy deletion)
        state[node] = CLOSED
        expanded += 1
        if node == t:
            break
        g_node = g[node]
        x, y, z = node // (py * pz), (node // pz) % py, node % pz
        for k in range(n_off):
            nb = node + flat_offsets[k]
            if state[nb] != OPEN:
                continue
            g_new = g_node + costs[k]
            if g_new < g[nb]:
                g[nb] = g_new
                parent[nb] = node
                if uniform:
                    q = step_class[k]
                    fifo_keys[q, tail[q]], fifo_nodes[q, tail[q]] = g_new, nb
                    tail[q] += 1
                    continue
                h = heuristic_weight * _heuristic(
                    x + offsets[k, 0] - gx, y + offsets[k, 1] - gy, z + offsets[k, 2] - gz,
                    heuristic_kind,
                )
                heapq.heappush(open_list, (g_new + h - TIE_BREAK * g_new, nb))
    return state, g, parent, expanded


@numba.njit(cache=True)
def _trace_path(parent: np.ndarray, state: np.ndarray, shape: tuple[int, int, int],
                start: int, goal: int) -> np.ndarray:
    """The flat voxel path from ``start`` to ``goal`` through the padded ``parent``
    links of a search; empty when the search did not reach (close) ``goal``."""
    _, ny, nz = shape
    py, pz = ny + 2, nz + 2
    s, t = _padded(start, ny, nz), _padded(goal, ny, nz)
    if state[t] != CLOSED:
        return np.empty(0, dtype=np.int64)
    length = 1
    node = t
    while node != s:
        node = parent[node]
        length += 1
    path = np.empty(length, dtype=np.int64)
    node = t
    for i in range(length - 1, -1, -1):
        x, y, z = node // (py * pz) - 1, (node // pz) % py - 1, node % pz - 1
        path[i] = (x * ny + y) * nz + z
        node = parent[node]
    return path


def _check_size(shape: tuple[int, ...]) -> None:
    if int(np.prod(np.array(shape) + 2)) >= 2**31:
        raise QuadnavError(f"grid {list(shape)} is too large for the planner (2^31 voxels max)")


def search_occupancy(
    occupied: np.ndarray,
    start: IndexLike,
    goal: IndexLike,
    heuristic_weight: float = 1.0,
    heuristic: str = "octile",
) -> tuple[np.ndarray, float, int]:
    """Low-level search on a bool occupancy array without input checks.

    ``heuristic_weight`` 0 gives Dijkstra, 1 A* with ``heuristic`` (a key of
    :data:`HEURISTICS`).

    Returns ``(voxel_path, cost, nodes_expanded)``; an empty ``(0, 3)`` path and
    ``inf`` cost when the goal cannot be reached.
    """
    shape = occupied.shape
    _check_size(shape)
    s = int(np.ravel_multi_index(tuple(int(v) for v in start), shape))
    t = int(np.ravel_multi_index(tuple(int(v) for v in goal), shape))
    state, g, parent, expanded = _search(
        np.ascontiguousarray(occupied, dtype=np.bool_), s, t, float(heuristic_weight),
        HEURISTICS[heuristic], NEIGHBOR_OFFSETS, _NEIGHBOR_COSTS,
    )
    flat = _trace_path(parent, state, shape, s, t)
    cost = g[_padded(t, shape[1], shape[2])] if len(flat) else np.inf
    path = np.stack(np.unravel_index(flat, shape), axis=1).astype(np.int64)
    return path, float(cost), int(expanded)


@functools.cache
def _load_kernel() -> None:
    """Run the kernel once on a 1-voxel grid so that loading (or compiling) it is not
    counted in the first search's ``time_s``."""
    search_occupancy(np.zeros((1, 1, 1), dtype=bool), (0, 0, 0), (0, 0, 0))


def cost_to_go(grid_or_occupancy: VoxelGrid | np.ndarray, goal: IndexLike) -> np.ndarray:
    """Optimal 26-connected path cost in voxels from every voxel to ``goal``.

    One Dijkstra search from ``goal`` over the whole grid, with A*'s step costs
    1, √2 and √3; entry ``[i, j, k]`` equals ``astar(grid, (i, j, k), goal).cost``.

    Parameters
    ----------
    grid_or_occupancy
        A :class:`~quadnav.grid.VoxelGrid`, or an ``(nx, ny, nz)`` bool occupancy array.
    goal
        Voxel index ``(i, j, k)`` of a free voxel.

    Returns
    -------
    numpy.ndarray
        float64 array of the grid's shape; ``inf`` where the voxel is occupied or
        cannot reach the goal, 0 at the goal.

    Raises
    ------
    InvalidPointError
        If ``goal`` lies outside the grid or in an occupied voxel.

    >>> import numpy as np
    >>> occupied = np.zeros((3, 2, 1), dtype=bool)
    >>> occupied[1, 0, 0] = True
    >>> cost_to_go(occupied, (0, 0, 0))[:, :, 0].round(3).tolist()
    [[0.0, 1.0], [inf, 1.414], [2.828, 2.414]]
    """
    if isinstance(grid_or_occupancy, VoxelGrid):
        grid = grid_or_occupancy
    else:
        occupancy = np.asarray(grid_or_occupancy)
        if occupancy.ndim != 3 or occupancy.dtype != np.bool_:
            raise QuadnavError(f"occupancy must be a 3-D bool array, got shape "
                               f"{list(occupancy.shape)} of {occupancy.dtype}")
        grid = VoxelGrid(occupancy, np.zeros(3), 1.0)
    t = grid.check_free(goal, "goal")
    _check_size(grid.shape)
    # The grid graph is undirected with symmetric step costs, so one Dijkstra from the
    # goal gives every voxel's cost to it.
    _, g, _, _ = _search(np.ascontiguousarray(grid.occupied, dtype=np.bool_),
                         int(np.ravel_multi_index(t, grid.shape)), -1, 0.0, 0,
                         NEIGHBOR_OFFSETS, _NEIGHBOR_COSTS)
    nx, ny, nz = grid.shape
    return g.reshape(nx + 2, ny + 2, nz + 2)[1:-1, 1:-1, 1:-1].copy()


def _plan(
    grid: VoxelGrid,
    start: IndexLike,
    goal: IndexLike,
    heuristic_weight: float,
    heuristic: str,
    name: str,
    start_point: Sequence[float] | None,
    goal_point: Sequence[float] | None,
) -> PlanResult:
    if heuristic not in HEURISTICS:
        raise QuadnavError(f"unknown heuristic {heuristic!r}; expected one of {list(HEURISTICS)}")
    s = grid.check_free(start, "start")
    t = grid.check_free(goal, "goal")
    _load_kernel()
    began = time.perf_counter()
    path, cost, expanded = search_occupancy(grid.occupied, s, t, heuristic_weight, heuristic)
    elapsed = time.perf_counter() - began
    if len(path) == 0:
        raise NoPathError(
            f"no collision-free path from voxel {list(s)} to voxel {list(t)} "
            f"({expanded} voxels reachable)"
        )
    return PlanResult.from_voxels(grid, path, name, cost=cost, start_point=start_point,
                                  goal_point=goal_point, nodes_expanded=expanded,
                                  time_s=elapsed)


def astar(
    grid: VoxelGrid,
    start: IndexLike,
    goal: IndexLike,
    *,
    start_point: Sequence[float] | None = None,
    goal_point: Sequence[float] | None = None,
    heuristic: str = "octile",
) -> PlanResult:
    """Shortest 26-connected path between two free voxels by A*.

    Parameters
    ----------
    grid
        Occupancy to plan in; a move may enter any free in-grid voxel.
    start, goal
        Voxel indices ``(i, j, k)``.
    start_point, goal_point
        Optional metric points that replace the first and last voxel centres of
        the metric path (the world's exact start and goal).
    heuristic
        ``"octile"`` (default): the 3D octile distance, the exact path length on an
        empty 26-connected grid, so the tightest consistent heuristic that ignores
        obstacles; or ``"euclidean"``, the paper's L2 norm. Both give the optimal
        cost; the Euclidean distance underestimates diagonal moves and makes A*
        expand 8–50 times more voxels (``benchmarks/bench_planners.py``).

    Raises
    ------
    InvalidPointError
        If start or goal lies outside the grid or in an occupied voxel.
    NoPathError
        If the goal cannot be reached.
    """
    return _plan(grid, start, goal, 1.0, heuristic, "astar", start_point, goal_point)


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
    return _plan(grid, start, goal, 0.0, "euclidean", "dijkstra", start_point, goal_point)
