"""Numba kernels of D* Lite (optimised version, Koenig & Likhachev 2002, Fig. 4).

The procedures keep the paper's names and notation so the code can be read
against the pseudocode: ``g``, ``rhs``, ``km``, the priority queue ``U``,
``s_start``, ``s_goal``, ``CalculateKey``, ``UpdateVertex``,
``ComputeShortestPath``. The search runs backwards, from ``s_goal`` towards
``s_start``, on the 26-connected grid with step costs 1, √2, √3; ``kind``
selects the heuristic as :data:`quadnav.planners.astar.HEURISTICS` does.

The whole state travels as one :class:`DStarState`. Vertices are flat C-order
indices of the grid padded with one layer of voxels on every side, as in A*'s
kernel: the padding is known occupied from the start, so a neighbour is one
addition of a flat offset and needs no bounds check. An edge ``(u, v)`` costs the
step length when both ends are free in the *known* map and ∞ otherwise, so a
known occupied voxel is a vertex whose every edge is infinite (its ``rhs`` is ∞);
a vertex may also carry a penalty, added to the cost of every edge into it
(``DStarState.penalty``; the planner's are 0).
Two loops visit the neighbours: :func:`_best_successor` (the min and argmin of
``c(s, s') + g(s')``) and :func:`_update_predecessors` (the ``rhs`` repair after
``g(u)`` changes).

``U`` is a binary heap with lazy deletion: ``in_u[s]`` says whether ``s`` is in
``U`` and ``kk1[s], kk2[s]`` hold its current key; a heap entry whose key differs
from the vertex's current key, or whose vertex is not in ``U``, is stale and is
dropped when it reaches the top. ``U.Update`` pushes a fresh entry and
``U.Remove`` only clears ``in_u``. When the heap array is full it is compacted to
one entry per vertex of ``U`` (at most ``n``, and the capacity is ``2n + 64``
for the ``n`` voxels of the unpadded grid).

Three departures from the letter of the pseudocode. The heuristic is scaled by
``1 - 1e-9`` (see ``_H_SCALE``) so that rounding cannot break its exact ties. And
``UpdateVertex(s)`` of a neighbour runs only when ``rhs(s)`` changed: otherwise
``s`` stays consistent, or stays in ``U`` with a key computed under an older
``km`` and ``s_start``, which is a lower bound of its current key (triangle
inequality of ``h``) and is refreshed by the ``k_old < k_new`` test when it
reaches the top, as in the paper. Skipping saves a key computation and a heap
push per neighbour. And the ``rhs`` repair after ``g(u)`` changed compares
``rhs(s)`` with ``c(s, u) + g(u)`` within the state's ``tol`` (0, exact, for the
planner): a search started from closed-form values (:func:`initialize_open`) is
consistent only up to rounding, and an exact test would miss an ``s`` whose ``rhs``
came through ``u`` by a last-bit difference and keep it. Any ``tol`` far below the
smallest difference of two path costs (sums of 1, √2 and √3) keeps the search
exact up to rounding; recomputing a few more ``rhs`` than needed changes nothing.

The kernels take the state's arrays out of it once, before their loops: numba
pays for every access to an array through the 17-array state, and for every call
of a helper that takes the whole state (0.15 µs measured), which matters in the
belief plan's many small searches (docs/design.md).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numba
import numpy as np

from quadnav.planners.astar import _heuristic

__all__ = [
    "NEVER",
    "DStarState",
    "compute_shortest_path",
    "compute_shortest_path_to",
    "heap_capacity",
    "initialize",
    "initialize_open",
    "initialize_settled",
    "make_state",
    "move_start",
    "next_vertex",
    "replan",
    "replan_in_parallel_loop",
    "settled_targets",
    "update_changed_vertices",
    "update_penalties",
    "vertex_arrays",
]

_INF = np.inf
START, GOAL, LAST = 0, 1, 2
"""Positions of ``s_start``, ``s_goal`` and ``s_last`` in :attr:`DStarState.vertices`."""


class DStarState(NamedTuple):
    """Everything D* Lite keeps, as arrays the kernels mutate in place.

    Per padded vertex: ``known`` (the robot's map, padding included), ``g``,
    ``rhs``, ``in_u`` and the current key ``kk1, kk2`` of a vertex in ``U``. The
    heap of ``U``: entry keys ``heap_k1, heap_k2``, entry vertices ``heap_s`` and
    ``heap_size[0]`` entries. ``vertices`` holds ``s_start, s_goal, s_last`` and
    ``km[0]`` is ``km``. The grid: the 26 ``offsets`` as voxel steps and as flat
    ``steps``, their ``costs``, the ``strides`` ``(py·pz, pz)`` of the padded grid
    and the heuristic ``kind``; ``tol``, the ``rhs`` repair's tolerance (module
    docstring).
    """

    known: np.ndarray
    g: np.ndarray
    rhs: np.ndarray
    in_u: np.ndarray
    kk1: np.ndarray
    kk2: np.ndarray
    heap_k1: np.ndarray
    heap_k2: np.ndarray
    heap_s: np.ndarray
    heap_size: np.ndarray
    vertices: np.ndarray
    km: np.ndarray
    offsets: np.ndarray
    steps: np.ndarray
    costs: np.ndarray
    strides: np.ndarray
    kind: int
    penalty: np.ndarray
    rho: float = 0.0
    tol: float = 0.0


@numba.njit(cache=True)
def heap_capacity(voxels: int) -> int:
    """Entries of ``U``'s heap for a grid of ``voxels`` (unpadded) voxels: ``2n + 64``."""
    return 2 * voxels + 64


def vertex_arrays(n: int, zeros: Callable[..., np.ndarray] = np.zeros
                  ) -> tuple[np.ndarray, ...]:
    """The per-vertex arrays of :class:`DStarState` for ``n`` vertices, ``(known, g, rhs,
    in_u, kk1, kk2, penalty)``, zeroed by ``zeros(count, dtype)``, as views of two
    interleaved buffers: a vertex's ``g``, ``rhs`` and key share one half cache line,
    and its ``known``, ``in_u`` and ``penalty`` one 4-byte word. The kernels read a
    vertex's fields together, and with separate arrays a search whose memory is out
    of the caches paid a miss per array (docs/design.md, D* Lite)."""
    flags = zeros(4 * n, np.uint8).reshape(n, 4)
    values = zeros(4 * n, np.float64).reshape(n, 4)
    return (flags[:, 0].view(np.bool_), values[:, 0], values[:, 1], flags[:, 1].view(np.bool_),
            values[:, 2], values[:, 3], flags[:, 2])


def make_state(shape: tuple[int, int, int], offsets: np.ndarray, kind: int) -> DStarState:
    """A state for a grid of ``shape`` voxels (padding occupied, nothing else known);
    run :func:`initialize` on it before anything else."""
    px, py, pz = shape[0] + 2, shape[1] + 2, shape[2] + 2
    known, g, rhs, in_u, kk1, kk2, penalty = vertex_arrays(px * py * pz)
    padding = np.ones((px, py, pz), dtype=np.bool_)
    padding[1:-1, 1:-1, 1:-1] = False
    known[:] = padding.reshape(-1)
    capacity = heap_capacity(shape[0] * shape[1] * shape[2])
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    return DStarState(
        known=known, g=g, rhs=rhs, in_u=in_u, kk1=kk1, kk2=kk2,
        heap_k1=np.empty(capacity), heap_k2=np.empty(capacity),
        heap_s=np.empty(capacity, dtype=np.int64), heap_size=np.zeros(1, dtype=np.int64),
        vertices=np.zeros(3, dtype=np.int64), km=np.zeros(1),
        offsets=offsets, steps=(offsets[:, 0] * py + offsets[:, 1]) * pz + offsets[:, 2],
        costs=np.linalg.norm(offsets, axis=1), strides=np.array([py * pz, pz], dtype=np.int64),
        kind=int(kind), penalty=penalty,
    )


# --------------------------------------------------------------------- heap (U)
@numba.njit(cache=True, inline="always")
def _key_less(a1: float, a2: float, b1: float, b2: float) -> bool:
    # Keys compare lexicographically: [k1; k2] < [k1'; k2'].
    return a1 < b1 or (a1 == b1 and a2 < b2)


@numba.njit(cache=True)
def _sift_down(st: DStarState, size: int, i: int) -> None:
    # The entry at i moves down through a hole: each level copies the smaller child up
    # once and the entry is written where it stops, the places a swap at every level
    # would give (the same heap, a third of the writes).
    k1, k2, hs = st.heap_k1, st.heap_k2, st.heap_s
    a1, a2, s = k1[i], k2[i], hs[i]
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        if left + 1 < size and _key_less(k1[left + 1], k2[left + 1], k1[left], k2[left]):
            best = left + 1
        if not _key_less(k1[best], k2[best], a1, a2):
            break
        k1[i], k2[i], hs[i] = k1[best], k2[best], hs[best]
        i = best
    k1[i], k2[i], hs[i] = a1, a2, s


@numba.njit(cache=True, inline="always")
def _heap_pop(st: DStarState) -> None:
    size = st.heap_size[0] - 1
    st.heap_size[0] = size
    if size > 0:
        k1, k2, hs = st.heap_k1, st.heap_k2, st.heap_s
        k1[0], k2[0] = k1[size], k2[size]
        hs[0] = hs[size]
        _sift_down(st, size, 0)


@numba.njit(cache=True)
def _heap_compact(st: DStarState) -> None:
    # Keep one live entry per vertex of U, then heapify.
    kept = np.zeros(st.in_u.shape[0], dtype=np.bool_)
    size = 0
    for i in range(st.heap_size[0]):
        s = st.heap_s[i]
        if (st.in_u[s] and not kept[s] and st.heap_k1[i] == st.kk1[s]
                and st.heap_k2[i] == st.kk2[s]):
            kept[s] = True
            st.heap_k1[size], st.heap_k2[size], st.heap_s[size] = st.heap_k1[i], st.heap_k2[i], s
            size += 1
    st.heap_size[0] = size
    for i in range(size // 2 - 1, -1, -1):
        _sift_down(st, size, i)


@numba.njit(cache=True, inline="always")
def _heap_push(st: DStarState, k1: float, k2: float, s: int) -> None:
    if st.heap_size[0] == st.heap_s.shape[0]:
        _heap_compact(st)
    i = st.heap_size[0]
    h1, h2, hs = st.heap_k1, st.heap_k2, st.heap_s
    st.heap_size[0] = i + 1
    while i > 0:  # up through a hole, as _sift_down goes down
        up = (i - 1) // 2
        if not _key_less(k1, k2, h1[up], h2[up]):
            break
        h1[i], h2[i], hs[i] = h1[up], h2[up], hs[up]
        i = up
    h1[i], h2[i], hs[i] = k1, k2, s


@numba.njit(cache=True, inline="always")
def _drop_stale_top(st: DStarState) -> None:
    hs, h1, h2, in_u, kk1, kk2 = st.heap_s, st.heap_k1, st.heap_k2, st.in_u, st.kk1, st.kk2
    while st.heap_size[0] > 0:
        s = hs[0]
        if in_u[s] and h1[0] == kk1[s] and h2[0] == kk2[s]:
            return
        _heap_pop(st)


# ------------------------------------------------------------ D* Lite proper
# The heuristic is scaled by 1 - 1e-9. Where h(s_start, s) equals the true distance
# (octile h along any straight-line-free path, Euclidean h along an axis or a
# diagonal), a vertex s on the shortest path has k1(s) = k1(s_start) in exact
# arithmetic and the k2 tie-break must decide; in floating point, h summed one way
# and the path cost another can differ by an ulp, put k1(s) above k1(s_start) and
# stop ComputeShortestPath with a stale rhs(s_start). The scaled h is still a
# metric below the true distance, and its margin (1e-9 per voxel) is far above the
# rounding of sums of a few thousand steps.
_H_SCALE = 1.0 - 1e-9


@numba.njit(cache=True, inline="always")
def _xyz(st: DStarState, s: int) -> tuple[int, int, int]:
    # Coordinates of vertex s in the padded grid.
    row, col = st.strides[0], st.strides[1]
    return s // row, (s // col) % (row // col), s % col


@numba.njit(cache=True, inline="always")
def _h(st: DStarState, x: int, y: int, z: int, start: tuple[int, int, int]) -> float:
    # h(s_start, s) in voxels: Euclidean (kind 0) or 3D octile (kind 1), both metrics
    # below the true distance, as D* Lite needs. Taken from coordinates, not vertex
    # indices: integer division is the slow part.
    return _H_SCALE * _heuristic(x - start[0], y - start[1], z - start[2], st.kind)


@numba.njit(cache=True, inline="always")
def _best_successor(st: DStarState, s: int) -> tuple[int, float]:
    # (argmin, min) over s' in Succ(s) of c(s, s') + g(s'), the first in offset order
    # on ties; (-1, ∞) when every successor is infinitely far.
    best, best_value = -1, _INF
    steps, known, costs, g, penalty = st.steps, st.known, st.costs, st.g, st.penalty
    rho = st.rho
    for k in range(steps.shape[0]):
        sp = s + steps[k]
        if not known[sp]:
            value = costs[k] + g[sp] + rho * penalty[sp]
            if value < best_value:
                best, best_value = sp, value
    return best, best_value


@numba.njit(cache=True, inline="always")
def _update_vertex(st: DStarState, u: int, h_u: float) -> None:
    # UpdateVertex(u), given h_u = h(s_start, u).
    g, rhs, in_u = st.g, st.rhs, st.in_u
    if g[u] != rhs[u]:
        # CalculateKey(u) = [min(g, rhs) + h(s_start, u) + km; min(g, rhs)]
        m = min(g[u], rhs[u])
        k1 = m + h_u + st.km[0]
        kk1, kk2 = st.kk1, st.kk2
        if in_u[u] and kk1[u] == k1 and kk2[u] == m:
            return  # already in U with this key
        kk1[u], kk2[u] = k1, m
        in_u[u] = True  # U.Insert or U.Update
        _heap_push(st, k1, m, u)
    else:
        in_u[u] = False  # U.Remove (lazily)


@numba.njit(cache=True, inline="always")
def _update_predecessors(st: DStarState, u: int, g_u: float, lowered: bool,
                         start: tuple[int, int, int]) -> None:
    # The rhs repair of every s in Pred(u) other than s_goal with c(s, u) finite, after
    # g(u) or the cost of entering u changed; ``g_u`` is what u offers its predecessors
    # on top of the step length, g(u) + rho·penalty(u). ``lowered``: the offer fell to
    # g_u, so rhs(s) = min(rhs(s), c(s, u) + g(u)). Otherwise u no longer offers g_u (it
    # rose, or u became occupied): an s whose rhs came through u recomputes it from its
    # successors. Both tests allow the state's ``tol`` (module docstring).
    # UpdateVertex(s) runs when rhs(s) changed or may have.
    x, y, z = _xyz(st, u)
    s_goal = st.vertices[GOAL]
    # The arrays are taken out of the state once: each access through it costs.
    steps, known, costs, rhs, offsets = st.steps, st.known, st.costs, st.rhs, st.offsets
    tol = st.tol
    for k in range(steps.shape[0]):
        s = u + steps[k]
        if known[s] or s == s_goal:
            continue  # c(s, u) = ∞ (rhs(s) stays), or rhs(s_goal) = 0 for good
        via = costs[k] + g_u
        if lowered:
            if not via < rhs[s] - tol:
                continue
            rhs[s] = via
        else:
            if rhs[s] < via - tol or rhs[s] > via + tol:
                continue
            rhs[s] = _best_successor(st, s)[1]
        _update_vertex(st, s, _h(st, x + offsets[k, 0], y + offsets[k, 1],
                                 z + offsets[k, 2], start))


@numba.njit(cache=True, inline="always")
def _empty_queue(st: DStarState, s_start: int, s_goal: int) -> None:
    # U = ∅, km = 0, s_start, s_goal and s_last = s_start.
    st.in_u[:] = False
    st.heap_size[0] = 0
    st.km[0] = 0.0
    st.vertices[START], st.vertices[GOAL], st.vertices[LAST] = s_start, s_goal, s_start


@numba.njit(cache=True)
def initialize(st: DStarState, s_start: int, s_goal: int) -> None:
    """Initialize(): U = ∅, g = rhs = ∞, rhs(s_goal) = 0, U.Insert(s_goal, CalculateKey);
    ``km = 0`` and ``s_last = s_start``."""
    st.g[:] = _INF
    st.rhs[:] = _INF
    _empty_queue(st, s_start, s_goal)
    st.rhs[s_goal] = 0.0
    x, y, z = _xyz(st, s_goal)
    _update_vertex(st, s_goal, _h(st, x, y, z, _xyz(st, s_start)))


@numba.njit(cache=True)
def initialize_settled(st: DStarState, s_start: int, s_goal: int, distances: np.ndarray) -> None:
    """The state Initialize() and a ComputeShortestPath() run to exhaustion leave, from
    ``distances``, every padded vertex's exact distance to ``s_goal`` on the known map
    (a Dijkstra's; ∞ for the padding, known occupied and cut-off voxels): ``g = rhs =
    distances`` (every vertex locally consistent), ``U = ∅``, ``km = 0``, ``s_last =
    s_start``."""
    st.g[:] = distances
    st.rhs[:] = distances
    _empty_queue(st, s_start, s_goal)


@numba.njit(cache=True)
def initialize_open(st: DStarState, s_start: int, s_goal: int) -> None:
    """The state Initialize() and a ComputeShortestPath() run to exhaustion leave when
    nothing but the padding is known occupied, in closed form: ``known`` the padding
    alone, no penalties, ``g = rhs =`` the octile distance to ``s_goal`` (the exact
    path cost in an empty box of the 26-connected grid), ∞ on the padding, ``U = ∅``,
    ``km = 0``, ``s_last = s_start``. Voxels known occupied are then given to
    :func:`update_changed_vertices`; the values are consistent only up to rounding,
    so the state's ``tol`` must be above it (module docstring).

    One pass over the vertices writes all their fields (a vertex's share one record,
    :func:`vertex_arrays`): a pass per field took 2.4 ms on a 100 × 100 × 20-voxel
    grid, most of a first decision there, the one pass 0.7 ms."""
    row, col = st.strides[0], st.strides[1]
    px, py, pz = st.g.shape[0] // row, row // col, col
    gx, gy, gz = _xyz(st, s_goal)
    known, g, rhs, in_u, penalty = st.known, st.g, st.rhs, st.in_u, st.penalty
    for i in range(px):
        for j in range(py):
            base = i * row + j * col
            padding = i == 0 or i == px - 1 or j == 0 or j == py - 1
            for k in range(pz):
                v = base + k
                edge = padding or k == 0 or k == pz - 1
                value = _INF if edge else _heuristic(i - gx, j - gy, k - gz, 1)
                known[v] = edge
                g[v] = value
                rhs[v] = value
                in_u[v] = False
                penalty[v] = 0
    st.heap_size[0] = 0
    st.km[0] = 0.0
    st.vertices[START], st.vertices[GOAL], st.vertices[LAST] = s_start, s_goal, s_start


@numba.njit(cache=True, inline="always")
def _unsettled(top1: float, top2: float, g_t: float, rhs_t: float, h_t: float,
               km: float) -> bool:
    # The stop test's failure at a target t with h_t = h(s_start, t): U.TopKey() <
    # CalculateKey(t) or rhs(t) > g(t). Scalars, not the state: a helper taking the
    # whole state cost 0.15 µs a call (numba passes its arrays), 4 µs for 27 targets.
    m_t = min(g_t, rhs_t)
    return _key_less(top1, top2, m_t + h_t + km, m_t) or rhs_t > g_t


_AT_START = np.zeros((1, 3), dtype=np.int64)
NEVER = np.full(1, np.inf)
"""``give_up`` of :func:`compute_shortest_path_to` for one target that never gives up."""


@numba.njit(cache=True)
def compute_shortest_path(st: DStarState) -> int:
    """ComputeShortestPath(); returns the number of vertices expanded (g changed)."""
    return compute_shortest_path_to(st, _AT_START, False, NEVER)


@numba.njit(cache=True)
def compute_shortest_path_to(st: DStarState, offsets: np.ndarray, rekey_in_place: bool,
                             give_up: np.ndarray) -> int:
    """ComputeShortestPath() with its stop test required of every target vertex
    instead of ``s_start`` alone; returns the vertices expanded. The targets are
    given by their ``(m, 3)`` voxel ``offsets`` from ``s_start`` (``[[0, 0, 0]]`` is
    ``s_start``), which gives their heuristics without dividing vertex indices.

    At the stop every target ``t`` has ``rhs(t) ≤ g(t)`` and ``CalculateKey(t) ≤
    U.TopKey()``, so ``rhs(t)`` is its exact distance to ``s_goal`` on the known map
    (the keys of the vertices U still holds are lower bounds of the costs of the
    paths through them). With ``offsets = [[0, 0, 0]]`` this is the paper's procedure.

    ``give_up[i]`` (∞: never): target ``i`` no longer keeps the search going once the
    first component of ``U.TopKey()`` exceeds it. If its stop test still fails there,
    its ``rhs`` is not certain, but its distance ``d`` to ``s_goal`` is bounded below:
    ``d + h(s_start, t) + km ≥ U.TopKey()₁``, because every vertex whose key with its
    true distance lies below ``U.TopKey()`` is already locally consistent with that
    distance (LPA*'s invariant; with ``km`` the keys in ``U`` are lower bounds, which
    only lowers the bound). The caller can then stop as soon as the bound tells it
    what it needs (the generalist's decision: docs/design.md, the decision rule).

    ``rekey_in_place``: a top entry whose key has grown since it was pushed (``km``
    grew as the robot moved) takes its new key where it is and sinks, instead of
    being popped and pushed again (U.Update either way, half the heap work of the
    re-keys that make most of a moving robot's heap operations). The heap then
    differs, so vertices of equal keys may come out in another order: the stop test
    and the values it guarantees at the targets are the same, but which other
    vertices are settled at the stop may differ. :func:`compute_shortest_path` (the
    planner's, whose path is read from ``g`` beyond the start) keeps the paper's
    order.
    """
    g, rhs = st.g, st.rhs
    s_start = st.vertices[START]
    start = _xyz(st, s_start)
    row, col = st.strides[0], st.strides[1]
    n_targets = offsets.shape[0]
    targets = np.empty(n_targets, dtype=np.int64)
    h_targets = np.empty(n_targets)
    for i in range(n_targets):
        dx, dy, dz = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        targets[i] = s_start + dx * row + dy * col + dz
        h_targets[i] = _h(st, start[0] + dx, start[1] + dy, start[2] + dz, start)
    km = st.km[0]  # no map change or move while the search runs
    blocking = 0  # the target that kept the loop going last; it is tested first
    expanded = 0
    while True:
        _drop_stale_top(st)
        if st.heap_size[0] > 0:
            top1, top2 = st.heap_k1[0], st.heap_k2[0]
        else:
            top1, top2 = _INF, _INF
        # The loop test for each target t (_unsettled), the blocking one first.
        unsettled = False
        for c in range(n_targets):
            i = blocking + c
            if i >= n_targets:
                i -= n_targets
            t = targets[i]
            if (_unsettled(top1, top2, g[t], rhs[t], h_targets[i], km)
                    and not top1 > give_up[i]):
                blocking, unsettled = i, True
                break
        if not unsettled:
            break
        if st.heap_size[0] == 0:
            break  # unreachable with a consistent U; guards against an endless loop
        u = st.heap_s[0]
        x, y, z = _xyz(st, u)
        h_u = _h(st, x, y, z, start)
        m = min(g[u], rhs[u])
        new1 = m + h_u + km
        if _key_less(top1, top2, new1, m):
            # k_old < k_new: U.Update(u, k_new)
            st.kk1[u], st.kk2[u] = new1, m
            if rekey_in_place:
                st.heap_k1[0], st.heap_k2[0] = new1, m
                _sift_down(st, st.heap_size[0], 0)
            else:
                _heap_pop(st)
                _heap_push(st, new1, m, u)
            continue
        _heap_pop(st)
        st.in_u[u] = False  # popped; the branches below re-insert it when needed
        expanded += 1
        if g[u] > rhs[u]:
            # Overconsistent: g(u) = rhs(u), then relax every predecessor.
            g[u] = rhs[u]
            _update_predecessors(st, u, g[u] + st.rho * st.penalty[u], True, start)
        else:
            # Underconsistent: g(u) = ∞; every s in Pred(u) ∪ {u} whose rhs came
            # through u recomputes it from its successors.
            g_old = g[u]
            g[u] = _INF
            if not st.known[u]:
                _update_predecessors(st, u, g_old + st.rho * st.penalty[u], False, start)
            # s = u: rhs(u) never equals c(u, u) + g_old = g_old here (g_old < rhs(u)).
            _update_vertex(st, u, h_u)
    return expanded


@numba.njit(cache=True)
def settled_targets(st: DStarState, offsets: np.ndarray, settled: np.ndarray) -> float:
    """Which targets (``(m, 3)`` voxel ``offsets`` from ``s_start``, as in
    :func:`compute_shortest_path_to`) pass the stop test now, into ``settled``: their
    ``rhs`` is exact. Returns the first component of ``U.TopKey()`` (∞ when ``U`` is
    empty), which bounds the others' distances below (``give_up`` there)."""
    _drop_stale_top(st)
    top1, top2 = (st.heap_k1[0], st.heap_k2[0]) if st.heap_size[0] > 0 else (_INF, _INF)
    g, rhs, km = st.g, st.rhs, st.km[0]
    s_start = st.vertices[START]
    start = _xyz(st, s_start)
    row, col = st.strides[0], st.strides[1]
    for i in range(offsets.shape[0]):
        dx, dy, dz = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        t = s_start + dx * row + dy * col + dz
        h_t = _h(st, start[0] + dx, start[1] + dy, start[2] + dz, start)
        settled[i] = not _unsettled(top1, top2, g[t], rhs[t], h_t, km)
    return top1


@numba.njit(cache=True)
def update_changed_vertices(st: DStarState, cells: np.ndarray) -> int:
    """The map-change block of Main() for ``(k, 3)`` voxels (unpadded) sensed occupied.

    If any is not known yet: ``km = km + h(s_last, s_start)`` and ``s_last =
    s_start``, then, for all directed edges with changed costs, the vertices are
    updated. Every edge touching a newly occupied ``v`` goes from its step cost to ∞
    in both directions: a free neighbour ``u`` whose ``rhs`` came through ``v``
    recomputes it, and ``rhs(v)`` becomes ∞.

    Returns the number of voxels not known before.
    """
    row, col = st.strides[0], st.strides[1]
    new = np.empty(cells.shape[0], dtype=np.int64)
    candidates = 0
    for i in range(cells.shape[0]):
        v = (cells[i, 0] + 1) * row + (cells[i, 1] + 1) * col + cells[i, 2] + 1
        if not st.known[v]:
            new[candidates] = v
            candidates += 1
    if candidates == 0:
        return 0
    s_start = st.vertices[START]
    start = _xyz(st, s_start)
    x, y, z = _xyz(st, st.vertices[LAST])
    st.km[0] += _h(st, x, y, z, start)
    st.vertices[LAST] = s_start
    learned = 0
    for i in range(candidates):
        v = new[i]
        if st.known[v]:
            continue  # listed twice
        st.known[v] = True
        learned += 1
        g_v = st.g[v]
        # c_old = c(u, v) < c(u, v) = ∞: "else if (rhs(u) = c_old + g(v))". With
        # g(v) = ∞ the test holds only for rhs(u) = ∞, which stays ∞.
        if g_v < _INF:
            _update_predecessors(st, v, g_v + st.rho * st.penalty[v], False, start)
        if v != st.vertices[GOAL]:
            st.rhs[v] = _INF
        x, y, z = _xyz(st, v)
        _update_vertex(st, v, _h(st, x, y, z, start))
    return learned


@numba.njit(cache=True)
def update_penalties(st: DStarState, cells: np.ndarray, penalties: np.ndarray) -> int:
    """Map changes that make entering free or unknown vertices dearer or cheaper: vertex
    ``cells[i]`` (flat, padded) gets ``penalty = penalties[i]`` (``c(u, v) = |u − v| +
    rho·penalty[v]`` for every ``u``). As in :func:`update_changed_vertices`, ``km =
    km + h(s_last, s_start)`` and ``s_last = s_start`` if anything changed, then every
    predecessor of a vertex whose cost rose and whose ``rhs`` came through it
    recomputes its ``rhs``, and where it fell takes the cheaper offer. Returns the
    vertices whose penalty changed."""
    s_start = st.vertices[START]
    start = _xyz(st, s_start)
    changed = 0
    for i in range(cells.shape[0]):
        v = cells[i]
        old, new = st.penalty[v], penalties[i]
        if old == new or st.known[v]:
            continue
        if changed == 0:
            x, y, z = _xyz(st, st.vertices[LAST])
            st.km[0] += _h(st, x, y, z, start)
            st.vertices[LAST] = s_start
        changed += 1
        st.penalty[v] = new
        if st.g[v] < _INF:
            _update_predecessors(st, v, st.g[v] + st.rho * (new if new < old else old),
                                 new < old, start)
    return changed


@numba.njit(cache=True)
def move_start(st: DStarState, s_start: int) -> None:
    """Move ``s_start`` and, as Main() does before a search, ``km = km + h(s_last,
    s_start)`` and ``s_last = s_start``: the keys already in ``U`` stay lower bounds of
    the new ones, so a search may run after any move, not only after a map change."""
    st.vertices[START] = s_start
    start = _xyz(st, s_start)
    x, y, z = _xyz(st, st.vertices[LAST])
    st.km[0] += _h(st, x, y, z, start)
    st.vertices[LAST] = s_start


@numba.njit(cache=True)
def replan(st: DStarState, cells: np.ndarray) -> tuple[int, int]:
    """:func:`update_changed_vertices` then :func:`compute_shortest_path`, in one call
    from Python: ``(voxels not known before, vertices expanded)``."""
    learned = update_changed_vertices(st, cells)
    return learned, compute_shortest_path(st)


@numba.njit(cache=True, parallel=True)
def replan_in_parallel_loop(st: DStarState, cells: np.ndarray, out: np.ndarray) -> None:
    """:func:`replan` as the body of a one-pass parallel loop, its counts written to
    ``out[0], out[1]``; the caller holds numba at one thread (there is nothing to share
    out). numba compiles the search about twice as fast there: a first search on a
    100 × 100 × 20 grid with 20,154 occupied voxels took 26 ms instead of 47-50 ms, the
    same 23,110 vertices expanded, and a serial ``njit`` wrapper was as slow as the
    direct call. We have not pinned the cause down in numba's code generation (it is
    not the arrays' aliasing: numba finds they may alias, and marks none)."""
    for _ in numba.prange(1):
        learned, expanded = replan(st, cells)
        out[0], out[1] = learned, expanded


@numba.njit(cache=True)
def next_vertex(st: DStarState) -> int:
    """``argmin_{s'} c(s_start, s') + g(s')``, the first in offset order on ties;
    -1 when every successor is infinitely far."""
    return _best_successor(st, st.vertices[START])[0]
