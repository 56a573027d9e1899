"""Numba kernels of D* Lite (optimised version, Koenig & Likhachev 2002, Fig. 4).

The procedures keep the paper's names and notation so the code can be read
against the pseudocode: ``g``, ``rhs``, ``km``, the priority queue ``U``,
``s_start``, ``s_goal``, ``CalculateKey``, ``UpdateVertex``,
``ComputeShortestPath``. The search runs backwards, from ``s_goal`` towards
``s_start``, on the 26-connected grid with step costs 1, √2, √3; ``kind``
selects the heuristic as :data:`quadnav.planners.astar.HEURISTICS` does.

Vertices are flat C-order voxel indices. An edge ``(u, v)`` costs the step length
when both ends are free in the *known* map and ∞ otherwise, so a known occupied
voxel is a vertex whose every edge is infinite (its ``rhs`` is ∞).

``U`` is a binary heap with lazy deletion: ``in_u[s]`` says whether ``s`` is in
``U`` and ``kk1[s], kk2[s]`` hold its current key; a heap entry whose key differs
from the vertex's current key, or whose vertex is not in ``U``, is stale and is
dropped when it reaches the top. ``U.Update`` pushes a fresh entry and
``U.Remove`` only clears ``in_u``. When the heap array is full it is compacted to
one entry per vertex of ``U`` (at most ``n``, and the capacity is ``2n + 64``).

Two departures from the letter of the pseudocode. The heuristic is scaled by
``1 - 1e-9`` (see ``_H_SCALE``) so that rounding cannot break its exact ties. And
``UpdateVertex(s)`` of a neighbour runs only when ``rhs(s)`` changed: otherwise
``s`` stays consistent, or stays in ``U`` with a key computed under an older
``km`` and ``s_start``, which is a lower bound of its current key (triangle
inequality of ``h``) and is refreshed by the ``k_old < k_new`` test when it
reaches the top, as in the paper. Skipping saves a key computation and a heap
push per neighbour.

The heap state is ``(hk1, hk2, hn, hsize)``: entry keys, entry vertices and a
one-element array holding the number of entries, all mutated in place.
"""

from __future__ import annotations

import numba
import numpy as np

from quadnav.planners.astar import _heuristic

__all__ = [
    "argmin_successor",
    "compute_shortest_path",
    "heap_capacity",
    "initialize",
    "update_changed_vertices",
]

_INF = np.inf


def heap_capacity(n: int) -> int:
    """Size of the heap arrays for a grid of ``n`` voxels."""
    return 2 * n + 64


# --------------------------------------------------------------------- heap (U)
@numba.njit(cache=True, inline="always")
def _key_less(a1: float, a2: float, b1: float, b2: float) -> bool:
    # Keys compare lexicographically: [k1; k2] < [k1'; k2'].
    return a1 < b1 or (a1 == b1 and a2 < b2)


@numba.njit(cache=True, inline="always")
def _swap(hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, a: int, b: int) -> None:
    hk1[a], hk1[b] = hk1[b], hk1[a]
    hk2[a], hk2[b] = hk2[b], hk2[a]
    hn[a], hn[b] = hn[b], hn[a]


@numba.njit(cache=True)
def _sift_down(hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, size: int, i: int) -> None:
    while True:
        left = 2 * i + 1
        if left >= size:
            return
        best = left
        if left + 1 < size and _key_less(hk1[left + 1], hk2[left + 1], hk1[left], hk2[left]):
            best = left + 1
        if not _key_less(hk1[best], hk2[best], hk1[i], hk2[i]):
            return
        _swap(hk1, hk2, hn, i, best)
        i = best


@numba.njit(cache=True)
def _heap_pop(hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray) -> None:
    size = hsize[0] - 1
    hsize[0] = size
    if size > 0:
        hk1[0], hk2[0], hn[0] = hk1[size], hk2[size], hn[size]
        _sift_down(hk1, hk2, hn, size, 0)


@numba.njit(cache=True)
def _heap_compact(
    hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray,
    in_u: np.ndarray, kk1: np.ndarray, kk2: np.ndarray,
) -> None:
    # Keep one live entry per vertex of U, then heapify.
    kept = np.zeros(in_u.shape[0], dtype=np.bool_)
    size = 0
    for i in range(hsize[0]):
        s = hn[i]
        if in_u[s] and not kept[s] and hk1[i] == kk1[s] and hk2[i] == kk2[s]:
            kept[s] = True
            hk1[size], hk2[size], hn[size] = hk1[i], hk2[i], s
            size += 1
    hsize[0] = size
    for i in range(size // 2 - 1, -1, -1):
        _sift_down(hk1, hk2, hn, size, i)


@numba.njit(cache=True)
def _heap_push(
    hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray,
    in_u: np.ndarray, kk1: np.ndarray, kk2: np.ndarray, k1: float, k2: float, s: int,
) -> None:
    if hsize[0] == hn.shape[0]:
        _heap_compact(hk1, hk2, hn, hsize, in_u, kk1, kk2)
    i = hsize[0]
    hk1[i], hk2[i], hn[i] = k1, k2, s
    hsize[0] = i + 1
    while i > 0:
        up = (i - 1) // 2
        if not _key_less(hk1[i], hk2[i], hk1[up], hk2[up]):
            break
        _swap(hk1, hk2, hn, i, up)
        i = up


@numba.njit(cache=True)
def _drop_stale_top(
    hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray,
    in_u: np.ndarray, kk1: np.ndarray, kk2: np.ndarray,
) -> None:
    while hsize[0] > 0:
        s = hn[0]
        if in_u[s] and hk1[0] == kk1[s] and hk2[0] == kk2[s]:
            return
        _heap_pop(hk1, hk2, hn, hsize)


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
def _h(x: int, y: int, z: int, sx: int, sy: int, sz: int, kind: int) -> float:
    # h(s_start, s) in voxels: Euclidean (kind 0) or 3D octile (kind 1), both metrics
    # below the true distance, as D* Lite needs. Taken from coordinates, not flat
    # indices: integer division is the slow part.
    return _H_SCALE * _heuristic(x - sx, y - sy, z - sz, kind)


@numba.njit(cache=True)
def _min_succ(
    s: int, occ: np.ndarray, g: np.ndarray, shape: np.ndarray,
    offsets: np.ndarray, costs: np.ndarray,
) -> float:
    # min over s' in Succ(s) of c(s, s') + g(s'); ∞ if s itself is known occupied.
    if occ[s]:
        return _INF
    nx, ny, nz = shape[0], shape[1], shape[2]
    x, y, z = s // (ny * nz), (s // nz) % ny, s % nz
    best = _INF
    for k in range(offsets.shape[0]):
        ax, ay, az = x + offsets[k, 0], y + offsets[k, 1], z + offsets[k, 2]
        if ax < 0 or ay < 0 or az < 0 or ax >= nx or ay >= ny or az >= nz:
            continue
        sp = (ax * ny + ay) * nz + az
        if not occ[sp]:
            value = costs[k] + g[sp]
            if value < best:
                best = value
    return best


@numba.njit(cache=True)
def _update_vertex(
    u: int, h_u: float, g: np.ndarray, rhs: np.ndarray, in_u: np.ndarray, kk1: np.ndarray,
    kk2: np.ndarray, hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray,
    km: float,
) -> None:
    # UpdateVertex(u), given h_u = h(s_start, u).
    if g[u] != rhs[u]:
        # CalculateKey(u) = [min(g, rhs) + h(s_start, u) + km; min(g, rhs)]
        m = min(g[u], rhs[u])
        k1 = m + h_u + km
        if in_u[u] and kk1[u] == k1 and kk2[u] == m:
            return  # already in U with this key
        kk1[u], kk2[u] = k1, m
        in_u[u] = True  # U.Insert or U.Update
        _heap_push(hk1, hk2, hn, hsize, in_u, kk1, kk2, k1, m, u)
    else:
        in_u[u] = False  # U.Remove (lazily)


@numba.njit(cache=True)
def initialize(
    g: np.ndarray, rhs: np.ndarray, in_u: np.ndarray, kk1: np.ndarray, kk2: np.ndarray,
    hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray,
    s_start: int, s_goal: int, shape: np.ndarray, kind: int,
) -> None:
    """Initialize(): U = ∅, g = rhs = ∞, rhs(s_goal) = 0, U.Insert(s_goal, CalculateKey)."""
    g[:] = _INF
    rhs[:] = _INF
    in_u[:] = False
    hsize[0] = 0
    rhs[s_goal] = 0.0
    ny, nz = shape[1], shape[2]
    h_goal = _h(s_goal // (ny * nz), (s_goal // nz) % ny, s_goal % nz,
                s_start // (ny * nz), (s_start // nz) % ny, s_start % nz, kind)
    _update_vertex(s_goal, h_goal, g, rhs, in_u, kk1, kk2, hk1, hk2, hn, hsize, 0.0)


@numba.njit(cache=True)
def compute_shortest_path(
    occ: np.ndarray, g: np.ndarray, rhs: np.ndarray, in_u: np.ndarray, kk1: np.ndarray,
    kk2: np.ndarray, hk1: np.ndarray, hk2: np.ndarray, hn: np.ndarray, hsize: np.ndarray,
    s_start: int, s_goal: int, km: float, shape: np.ndarray,
    offsets: np.ndarray, costs: np.ndarray, kind: int,
) -> int:
    """ComputeShortestPath(); returns the number of vertices expanded (g changed)."""
    nx, ny, nz = shape[0], shape[1], shape[2]
    sx, sy, sz = s_start // (ny * nz), (s_start // nz) % ny, s_start % nz
    expanded = 0
    n_off = offsets.shape[0]
    while True:
        _drop_stale_top(hk1, hk2, hn, hsize, in_u, kk1, kk2)
        if hsize[0] > 0:
            top1, top2 = hk1[0], hk2[0]
        else:
            top1, top2 = _INF, _INF
        m = min(g[s_start], rhs[s_start])
        if not (_key_less(top1, top2, m + km, m) or rhs[s_start] > g[s_start]):
            break
        if hsize[0] == 0:
            break  # unreachable with a consistent U; guards against an endless loop
        u = hn[0]
        _heap_pop(hk1, hk2, hn, hsize)
        in_u[u] = False  # popped; the branches below re-insert it when needed
        x, y, z = u // (ny * nz), (u // nz) % ny, u % nz
        h_u = _h(x, y, z, sx, sy, sz, kind)
        m = min(g[u], rhs[u])
        new1 = m + h_u + km
        if _key_less(top1, top2, new1, m):
            # k_old < k_new: U.Update(u, k_new)
            kk1[u], kk2[u] = new1, m
            in_u[u] = True
            _heap_push(hk1, hk2, hn, hsize, in_u, kk1, kk2, new1, m, u)
            continue
        if g[u] > rhs[u]:
            # Overconsistent: g(u) = rhs(u), then relax every predecessor.
            g[u] = rhs[u]
            expanded += 1
            for k in range(n_off):
                ax, ay, az = x + offsets[k, 0], y + offsets[k, 1], z + offsets[k, 2]
                if ax < 0 or ay < 0 or az < 0 or ax >= nx or ay >= ny or az >= nz:
                    continue
                s = (ax * ny + ay) * nz + az
                if occ[s]:
                    continue  # c(s, u) = ∞: rhs(s) stays ∞
                if s != s_goal:
                    value = costs[k] + g[u]
                    if value < rhs[s]:
                        rhs[s] = value
                        _update_vertex(s, _h(ax, ay, az, sx, sy, sz, kind), g, rhs, in_u,
                                       kk1, kk2, hk1, hk2, hn, hsize, km)
        else:
            # Underconsistent: g(u) = ∞; every s in Pred(u) ∪ {u} whose rhs came
            # through u recomputes it from its successors.
            g_old = g[u]
            g[u] = _INF
            expanded += 1
            if not occ[u]:
                for k in range(n_off):
                    ax, ay, az = x + offsets[k, 0], y + offsets[k, 1], z + offsets[k, 2]
                    if ax < 0 or ay < 0 or az < 0 or ax >= nx or ay >= ny or az >= nz:
                        continue
                    s = (ax * ny + ay) * nz + az
                    if occ[s]:
                        continue
                    if s != s_goal and rhs[s] == costs[k] + g_old:
                        rhs[s] = _min_succ(s, occ, g, shape, offsets, costs)
                        _update_vertex(s, _h(ax, ay, az, sx, sy, sz, kind), g, rhs, in_u,
                                       kk1, kk2, hk1, hk2, hn, hsize, km)
            # s = u: rhs(u) never equals c(u, u) + g_old = g_old here (g_old < rhs(u)).
            _update_vertex(u, h_u, g, rhs, in_u, kk1, kk2, hk1, hk2, hn, hsize, km)
    return expanded


@numba.njit(cache=True)
def update_changed_vertices(
    cells: np.ndarray, occ: np.ndarray, g: np.ndarray, rhs: np.ndarray,
    in_u: np.ndarray, kk1: np.ndarray, kk2: np.ndarray, hk1: np.ndarray, hk2: np.ndarray,
    hn: np.ndarray, hsize: np.ndarray, s_start: int, s_last: int, s_goal: int, km: float,
    shape: np.ndarray, offsets: np.ndarray, costs: np.ndarray, kind: int,
) -> tuple[int, float]:
    """The map-change block of Main() for ``(k, 3)`` voxels sensed occupied.

    If any is not known yet: ``km = km + h(s_last, s_start)`` (the caller sets
    ``s_last = s_start``), then, for all directed edges with changed costs, the
    vertices are updated. Every edge touching a newly occupied ``v`` goes from its
    step cost to ∞ in both directions: a free neighbour ``u`` whose ``rhs`` came
    through ``v`` recomputes it, and ``rhs(v)`` becomes ∞.

    Returns ``(number of voxels not known before, km)``.
    """
    nx, ny, nz = shape[0], shape[1], shape[2]
    new = np.empty(cells.shape[0], dtype=np.int64)
    candidates = 0
    for i in range(cells.shape[0]):
        v = (cells[i, 0] * ny + cells[i, 1]) * nz + cells[i, 2]
        if not occ[v]:
            new[candidates] = v
            candidates += 1
    if candidates == 0:
        return 0, km
    sx, sy, sz = s_start // (ny * nz), (s_start // nz) % ny, s_start % nz
    km += _h(s_last // (ny * nz), (s_last // nz) % ny, s_last % nz, sx, sy, sz, kind)
    learned = 0
    for i in range(candidates):
        v = new[i]
        if occ[v]:
            continue  # listed twice
        occ[v] = True
        learned += 1
        g_v = g[v]
        x, y, z = v // (ny * nz), (v // nz) % ny, v % nz
        for k in range(offsets.shape[0]):
            ax, ay, az = x + offsets[k, 0], y + offsets[k, 1], z + offsets[k, 2]
            if ax < 0 or ay < 0 or az < 0 or ax >= nx or ay >= ny or az >= nz:
                continue
            u = (ax * ny + ay) * nz + az
            if occ[u]:
                continue  # c(u, v) was already ∞
            # c_old = costs[k] < c(u, v) = ∞: "else if (rhs(u) = c_old + g(v))". With
            # g(v) = ∞ the test holds only for rhs(u) = ∞, which stays ∞.
            if u != s_goal and g_v < _INF and rhs[u] == costs[k] + g_v:
                rhs[u] = _min_succ(u, occ, g, shape, offsets, costs)
                _update_vertex(u, _h(ax, ay, az, sx, sy, sz, kind), g, rhs, in_u, kk1, kk2,
                               hk1, hk2, hn, hsize, km)
        if v != s_goal:
            rhs[v] = _INF
        _update_vertex(v, _h(x, y, z, sx, sy, sz, kind), g, rhs, in_u, kk1, kk2, hk1, hk2,
                       hn, hsize, km)
    return learned, km


@numba.njit(cache=True)
def argmin_successor(
    s: int, occ: np.ndarray, g: np.ndarray, shape: np.ndarray,
    offsets: np.ndarray, costs: np.ndarray,
) -> int:
    """argmin over s' in Succ(s) of c(s, s') + g(s'), first in offset order on ties;
    -1 when every successor is infinitely far."""
    nx, ny, nz = shape[0], shape[1], shape[2]
    x, y, z = s // (ny * nz), (s // nz) % ny, s % nz
    best, best_value = -1, _INF
    for k in range(offsets.shape[0]):
        ax, ay, az = x + offsets[k, 0], y + offsets[k, 1], z + offsets[k, 2]
        if ax < 0 or ay < 0 or az < 0 or ax >= nx or ay >= ny or az >= nz:
            continue
        sp = (ax * ny + ay) * nz + az
        if not occ[sp]:
            value = costs[k] + g[sp]
            if value < best_value:
                best, best_value = sp, value
    return best
