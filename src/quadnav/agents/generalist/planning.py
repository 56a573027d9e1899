"""The generalist's sense of direction: an optimistic cost-to-go over its own belief map.

``Cb(v)`` is the optimal 26-connected path cost (voxels; steps 1, √2, √3) from
voxel ``v`` to the goal on the robot's belief map with every voxel the rays
have not crossed taken as free and every voxel known occupied as blocked
(``docs/design.md``, the belief plan). It is what a real drone could compute
from what it has seen: the kernels read the belief rows of
:class:`~quadnav.envs.belief.BatchState` and never the true map.

A full Dijkstra from the goal (the kernel of :func:`quadnav.planners.cost_to_go`)
is rerun only when a voxel that became known occupied since the last run could
lie on an optimal route from the robot or one of its 26 neighbours: with ``Cb₀``
the values of the last run and ``B`` the voxels blocked since, a voxel ``x``
keeps its value unless ``Cb₀(v) + h(x, v) ≤ Cb₀(x)`` for some ``v`` in ``B``
(``h`` the octile distance, a lower bound of the path length). Blocking only
raises values, so where no ``v`` passes that test an old optimal route from
``x`` survives intact and ``Cb(x) = Cb₀(x)`` exactly.

>>> import numpy as np
>>> from quadnav.envs.belief import BatchState, FREE, OCCUPIED
>>> belief = np.zeros((1, 3 * 2 * 1), dtype=np.uint8)   # one robot, a 3 × 2 × 1 world
>>> belief[0, 2] = OCCUPIED                              # voxel (1, 0, 0) seen occupied
>>> state = BatchState(np.zeros(1, np.int64), np.array([[2, 0, 0]]), np.zeros((1, 3), np.int64),
...                    np.zeros(1, np.int64), belief, np.zeros((1, 3), np.uint8))
>>> plan = BeliefPlan(1, 6, ray_range=20)
>>> float(plan.update(state, np.array([[3, 2, 1]]))[0, 7])     # move (−1, +1, 0): on a route
0.0
>>> plan.values(0, (3, 2, 1))[:, :, 0].round(3).tolist()
[[0.0, 1.0], [inf, 1.414], [2.828, 2.414]]
"""

from __future__ import annotations

import numba
import numpy as np

from quadnav.envs.belief import MOVES, NUM_ACTIONS, OCCUPIED, BatchState
from quadnav.planners.astar import NEIGHBOR_OFFSETS, _heuristic, _search
from quadnav.sensing import RAY_DIRECTIONS

__all__ = ["BeliefPlan", "belief_cost_to_go"]

_COSTS = np.sqrt((MOVES**2).sum(axis=1)).astype(np.float64)
_SEARCH_COSTS = np.linalg.norm(NEIGHBOR_OFFSETS, axis=1)
_RAYS = np.ascontiguousarray(RAY_DIRECTIONS)
_OCTILE = 1
_SLACK = 1e-9
"""Below any difference between two distinct path costs: ties count as 'on a route'."""


@numba.njit(cache=True)
def _compute(row: np.ndarray, s: np.ndarray, goal: np.ndarray, cb: np.ndarray) -> None:
    """Full Dijkstra from ``goal`` over the belief ``row`` (unknown = free) into ``cb``."""
    nx, ny, nz = s[0], s[1], s[2]
    occupied = np.empty((nx, ny, nz), dtype=np.bool_)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                occupied[i, j, k] = (row[(i * ny + j) * nz + k] & 3) == OCCUPIED
    start = (goal[0] * ny + goal[1]) * nz + goal[2]
    _, g, _, _ = _search(occupied, start, -1, 0.0, 0, NEIGHBOR_OFFSETS, _SEARCH_COSTS)
    py, pz = ny + 2, nz + 2
    for i in range(nx):
        for j in range(ny):
            base = ((i + 1) * py + j + 1) * pz + 1
            for k in range(nz):
                cb[(i * ny + j) * nz + k] = g[base + k]


@numba.njit(cache=True, inline="always")
def _inside(s: np.ndarray, i: int, j: int, k: int) -> bool:
    return 0 <= i < s[0] and 0 <= j < s[1] and 0 <= k < s[2]


@numba.njit(cache=True)
def _record(cb: np.ndarray, v: int, i: int, j: int, k: int, stale: np.ndarray,
            n_stale: int) -> int:
    """Add voxel ``v`` (known occupied) to the stale list if the last run took it as free;
    its old value stays in the list, and ``cb[v]`` becomes ``inf`` as on the new map."""
    if np.isfinite(cb[v]):
        if n_stale < stale.shape[0]:
            stale[n_stale, 0], stale[n_stale, 1], stale[n_stale, 2] = i, j, k
            stale[n_stale, 3] = cb[v]
        cb[v] = np.inf
        n_stale += 1
    return n_stale


@numba.njit(cache=True)
def _update_one(row: np.ndarray, s: np.ndarray, p: np.ndarray, goal: np.ndarray,
                ray_range: int, fresh: bool, cb: np.ndarray, stale: np.ndarray,
                n_stale: int, delta: np.ndarray) -> tuple[int, bool]:
    """Bring one robot's ``cb`` up to date where its decision reads it; write the 26
    moves' ``c(a) + Cb(s′) − Cb(s)`` into ``delta`` (``inf`` for a blocked or dead-end
    move). Returns the new stale count and whether a full run was made."""
    ny, nz = s[1], s[2]
    recompute = not fresh
    if not recompute:
        # Voxels become known occupied only where a ray from here ends or by a bump
        # into a neighbour: the first known-occupied voxel along each ray is its end.
        for d in range(14):
            for step in range(1, ray_range + 1):
                i, j, k = p[0] + step * _RAYS[d, 0], p[1] + step * _RAYS[d, 1], \
                    p[2] + step * _RAYS[d, 2]
                if not _inside(s, i, j, k):
                    break
                v = (i * ny + j) * nz + k
                if row[v] & 3 == OCCUPIED:
                    n_stale = _record(cb, v, i, j, k, stale, n_stale)
                    break
        for a in range(NUM_ACTIONS):
            i, j, k = p[0] + MOVES[a, 0], p[1] + MOVES[a, 1], p[2] + MOVES[a, 2]
            if _inside(s, i, j, k):
                v = (i * ny + j) * nz + k
                if row[v] & 3 == OCCUPIED:
                    n_stale = _record(cb, v, i, j, k, stale, n_stale)
        recompute = n_stale > stale.shape[0]
        for a in range(-1, NUM_ACTIONS):
            if recompute:
                break
            di, dj, dk = (0, 0, 0) if a < 0 else (MOVES[a, 0], MOVES[a, 1], MOVES[a, 2])
            i, j, k = p[0] + di, p[1] + dj, p[2] + dk
            if not _inside(s, i, j, k):
                continue
            here = cb[(i * ny + j) * nz + k]
            if not np.isfinite(here):
                continue  # occupied, or cut off from the goal: blocking cannot change it
            for m in range(n_stale):
                h = _heuristic(i - int(stale[m, 0]), j - int(stale[m, 1]),
                               k - int(stale[m, 2]), _OCTILE)
                if stale[m, 3] + h <= here + _SLACK:
                    recompute = True
                    break
    if recompute:
        _compute(row, s, goal, cb)
        n_stale = 0
    base = cb[(p[0] * ny + p[1]) * nz + p[2]]
    for a in range(NUM_ACTIONS):
        i, j, k = p[0] + MOVES[a, 0], p[1] + MOVES[a, 1], p[2] + MOVES[a, 2]
        if _inside(s, i, j, k):
            delta[a] = _COSTS[a] + cb[(i * ny + j) * nz + k] - base
        else:
            delta[a] = np.inf
    return n_stale, recompute


@numba.njit(cache=True, inline="always")
def _update_robot(belief: np.ndarray, world: np.ndarray, pos: np.ndarray, goal: np.ndarray,
                  shapes: np.ndarray, ray_range: int, fresh: np.ndarray, cb: np.ndarray,
                  stale: np.ndarray, n_stale: np.ndarray, runs: np.ndarray,
                  active: np.ndarray, delta: np.ndarray, e: int) -> None:
    if active[e]:
        n_stale[e], ran = _update_one(belief[e], shapes[world[e]], pos[e], goal[e], ray_range,
                                      fresh[e], cb[e], stale[e], n_stale[e], delta[e])
        fresh[e] = True
        runs[e] += ran


@numba.njit(cache=True, parallel=True)
def _update_batch(belief: np.ndarray, world: np.ndarray, pos: np.ndarray, goal: np.ndarray,
                  shapes: np.ndarray, ray_range: int, fresh: np.ndarray, cb: np.ndarray,
                  stale: np.ndarray, n_stale: np.ndarray, runs: np.ndarray,
                  active: np.ndarray, delta: np.ndarray) -> None:
    for e in numba.prange(belief.shape[0]):
        _update_robot(belief, world, pos, goal, shapes, ray_range, fresh, cb, stale, n_stale,
                      runs, active, delta, e)


@numba.njit(cache=True)
def _update_batch_serial(belief: np.ndarray, world: np.ndarray, pos: np.ndarray,
                         goal: np.ndarray, shapes: np.ndarray, ray_range: int,
                         fresh: np.ndarray, cb: np.ndarray, stale: np.ndarray,
                         n_stale: np.ndarray, runs: np.ndarray, active: np.ndarray,
                         delta: np.ndarray) -> None:
    # For a few robots: waking the thread pool costs more than one robot's update.
    for e in range(belief.shape[0]):
        _update_robot(belief, world, pos, goal, shapes, ray_range, fresh, cb, stale, n_stale,
                      runs, active, delta, e)


_PARALLEL_FROM = 16
"""Robots from which an update runs on all cores."""


class BeliefPlan:
    """Per-robot optimistic belief cost-to-go, kept lazily up to date (module docstring).

    Parameters
    ----------
    n
        Number of robots (rows of the :class:`~quadnav.envs.belief.BatchState`).
    max_voxels
        Voxels of the largest world (the belief rows' length).
    ray_range
        The sensor's range in voxels (where newly occupied voxels can appear).
    max_stale
        Voxels blocked since the last full run that are tracked; one more forces a run.
    """

    def __init__(self, n: int, max_voxels: int, ray_range: int, max_stale: int = 256) -> None:
        self.cb = np.full((n, max_voxels), np.inf)
        self.stale = np.zeros((n, max_stale, 4))
        self.n_stale = np.zeros(n, dtype=np.int64)
        self.fresh = np.zeros(n, dtype=bool)
        self.runs = np.zeros(n, dtype=np.int64)
        """Full Dijkstra runs per robot (the rest of the updates reused ``cb``)."""
        self.delta = np.zeros((n, NUM_ACTIONS))
        """``(n, 26)`` ``c(a) + Cb(s′_a) − Cb(s)`` after the last :meth:`update` (≥ 0 up to
        rounding; 0 on an optimistic-optimal move; ``inf`` blocked or cut off)."""
        self.ray_range = int(ray_range)

    def reset(self, e: int | np.ndarray | None = None) -> None:
        """Forget robot ``e``'s plan (all robots when None): its next update runs in full."""
        self.fresh[slice(None) if e is None else e] = False
        self.n_stale[slice(None) if e is None else e] = 0

    def update(self, state: BatchState, shapes: np.ndarray,
               active: np.ndarray | None = None) -> np.ndarray:
        """Bring every robot's plan up to date with its belief row; returns :attr:`delta`.

        ``shapes`` is the ``(worlds, 3)`` voxel shape of each world (the pool's); the
        true occupancy is not an argument. Robots where ``active`` is False keep their
        old rows (an evaluation's finished robots).
        """
        run = np.ones(len(self.fresh), dtype=bool) if active is None else np.asarray(active)
        kernel = _update_batch if len(run) >= _PARALLEL_FROM else _update_batch_serial
        kernel(state.belief, state.world, state.pos, state.goal,
               np.ascontiguousarray(shapes, dtype=np.int64), self.ray_range, self.fresh,
               self.cb, self.stale, self.n_stale, self.runs, run, self.delta)
        return self.delta

    def values(self, e: int, shape: tuple[int, int, int]) -> np.ndarray:
        """Robot ``e``'s ``Cb`` as an array of its world's ``shape`` (exact at its voxel and
        26 neighbours; a lower bound elsewhere until the next full run)."""
        return self.cb[e, : int(np.prod(shape))].reshape(shape).copy()


def belief_cost_to_go(belief_row: np.ndarray, shape: tuple[int, int, int],
                      goal: tuple[int, int, int]) -> np.ndarray:
    """``Cb`` of every voxel from one belief row (:mod:`quadnav.envs.belief` layout), by a
    full Dijkstra: ``cost_to_go`` of the map with unknown voxels free."""
    cb = np.empty(int(np.prod(shape)))
    _compute(np.ascontiguousarray(belief_row, dtype=np.uint8), np.asarray(shape, np.int64),
             np.asarray(goal, np.int64), cb)
    return cb.reshape(shape)
