"""The generalist's sense of direction: an optimistic cost-to-go over its own belief map.

``Cb(v)`` is the optimal 26-connected path cost (voxels; steps 1, √2, √3) from
voxel ``v`` to the goal on the robot's belief map with every voxel the rays
have not crossed taken as free and every voxel known occupied as blocked
(``docs/design.md``, the belief plan). It is what a real drone could compute
from what it has seen: the kernels read the belief rows of
:class:`~quadnav.envs.belief.BatchState` and never the true map.

The decision reads ``Cb`` only at the robot's voxel and its 26 neighbours, so
each robot keeps a D* Lite search from its goal (the kernels of
:mod:`quadnav.planners._dstar_core`, on the belief map): a voxel newly known
occupied repairs ``g`` and ``rhs`` around it, and the search then runs until the
stop test of ``ComputeShortestPath`` holds for all 27 voxels, where ``rhs`` is
then exact (:meth:`BeliefPlan.update`; a decision settles only the neighbours whose
moves could win, :meth:`~quadnav.agents.generalist.GeneralistAgent.decide`). New
occupied voxels can only appear at the ends of the current rays
or by a bump into a neighbour, so only those are read: the rays' readings kept in
the state, and the neighbours in the belief row.

With :attr:`BeliefPlan.unknown_penalty` ``ρ > 0`` entering an unknown voxel (not
the goal) with a voxel known occupied at most :attr:`BeliefPlan.penalty_radius`
voxels away along an axis costs ``ρ`` more, so that the plan prefers what the
rays have seen free to unseen voxels in or next to a wall or slab they have seen
solid. Such a cost rises where a ray's end or a bump makes a voxel known
occupied, and falls to the step when the voxel is seen free, on a current ray;
``Cb`` is then no longer a lower bound of the true cost-to-go.

>>> import numpy as np
>>> from quadnav.envs.belief import BatchState, FREE, OCCUPIED
>>> belief = np.zeros((1, 3 * 2 * 1), dtype=np.uint8)   # one robot, a 3 × 2 × 1 world
>>> belief[0, 2] = OCCUPIED                              # voxel (1, 0, 0) seen occupied
>>> state = BatchState(np.zeros(1, np.int64), np.array([[2, 0, 0]]), np.zeros((1, 3), np.int64),
...                    np.zeros(1, np.int64), belief, np.zeros((1, 3), np.uint8),
...                    np.zeros((1, 14), np.int64))
>>> plan = BeliefPlan(1, ray_range=20)
>>> float(plan.update(state, np.array([[3, 2, 1]]))[0, 7])     # move (−1, +1, 0): on a route
0.0
>>> plan.values(0, (3, 2, 1))[:, :, 0].round(3).tolist()   # exact at (2, 0, 0) and its neighbours
[[0.0, 1.0], [inf, 1.414], [2.828, 2.414]]
"""

from __future__ import annotations

import heapq
import mmap
from typing import NamedTuple

import numba
import numpy as np

from quadnav.envs.belief import FREE, MOVES, NUM_ACTIONS, OCCUPIED, UNKNOWN, BatchState
from quadnav.planners._dstar_core import (
    DStarState,
    compute_shortest_path_to,
    heap_capacity,
    initialize_open,
    initialize_settled,
    move_start,
    update_changed_vertices,
    update_penalties,
    vertex_arrays,
)
from quadnav.planners.astar import NEIGHBOR_OFFSETS, _search
from quadnav.sensing import RAY_DIRECTIONS

__all__ = ["MAX_PENALTY_RADIUS", "MAX_UNKNOWN_PENALTY", "BeliefPlan", "belief_cost_to_go",
           "check_penalty", "check_radius"]

_COSTS = np.sqrt((MOVES**2).sum(axis=1)).astype(np.float64)
_SEARCH_COSTS = np.linalg.norm(NEIGHBOR_OFFSETS, axis=1)
_OFFSETS = np.ascontiguousarray(NEIGHBOR_OFFSETS, dtype=np.int64)
_RAYS = np.ascontiguousarray(RAY_DIRECTIONS)
_OCTILE = 1
_TOLERANCE = 1e-10
"""The searches' tolerance (:class:`~quadnav.planners._dstar_core.DStarState`): the
octile start values are consistent with their neighbours' only up to rounding."""
_CERTIFIED_TOLERANCE = 1e-9
"""Relative slack of the certified route's cost against ``Cb`` (:func:`_certified_move`):
rounding only; two path costs differ by 10⁻⁵ voxels or more."""
MAX_UNKNOWN_PENALTY = 1000.0
"""The largest unknown penalty ``ρ`` (:meth:`BeliefPlan.update`): the validation suites
measured the same from 40 to 1000, and far above it route costs of ρ per voxel would
leave the searches' rounding tolerance (:data:`_TOLERANCE`) behind."""
MAX_PENALTY_RADIUS = 8
"""The farthest reach of the unknown penalty (:attr:`BeliefPlan.penalty_radius`): each
voxel newly known occupied raises up to ``6 × radius`` voxels, and the validation
suites measured 4 worse than 3 already."""
_OPEN_START_SHARE = 1 / 64
"""Above this share of voxels known occupied a search starts by a full Dijkstra
(:func:`_start_search`; measured at 100 × 100 × 20 voxels: repairing 1 % of them
scattered took 1.3-2.3 ms, 3 % 12-16 ms, a Dijkstra 10-13 ms)."""


@numba.njit(cache=True)
def _believed_occupied(row: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``(nx, ny, nz)`` bool: the voxels of the belief ``row`` known occupied."""
    nx, ny, nz = s[0], s[1], s[2]
    occupied = np.empty((nx, ny, nz), dtype=np.bool_)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                occupied[i, j, k] = (row[(i * ny + j) * nz + k] & 3) == OCCUPIED
    return occupied


@numba.njit(cache=True)
def _padded_distances(occupied: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Full Dijkstra from ``goal`` over ``occupied`` (the kernel of ``cost_to_go``): every
    voxel's distance on the grid padded by one voxel (∞ on the padding)."""
    _, ny, nz = occupied.shape
    _, g, _, _ = _search(occupied, (goal[0] * ny + goal[1]) * nz + goal[2], -1, 0.0, 0,
                         _OFFSETS, _SEARCH_COSTS)
    return g


@numba.njit(cache=True)
def _compute(row: np.ndarray, s: np.ndarray, goal: np.ndarray, cb: np.ndarray) -> None:
    """Full Dijkstra from ``goal`` over the belief ``row`` (unknown = free) into ``cb``."""
    nx, ny, nz = s[0], s[1], s[2]
    g = _padded_distances(_believed_occupied(row, s), goal)
    py, pz = ny + 2, nz + 2
    for i in range(nx):
        for j in range(ny):
            base = ((i + 1) * py + j + 1) * pz + 1
            for k in range(nz):
                cb[(i * ny + j) * nz + k] = g[base + k]


@numba.njit(cache=True, inline="always")
def _slab_lengths(s: np.ndarray) -> tuple[int, int]:
    """A search's vertex slab (padded voxels) and heap slab lengths for a world of voxel
    shape ``s``."""
    return (s[0] + 2) * (s[1] + 2) * (s[2] + 2), heap_capacity(s[0] * s[1] * s[2])


@numba.njit(cache=True, inline="always")
def _inside(s: np.ndarray, i: int, j: int, k: int) -> bool:
    return 0 <= i < s[0] and 0 <= j < s[1] and 0 <= k < s[2]


class _Slabs(NamedTuple):
    """All robots' D* Lite arrays, one slab per robot laid end to end (:class:`BeliefPlan`)."""

    layout: np.ndarray
    """``(n, 5)``: per robot the start and length of its vertex slab (padded voxels), the
    start and length of its heap slab, and the world its search is for (−1: none)."""
    known: np.ndarray
    g: np.ndarray
    rhs: np.ndarray
    in_u: np.ndarray
    kk1: np.ndarray
    kk2: np.ndarray
    penalty: np.ndarray
    heap_k1: np.ndarray
    heap_k2: np.ndarray
    heap_s: np.ndarray
    heap_size: np.ndarray  # (n, 1)
    vertices: np.ndarray  # (n, 3): s_start, s_goal, s_last
    km: np.ndarray  # (n, 1)
    steps: np.ndarray  # (n, 26) flat neighbour offsets in robot e's padded grid
    strides: np.ndarray  # (n, 2)


@numba.njit(cache=True, inline="always")
def _search_of(sl: _Slabs, e: int, s: np.ndarray, rho: float) -> DStarState:
    """Robot ``e``'s D* Lite state over its world of voxel shape ``s`` (views of the slabs),
    with the unknown penalty ``rho`` (:attr:`BeliefPlan.unknown_penalty`)."""
    v, h = sl.layout[e, 0], sl.layout[e, 2]
    n, cap = _slab_lengths(s)
    return DStarState(sl.known[v:v + n], sl.g[v:v + n], sl.rhs[v:v + n], sl.in_u[v:v + n],
                      sl.kk1[v:v + n], sl.kk2[v:v + n], sl.heap_k1[h:h + cap],
                      sl.heap_k2[h:h + cap], sl.heap_s[h:h + cap], sl.heap_size[e],
                      sl.vertices[e], sl.km[e], _OFFSETS, sl.steps[e], _SEARCH_COSTS,
                      sl.strides[e], _OCTILE, sl.penalty[v:v + n], rho, _TOLERANCE)


_FACES = _RAYS[:6]
"""The six face neighbours' offsets: the first six rays, along the axes."""


@numba.njit(cache=True)
def _raise_penalties(st: DStarState, row: np.ndarray, s: np.ndarray, goal: np.ndarray,
                     cells: np.ndarray, radius: int) -> None:
    """The penalty of every unknown voxel but the goal at most ``radius`` voxels from one
    of ``cells`` (``(k, 3)``, voxels now known occupied) along an axis becomes 1
    (:attr:`BeliefPlan.unknown_penalty`, :attr:`BeliefPlan.penalty_radius`)."""
    ny, nz = s[1], s[2]
    py, pz = ny + 2, nz + 2
    vertices = np.empty(6 * radius * cells.shape[0], dtype=np.int64)
    n = 0
    for c in range(cells.shape[0]):
        for f in range(6):
            for r in range(1, radius + 1):
                i, j, k = (cells[c, 0] + r * _FACES[f, 0], cells[c, 1] + r * _FACES[f, 1],
                           cells[c, 2] + r * _FACES[f, 2])
                if not _inside(s, i, j, k):
                    break  # and so is the rest of this axis
                if (row[(i * ny + j) * nz + k] & 3 == UNKNOWN
                        and not (i == goal[0] and j == goal[1] and k == goal[2])):
                    vertices[n] = ((i + 1) * py + j + 1) * pz + k + 1
                    n += 1
    if n:
        update_penalties(st, vertices[:n], np.ones(n, dtype=np.uint8))


@numba.njit(cache=True)
def _clear_penalties(st: DStarState, row: np.ndarray, rays: np.ndarray, s: np.ndarray,
                     p: np.ndarray, ray_range: int) -> None:
    """Penalties of voxels the rays from ``p`` (their readings ``rays``) have now seen free
    fall to 0: a voxel becomes known free only on a ray (or where the robot stands). A
    reading of 0 means nothing within ``ray_range``, all of it seen free."""
    ny, nz = s[1], s[2]
    py, pz = ny + 2, nz + 2
    vertices = np.empty(14 * ray_range + 1, dtype=np.int64)
    here = ((p[0] + 1) * py + p[1] + 1) * pz + p[2] + 1
    n = 0
    if st.penalty[here]:  # the robot stands there: free
        vertices[n] = here
        n += 1
    for d in range(14):
        for t in range(1, (rays[d] if rays[d] > 0 else ray_range) + 1):
            i, j, k = p[0] + t * _RAYS[d, 0], p[1] + t * _RAYS[d, 1], p[2] + t * _RAYS[d, 2]
            if not _inside(s, i, j, k):
                break
            v = ((i + 1) * py + j + 1) * pz + k + 1
            if st.penalty[v] and row[(i * ny + j) * nz + k] & 3 == FREE:
                vertices[n] = v
                n += 1
    if n:
        update_penalties(st, vertices[:n], np.zeros(n, dtype=np.uint8))


@numba.njit(cache=True)
def _start_search(st: DStarState, row: np.ndarray, s: np.ndarray, goal: np.ndarray,
                  s_start: int, s_goal: int, radius: int) -> None:
    """A search from scratch over the belief ``row``, left settled where the first
    :func:`compute_shortest_path_to` needs it.

    A robot starts knowing almost nothing, so the usual start is the empty map's
    settled state (:func:`initialize_open`: the octile distance everywhere) with the
    few voxels known occupied then repaired as map changes: the work is the repair
    around them, not a pass over every voxel (on 100 × 100 × 20-voxel worlds the
    first decision took 2-3 ms this way instead of 13 ms, docs/design.md). Where more
    than one voxel in :data:`_OPEN_START_SHARE` is known occupied, repairing costs
    more than a full Dijkstra from the goal (FIFO queues, the kernel of
    ``cost_to_go``), which then settles the search on the same padded layout. Either
    way the search's costs then start without penalties, and those of the unknown
    voxels near known-occupied ones (``radius``) are raised as map changes."""
    nx, ny, nz = s[0], s[1], s[2]
    py, pz = ny + 2, nz + 2
    n = nx * ny * nz
    n_occupied = 0
    for v in range(n):
        n_occupied += row[v] & 3 == OCCUPIED
    cells = np.empty((n_occupied, 3), dtype=np.int64)
    c = 0
    for v in range(n if n_occupied else 0):
        if row[v] & 3 == OCCUPIED:
            cells[c, 0], cells[c, 1], cells[c, 2] = v // (ny * nz), (v // nz) % ny, v % nz
            c += 1
    if n_occupied > _OPEN_START_SHARE * n:
        occupied = _believed_occupied(row, s)
        st.known[:] = True  # the padding: known occupied
        st.penalty[:] = 0
        for i in range(nx):
            for j in range(ny):
                base = ((i + 1) * py + j + 1) * pz + 1
                for k in range(nz):
                    st.known[base + k] = occupied[i, j, k]
        initialize_settled(st, s_start, s_goal, _padded_distances(occupied, goal))
    else:
        initialize_open(st, s_start, s_goal)  # the padding alone known, no penalties
        update_changed_vertices(st, cells)
    if st.rho > 0.0:
        _raise_penalties(st, row, s, goal, cells, radius)


@numba.njit(cache=True)
def _certified_move(st: DStarState, row: np.ndarray, s: np.ndarray, p: np.ndarray,
                    goal: np.ndarray, base: float, first_ok: np.ndarray) -> int:
    """The first move of a route from ``p`` to ``goal`` over voxels the belief ``row``
    knows free whose cost is ``Cb(p) = base``, else −1 (:attr:`BeliefPlan.certain`).

    Known-free voxels are truly free, so no move on such a route can collide; with no
    unknown penalty ``Cb`` is a lower bound of the true cost-to-go, and the route is
    then also an optimal one of the true map. The walk steps to the
    known-free neighbour with the least ``c + rhs`` and gives up as soon as the cost
    so far plus that ``rhs`` exceeds ``base``: ``rhs`` guides it, the cost it sums
    decides (docs/design.md, the decision rule). The first step takes only moves where
    ``first_ok`` is True (a decision leaves out the neighbours whose ``rhs`` its search
    has not settled: their true ``c + rhs`` exceeds ``base``)."""
    if not base < np.inf:
        return -1
    ny, nz = s[1], s[2]
    py, pz = ny + 2, nz + 2
    known, rhs = st.known, st.rhs
    budget = base + _CERTIFIED_TOLERANCE * max(1.0, base)
    x, y, z = p[0], p[1], p[2]
    cost = 0.0
    first = -1
    for _ in range(int(budget) + 1):  # every step costs at least 1
        if x == goal[0] and y == goal[1] and z == goal[2]:
            return first if cost <= budget else -1
        v = ((x + 1) * py + y + 1) * pz + z + 1
        best, best_value = -1, np.inf
        for a in range(NUM_ACTIONS):
            i, j, k = x + MOVES[a, 0], y + MOVES[a, 1], z + MOVES[a, 2]
            u = v + (MOVES[a, 0] * py + MOVES[a, 1]) * pz + MOVES[a, 2]
            if known[u]:
                continue  # known occupied, or off the grid (the padding)
            if (row[(i * ny + j) * nz + k] & 3 != FREE
                    and not (i == goal[0] and j == goal[1] and k == goal[2])):
                continue  # unknown: not certain
            if first < 0 and not first_ok[a]:
                continue
            value = _COSTS[a] + rhs[u]
            if value < best_value:
                best, best_value = a, value
        if best < 0 or cost + best_value > budget:
            return -1
        if first < 0:
            first = best
        cost += _COSTS[best]
        x, y, z = x + MOVES[best, 0], y + MOVES[best, 1], z + MOVES[best, 2]
    return -1


@numba.njit(cache=True)
def _prepare_search(row: np.ndarray, rays: np.ndarray, s: np.ndarray, p: np.ndarray,
                    goal: np.ndarray, fresh: bool, sl: _Slabs, e: int, rho: float,
                    radius: int, ray_range: int) -> tuple[DStarState, float, bool]:
    """Robot ``e``'s search with what its belief ``row`` learned at ``p`` (``rays``: the
    readings its rays took there) given to it as map changes, or started afresh (a new
    goal or world, or ``fresh`` False); ``rho`` and ``radius``: the unknown penalty and its
    reach. Returns the search, ``Cb(p)`` as the search held it before (a target of the
    last update, read before the changes) and whether the search went on (else it
    started afresh). The search has not run: :func:`_search_targets` says what to
    settle."""
    ny, nz = s[1], s[2]
    py, pz = ny + 2, nz + 2
    st = _search_of(sl, e, s, rho)
    s_start = ((p[0] + 1) * py + p[1] + 1) * pz + p[2] + 1
    s_goal = ((goal[0] + 1) * py + goal[1] + 1) * pz + goal[2] + 1
    if fresh and st.vertices[1] != s_goal:
        fresh = False  # a new goal (or world): the old search says nothing
    before = 0.0
    if not fresh:
        st.strides[0], st.strides[1] = py * pz, pz
        for a in range(_OFFSETS.shape[0]):
            st.steps[a] = (_OFFSETS[a, 0] * py + _OFFSETS[a, 1]) * pz + _OFFSETS[a, 2]
        _start_search(st, row, s, goal, s_start, s_goal, radius)
    else:
        move_start(st, s_start)
        before = st.rhs[s_start]  # Cb(s) before what is learned here (a last target)
        # Voxels become known occupied only where a ray from here ends or by a bump
        # into a neighbour. A ray's end is the voxel its reading counts to, unless the
        # ray left the grid there; it is then known occupied in the belief, and it is
        # the first such voxel on the ray (the ones before it were seen free).
        cells = np.empty((14 + NUM_ACTIONS, 3), dtype=np.int64)
        n_cells = 0
        for d in range(14):
            r = rays[d]
            i, j, k = p[0] + r * _RAYS[d, 0], p[1] + r * _RAYS[d, 1], p[2] + r * _RAYS[d, 2]
            if (r > 0 and _inside(s, i, j, k)
                    and not st.known[((i + 1) * py + j + 1) * pz + k + 1]):
                cells[n_cells, 0], cells[n_cells, 1], cells[n_cells, 2] = i, j, k
                n_cells += 1
        for a in range(NUM_ACTIONS):
            i, j, k = p[0] + MOVES[a, 0], p[1] + MOVES[a, 1], p[2] + MOVES[a, 2]
            if (_inside(s, i, j, k) and row[(i * ny + j) * nz + k] & 3 == OCCUPIED
                    and not st.known[((i + 1) * py + j + 1) * pz + k + 1]):
                cells[n_cells, 0], cells[n_cells, 1], cells[n_cells, 2] = i, j, k
                n_cells += 1
        if n_cells:
            update_changed_vertices(st, cells[:n_cells])
        if rho > 0.0:
            if n_cells:
                _raise_penalties(st, row, s, goal, cells[:n_cells], radius)
            _clear_penalties(st, row, rays, s, p, ray_range)
    return st, before, fresh


@numba.njit(cache=True)
def _search_targets(st: DStarState, s: np.ndarray, p: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, int]:
    """The voxels a decision at ``p`` reads: ``(offsets, moves, n)``, the first ``n`` rows
    of ``offsets`` the targets' voxel offsets from ``s_start`` (``p`` first, then each
    neighbour not known occupied) and ``moves`` their moves (−1 for ``p``)."""
    py, pz = s[1] + 2, s[2] + 2
    s_start = st.vertices[0]
    targets = np.zeros((NUM_ACTIONS + 1, 3), dtype=np.int64)
    moves = np.full(NUM_ACTIONS + 1, -1, dtype=np.int64)
    n = 1
    for a in range(NUM_ACTIONS):
        if not st.known[s_start + (MOVES[a, 0] * py + MOVES[a, 1]) * pz + MOVES[a, 2]]:
            targets[n] = MOVES[a]
            moves[n] = a
            n += 1
    return targets, moves, n


@numba.njit(cache=True)
def _record(st: DStarState, s: np.ndarray, p: np.ndarray, fresh: bool, before: float,
            delta: np.ndarray, route: np.ndarray, cost: np.ndarray, e: int, rho: float
            ) -> float:
    """After the search: ``Cb(p)`` into ``cost[e]`` (returned), the robot's ``route`` row
    (:attr:`BeliefPlan.route`) and the 26 moves' ``c(a) + Cb(s′) − Cb(s)`` into ``delta``
    (``inf`` for a move off the grid; exact where the search settled the target)."""
    base = st.rhs[st.vertices[0]]
    cost[e] = base
    if not fresh:
        route[0], route[1] = base, 0.0
    elif base - before > 0.0 and base < np.inf:
        route[1] += base - before  # the route from here has proved longer
    _write_delta(st, s, p, delta, rho, base)
    return base


@numba.njit(cache=True)
def _write_delta(st: DStarState, s: np.ndarray, p: np.ndarray, delta: np.ndarray, rho: float,
                 base: float) -> None:
    """The 26 moves' ``c(a) + ρ·penalty + rhs(s′) − base`` into ``delta`` (``inf`` off the
    grid)."""
    py, pz = s[1] + 2, s[2] + 2
    for a in range(NUM_ACTIONS):
        i, j, k = p[0] + MOVES[a, 0], p[1] + MOVES[a, 1], p[2] + MOVES[a, 2]
        if _inside(s, i, j, k):
            t = ((i + 1) * py + j + 1) * pz + k + 1
            delta[a] = _COSTS[a] + rho * st.penalty[t] + st.rhs[t] - base
        else:
            delta[a] = np.inf


_SETTLE_ALL = np.full(NUM_ACTIONS + 1, np.inf)
"""``give_up`` for every target: settle them all (:func:`compute_shortest_path_to`)."""
_ANY_FIRST_MOVE = np.ones(NUM_ACTIONS, dtype=np.bool_)


@numba.njit(cache=True)
def _update_one(row: np.ndarray, rays: np.ndarray, s: np.ndarray, p: np.ndarray,
                goal: np.ndarray, fresh: bool, sl: _Slabs, e: int, delta: np.ndarray,
                route: np.ndarray, cost: np.ndarray, certain: np.ndarray, certify: bool,
                rho: float, radius: int, ray_range: int) -> tuple[int, bool]:
    """Bring robot ``e``'s search up to date with its belief ``row`` where its decision
    reads it (:func:`_prepare_search`), settle all 27 targets and write its rows
    (:func:`_record`) and, with ``certify``, ``certain[e]`` (:attr:`BeliefPlan.certain`;
    else −1). Returns the vertices expanded and whether the search started afresh."""
    st, before, went_on = _prepare_search(row, rays, s, p, goal, fresh, sl, e, rho, radius,
                                          ray_range)
    targets, _, n = _search_targets(st, s, p)
    expanded = compute_shortest_path_to(st, targets[:n], True, _SETTLE_ALL[:n])
    base = _record(st, s, p, went_on, before, delta, route, cost, e, rho)
    certain[e] = _certified_move(st, row, s, p, goal, base, _ANY_FIRST_MOVE) if certify else -1
    return expanded, not went_on


@numba.njit(cache=True, inline="always")
def _claim_slabs(sl: _Slabs, e: int, s: np.ndarray, w: int, fresh: np.ndarray) -> bool:
    """Whether robot ``e``'s slabs hold a search over world ``w`` of voxel shape ``s``
    (else it must be left alone until they are laid out again); a robot on another
    world than its search's loses the search (``fresh[e]`` False)."""
    n_vertices, n_heap = _slab_lengths(s)
    if n_vertices > sl.layout[e, 1] or n_heap > sl.layout[e, 3]:
        return False
    if sl.layout[e, 4] != w:
        fresh[e] = False  # another world: the old search says nothing
        sl.layout[e, 4] = w
    return True


@numba.njit(cache=True)
def _update_robot(belief: np.ndarray, rays: np.ndarray, world: np.ndarray, pos: np.ndarray,
                  goal: np.ndarray, shapes: np.ndarray, fresh: np.ndarray, sl: _Slabs,
                  expanded: np.ndarray, runs: np.ndarray, active: np.ndarray,
                  delta: np.ndarray, route: np.ndarray, cost: np.ndarray,
                  certain: np.ndarray, certify: bool, rho: float, radius: int,
                  ray_range: int, e: int) -> int:
    """Robot ``e``'s update; returns 1 when its slabs are too short for its world (it is
    then left alone), else 0. Not inlined into the parallel loop: numba 0.68's parfors
    lose what a prange body writes into a named tuple's array field."""
    if not active[e]:
        return 0
    s = shapes[world[e]]
    if not _claim_slabs(sl, e, s, world[e], fresh):
        return 1
    n, afresh = _update_one(belief[e], rays[e], s, pos[e], goal[e], fresh[e], sl, e,
                            delta[e], route[e], cost, certain, certify, rho, radius,
                            ray_range)
    fresh[e] = True
    expanded[e] += n
    runs[e] += afresh
    return 0


@numba.njit(cache=True, parallel=True)
def _update_batch(belief: np.ndarray, rays: np.ndarray, world: np.ndarray, pos: np.ndarray,
                  goal: np.ndarray, shapes: np.ndarray, fresh: np.ndarray, sl: _Slabs,
                  expanded: np.ndarray, runs: np.ndarray, active: np.ndarray,
                  delta: np.ndarray, route: np.ndarray, cost: np.ndarray,
                  certain: np.ndarray, certify: bool, rho: float, radius: int,
                  ray_range: int, short: np.ndarray) -> bool:
    # Returns whether some robot's slabs were too short (``short``). ``short`` is an
    # array, not a sum: with a reduction the loop ran 10-20x slower.
    # This parallel loop also serves a single robot: numba compiles its body (as a
    # gufunc) faster than the same body in a plain loop (one robot's decisions on
    # large worlds took 0.20 ms a step that way, 0.17 ms this way).
    for e in numba.prange(belief.shape[0]):
        short[e] = _update_robot(belief, rays, world, pos, goal, shapes, fresh, sl,
                                 expanded, runs, active, delta, route, cost, certain,
                                 certify, rho, radius, ray_range, e)
    return bool(short.any())


def _fresh_pages(n: int, dtype: type) -> np.ndarray:
    """``n`` zeros of ``dtype`` in fresh anonymous memory (``mmap``), not numpy's own.

    numpy asks Linux for 2 MB pages for a large array (``madvise``), and the first
    touch of such a page zeroes all of it. A search touches a few scattered voxels
    of its slabs per step, so with huge pages its first repairs zeroed megabytes
    per robot: 256 robots on large worlds decided 23x slower over their first 30
    steps (``benchmarks/bench_generalist.py decisions``). Ordinary pages are zeroed
    4 KB at a time, where they are touched.
    """
    size = max(n * np.dtype(dtype).itemsize, 1)
    return np.frombuffer(mmap.mmap(-1, size), dtype=dtype, count=n)


def _slabs(sizes: np.ndarray) -> _Slabs:
    """Slabs for robots whose worlds have ``sizes`` (``(n, 3)``) voxels; no search yet."""
    n = len(sizes)
    layout = np.full((n, 5), -1, dtype=np.int64)
    for e in range(n):
        layout[e, 1], layout[e, 3] = _slab_lengths(sizes[e])
    layout[:, 0] = np.cumsum(layout[:, 1]) - layout[:, 1]
    layout[:, 2] = np.cumsum(layout[:, 3]) - layout[:, 3]
    nv, nh = int(layout[:, 1].sum()), int(layout[:, 3].sum())
    known, g, rhs, in_u, kk1, kk2, penalty = vertex_arrays(nv, _fresh_pages)
    known[:] = True
    return _Slabs(layout, known, g, rhs, in_u, kk1, kk2, penalty, _fresh_pages(nh, np.float64),
                  _fresh_pages(nh, np.float64), _fresh_pages(nh, np.int64),
                  np.zeros((n, 1), dtype=np.int64), np.full((n, 3), -1, dtype=np.int64),
                  np.zeros((n, 1)), np.zeros((n, len(_OFFSETS)), dtype=np.int64),
                  np.zeros((n, 2), dtype=np.int64))


class BeliefPlan:
    """Per-robot optimistic belief cost-to-go, kept up to date by D* Lite (module docstring).

    Parameters
    ----------
    n
        Number of robots (rows of the :class:`~quadnav.envs.belief.BatchState`).
    ray_range
        The sensor's range in voxels (the view gain's rays, :attr:`ray_range`). The
        updates take the rays' readings from the state.
    """

    def __init__(self, n: int, ray_range: int) -> None:
        self.fresh = np.zeros(n, dtype=bool)
        self.runs = np.zeros(n, dtype=np.int64)
        """Searches started afresh per robot (at its first update, or a new goal or world)."""
        self.expanded = np.zeros(n, dtype=np.int64)
        """Vertices expanded per robot over all its updates."""
        self.delta = np.zeros((n, NUM_ACTIONS))
        """``(n, 26)`` ``c(a) + Cb(s′_a) − Cb(s)`` after the last :meth:`update` (≥ 0 up to
        rounding; 0 on an optimistic-optimal move; ``inf`` blocked or cut off). After a
        decision (:meth:`~quadnav.agents.generalist.GeneralistAgent.decide`, which
        settles only the targets it needs) it is exact at the moves the rule weighed in
        full, and elsewhere what the search had found."""
        self.route = np.zeros((n, 2))
        """``(n, 2)`` per robot: ``Cb`` at its voxel when its search started, and the sum
        since of the rises of ``Cb`` at its voxel from one update to the next (what it
        learned, not where it went: :meth:`surprise`)."""
        self.cost = np.zeros(n)
        """``(n,)`` ``Cb`` at each robot's voxel after the last :meth:`update` (0 for a new
        plan)."""
        self.certain = np.full(n, -1, dtype=np.int64)
        """``(n,)`` after the last :meth:`update`: the first move of a route to the goal
        over known-free voxels as short as the plan's, ``Cb(s)`` (sure to collide
        nowhere; without the unknown penalty also optimal on the true map), or −1 where
        there is none."""
        self.ray_range = int(ray_range)
        self.unknown_penalty = 0.0
        """``ρ`` of the searches: entering an unknown voxel (not the goal) within
        :attr:`penalty_radius` of a voxel known occupied costs ``ρ`` on top of the step
        (:meth:`update`)."""
        self.penalty_radius = 1
        """How far the unknown penalty reaches: an unknown voxel is penalised when a voxel
        known occupied lies at most this many voxels from it along an axis (1: it shares
        a face with one)."""
        self._slabs = _slabs(np.zeros((n, 3), dtype=np.int64))
        self._all = np.ones(n, dtype=bool)
        self._short = np.zeros(n, dtype=np.int8)

    def reset(self, e: int | np.ndarray | None = None) -> None:
        """Forget robot ``e``'s plan (all robots when None): its next update starts afresh,
        and until then its rows read as a new plan's (:attr:`delta` 0, no
        :attr:`route` or :attr:`certain` move)."""
        rows = slice(None) if e is None else e
        self.fresh[rows] = False
        self.delta[rows] = 0.0
        self.cost[rows] = 0.0
        self.route[rows] = 0.0
        self.certain[rows] = -1

    def update(self, state: BatchState, shapes: np.ndarray,
               active: np.ndarray | None = None, certify: bool = True,
               unknown_penalty: float = 0.0, penalty_radius: int = 1) -> np.ndarray:
        """Bring every robot's plan up to date with its belief row; returns :attr:`delta`.

        ``shapes`` is the ``(worlds, 3)`` voxel shape of each world (the pool's); the
        true occupancy is not an argument. Robots where ``active`` is False keep their
        old rows (an evaluation's finished robots). ``certify`` looks for certified
        routes (:attr:`certain`, all −1 without). ``unknown_penalty`` is ``ρ``
        (:attr:`unknown_penalty`) and ``penalty_radius`` its reach (:attr:`penalty_radius`);
        another ``ρ`` or reach than the last update's starts every search afresh.
        """
        return self.update_checked(state, np.ascontiguousarray(shapes, dtype=np.int64),
                                   self._all if active is None else np.asarray(active),
                                   bool(certify), check_penalty(unknown_penalty),
                                   check_radius(penalty_radius))

    def update_checked(self, state: BatchState, shapes: np.ndarray, active: np.ndarray,
                       certify: bool, unknown_penalty: float, penalty_radius: int
                       ) -> np.ndarray:
        """:meth:`update` with its arguments already checked and converted: ``shapes``
        C-contiguous int64, ``active`` a bool array, ``unknown_penalty`` from
        :func:`check_penalty` and ``penalty_radius`` from :func:`check_radius` (a lone
        robot's decisions call it every step, and the checks and conversions were a
        tenth of a decision's time on small worlds)."""
        rho, radius = unknown_penalty, penalty_radius
        self.use_penalty(rho, radius)
        args = (state.belief, state.rays, state.world, state.pos, state.goal, shapes,
                self.fresh, self._slabs, self.expanded, self.runs, active, self.delta,
                self.route, self.cost, self.certain, certify, rho, radius, self.ray_range,
                self._short)
        if _update_batch(*args):
            args = (*args[:7], self.lay_out(shapes[state.world]), *args[8:])
            _update_batch(*args)
        return self.delta

    def use_penalty(self, unknown_penalty: float, penalty_radius: int) -> None:
        """Plan with this ``ρ`` and reach from now on (checked values); another than the
        last update's starts every search afresh."""
        if (unknown_penalty != self.unknown_penalty
                or penalty_radius != self.penalty_radius):
            self.fresh[:] = False
            self.unknown_penalty, self.penalty_radius = unknown_penalty, penalty_radius

    def lay_out(self, sizes: np.ndarray) -> _Slabs:
        """New slabs for robots on worlds of voxel ``sizes`` (``(n, 3)``), for when some
        robot's world outgrew its slabs; every search starts afresh. Returns them."""
        self._slabs = _slabs(sizes)
        self.fresh[:] = False
        return self._slabs

    @property
    def slabs(self) -> _Slabs:
        """All robots' search arrays (the compiled decision's argument)."""
        return self._slabs

    def cut_off(self) -> np.ndarray:
        """``(n,)`` bool: robots whose last :meth:`update` found ``Cb(s) = ∞``, no finite
        route to the goal even with every unknown voxel free. Known-occupied voxels are
        truly occupied, so the goal is then unreachable from where the robot is."""
        cut: np.ndarray = ~np.isfinite(self.cost)
        return cut

    def surprise(self) -> np.ndarray:
        """``(n,)`` how much longer the optimistic route has proved than it first seemed:
        the rises of ``Cb`` at the robot's voxel, summed over its updates, over ``Cb`` at
        its start (at least one voxel). 0 in a world as open as the plan assumed. The sum
        is ``cost flown + Cb(s) − Cb(start)`` less the ``Δ`` of the moves taken, the
        robot's own detours from the optimistic route."""
        out: np.ndarray = self.route[:, 1] / np.maximum(self.route[:, 0], 1.0)
        return out

    def values(self, e: int, shape: tuple[int, int, int]) -> np.ndarray:
        """Robot ``e``'s ``rhs`` as an array of its world's ``shape``: ``Cb`` exactly at its
        voxel and 26 neighbours after an :meth:`update`; elsewhere what the search has
        found so far."""
        v = int(self._slabs.layout[e, 0])
        padded = tuple(int(c) + 2 for c in shape)
        rhs = self._slabs.rhs[v:v + int(np.prod(padded))].reshape(padded)
        return rhs[1:-1, 1:-1, 1:-1].copy()


def check_penalty(penalty: object) -> float:
    """The unknown penalty ``ρ`` (:attr:`BeliefPlan.unknown_penalty`) as a float, or a
    ValueError naming it: a number in [0, :data:`MAX_UNKNOWN_PENALTY`]."""
    rho = float(penalty)  # type: ignore[arg-type]
    if not 0.0 <= rho <= MAX_UNKNOWN_PENALTY:
        raise ValueError(f"unknown_penalty must be a number in [0, {MAX_UNKNOWN_PENALTY:g}]"
                         f", got {rho!r}")
    return rho


def check_radius(radius: object) -> int:
    """The unknown penalty's reach (:attr:`BeliefPlan.penalty_radius`) as an int, or a
    ValueError naming it: an integer in [1, :data:`MAX_PENALTY_RADIUS`]."""
    if (isinstance(radius, bool) or not isinstance(radius, (int, np.integer))
            or not 1 <= radius <= MAX_PENALTY_RADIUS):
        raise ValueError(f"penalty_radius must be an integer in [1, {MAX_PENALTY_RADIUS}], "
                         f"got {radius!r}")
    return int(radius)


@numba.njit(cache=True)
def _penalized_compute(row: np.ndarray, s: np.ndarray, goal: np.ndarray, rho: float,
                       radius: int, cb: np.ndarray) -> None:
    """Full Dijkstra from ``goal`` over the belief ``row`` into ``cb`` (flat), entering an
    unknown voxel other than the goal with a known-occupied one at most ``radius``
    voxels away along an axis costing ``rho`` on top of the step: the definition the
    searches' penalties keep (a binary heap, no repair)."""
    nx, ny, nz = s[0], s[1], s[2]
    n = nx * ny * nz
    enter = np.zeros(n)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                v = (i * ny + j) * nz + k
                if row[v] & 3 != UNKNOWN or (i == goal[0] and j == goal[1] and k == goal[2]):
                    continue
                for q in range(6):
                    for r in range(1, radius + 1):
                        a, b, d = (i + r * _FACES[q, 0], j + r * _FACES[q, 1],
                                   k + r * _FACES[q, 2])
                        if _inside(s, a, b, d) and row[(a * ny + b) * nz + d] & 3 == OCCUPIED:
                            enter[v] = rho
    cb[:] = np.inf
    g0 = (goal[0] * ny + goal[1]) * nz + goal[2]
    cb[g0] = 0.0
    heap = [(0.0, g0)]
    while heap:
        d_v, v = heapq.heappop(heap)
        if d_v > cb[v]:
            continue
        i, j, k = v // (ny * nz), (v // nz) % ny, v % nz
        offer = d_v + enter[v]
        for a in range(NUM_ACTIONS):
            x, y, z = i - MOVES[a, 0], j - MOVES[a, 1], k - MOVES[a, 2]
            if not _inside(s, x, y, z):
                continue
            u = (x * ny + y) * nz + z
            if row[u] & 3 == OCCUPIED:
                continue
            value = offer + _COSTS[a]
            if value < cb[u]:
                cb[u] = value
                heapq.heappush(heap, (value, u))


def belief_cost_to_go(belief_row: np.ndarray, shape: tuple[int, int, int],
                      goal: tuple[int, int, int], unknown_penalty: float = 0.0,
                      penalty_radius: int = 1) -> np.ndarray:
    """``Cb`` of every voxel from one belief row (:mod:`quadnav.envs.belief` layout), by a
    full Dijkstra: ``cost_to_go`` of the map with unknown voxels free; with
    ``unknown_penalty`` ``ρ > 0`` entering an unknown voxel (not the goal) with a voxel
    known occupied at most ``penalty_radius`` voxels away along an axis costs ``ρ`` more
    (:attr:`BeliefPlan.unknown_penalty`, :attr:`BeliefPlan.penalty_radius`)."""
    cb = np.empty(int(np.prod(shape)))
    row = np.ascontiguousarray(belief_row, dtype=np.uint8)
    s, g = np.asarray(shape, np.int64), np.asarray(goal, np.int64)
    if unknown_penalty:
        _penalized_compute(row, s, g, float(unknown_penalty),
                           check_radius(penalty_radius), cb)
    else:
        _compute(row, s, g, cb)
    return cb.reshape(shape)
