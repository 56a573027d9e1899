"""What a drone with the paper's 14 rays can know, kept per robot, in numba kernels.

The generalist's observation (``docs/design.md``, perception and memory) is built
only from what the robot has sensed: a **belief map** of the voxels its rays
have crossed (unknown, free, occupied), the **visit count** of each voxel, the
14 current ray readings and the goal's relative direction and distance. The true
occupancy is read only by the sensor itself (marching the 14 rays, as
:func:`quadnav.sensing.ray_table` defines them) and by the move rule.

Each robot owns one row of a ``uint8`` buffer, one byte per voxel of its world:
bits 0–1 hold the belief (:data:`UNKNOWN`, :data:`FREE`, :data:`OCCUPIED`),
bits 2–7 the visit count (saturating at 63). A second row counts, per block of
3 × 3 × 3 voxels, how many are known free, known occupied and visited (kept up to
date as voxels become known, so the coarse window costs 147 reads). A third keeps
the 14 rays' last readings, where newly occupied voxels can appear (the belief
plan reads them rather than marching the rays again).

Observation layout (:data:`OBS_SIZE` = 953 float32):

========  =====  =====================================================
offset    size   content
========  =====  =====================================================
0         245    belief in the egocentric window (7 × 7 × 5 voxels around
                 the robot, x-major): +1 free, −1 occupied or outside the
                 grid, 0 unknown
245       245    visit count in the same window, ``min(visits, 7) / 7``
490       14     ray clearances ``r / (R + 1)``, 1 when nothing is in range
504       3      unit vector towards the goal
507       3      ``clip((goal − position) / 10, −1, 1)``
510       1      ``d / (d + 10)``, ``d`` the distance to the goal in voxels
511       1      visits of the current voxel, ``min(visits, 16) / 16``
512       441    the coarse window: the 7 × 7 × 3 blocks around the robot's
                 block (the world cut into blocks of 3 × 3 × 3 voxels), per
                 block the share of its voxels known free, known occupied (or
                 outside the grid) and visited: three 147-number channels
========  =====  =====================================================

The move rule (next voxel, collision, goal, reward) is the shared one,
:func:`quadnav.navigation.rules.transition`, applied by :func:`move`; the tests
hold it step for step against the rule of ``NavigationTask``.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from quadnav.grid import ACTIONS, action_set
from quadnav.navigation import PAPER_COLLISION_REWARD, PAPER_GOAL_REWARD
from quadnav.navigation.rules import goal_distance, transition
from quadnav.sensing import RAY_DIRECTIONS

__all__ = [
    "BELIEF_OF_MOVE",
    "BLOCK",
    "COARSE",
    "FINE_SIZE",
    "FREE",
    "MOVES",
    "NUM_ACTIONS",
    "OBS_SIZE",
    "OCCUPIED",
    "OWN_VISITS",
    "UNKNOWN",
    "VISIT_OF_MOVE",
    "WINDOW",
    "BatchState",
    "PoolArrays",
    "batch_chunks",
    "move",
    "steps_inside",
]

UNKNOWN, FREE, OCCUPIED = 0, 1, 2
WINDOW = (7, 7, 5)
"""The egocentric window of the belief map, voxels per axis (odd: the robot at its centre)."""
_CELLS = WINDOW[0] * WINDOW[1] * WINDOW[2]
COARSE = (7, 7, 3)
"""The coarse window, in blocks of :data:`BLOCK` voxels (odd: the robot's block at its centre)."""
BLOCK = 3
_BLOCKS = COARSE[0] * COARSE[1] * COARSE[2]
FINE_SIZE = 2 * _CELLS + 14 + 3 + 3 + 1 + 1
"""Length of the fine part (window, rays, goal) of the observation."""
OWN_VISITS = FINE_SIZE - 1
"""Index of the visits of the robot's own voxel in the observation, ``min(visits, 16) / 16``."""
OBS_SIZE = FINE_SIZE + 3 * _BLOCKS
MOVES: np.ndarray = np.ascontiguousarray(ACTIONS[action_set(include_null=False)])
"""The 26 moves of the generalist's env (the paper's actions without the null move)."""
NUM_ACTIONS = len(MOVES)
VISIT_OF_MOVE: np.ndarray = (_CELLS + ((MOVES[:, 0] + WINDOW[0] // 2) * WINDOW[1]
                             + MOVES[:, 1] + WINDOW[1] // 2) * WINDOW[2]
                             + MOVES[:, 2] + WINDOW[2] // 2).astype(np.int64)
"""Observation index of the visit count (``min(visits, 7) / 7``) of each move's target."""
BELIEF_OF_MOVE: np.ndarray = VISIT_OF_MOVE - _CELLS
"""Observation index of the belief (+1 known free, −1 known occupied or outside the
grid, 0 unknown) of each move's target."""
_COSTS = np.sqrt((MOVES**2).sum(axis=1)).astype(np.float64)
_RAYS = np.ascontiguousarray(RAY_DIRECTIONS)
_GOAL_REWARD, _COLLISION_REWARD = PAPER_GOAL_REWARD, PAPER_COLLISION_REWARD


class PoolArrays(NamedTuple):
    """A pool of voxelised worlds, concatenated (C order) so one kernel reads them all."""

    occupied: np.ndarray  # (total voxels,) uint8, 1 = inflated obstacle
    offset: np.ndarray  # (worlds + 1,) int64, first voxel of each world
    shape: np.ndarray  # (worlds, 3) int64
    start: np.ndarray  # (worlds, 3) int64
    goal: np.ndarray  # (worlds, 3) int64
    cost_to_go: np.ndarray  # (total voxels,) float32 teacher values, or (0,) without a teacher


class BatchState(NamedTuple):
    """The robots' state: world, voxel, goal, steps taken, belief rows and their block counts."""

    world: np.ndarray  # (n,) int64
    pos: np.ndarray  # (n, 3) int64
    goal: np.ndarray  # (n, 3) int64
    steps: np.ndarray  # (n,) int64
    belief: np.ndarray  # (n, max voxels) uint8
    blocks: np.ndarray  # (n, 3 * max blocks) uint8: free, occupied, visited voxels per block
    rays: np.ndarray  # (n, 14) int64: the last readings (sense), 0 = nothing within range


# ------------------------------------------------------------------ the rules
@numba.njit(cache=True, inline="always")
def _flat(shape: np.ndarray, i: int, j: int, k: int) -> int:
    return (i * shape[1] + j) * shape[2] + k


@numba.njit(cache=True, inline="always")
def _blocked(pool: PoolArrays, w: int, i: int, j: int, k: int) -> bool:
    s = pool.shape[w]
    if i < 0 or j < 0 or k < 0 or i >= s[0] or j >= s[1] or k >= s[2]:
        return True
    return pool.occupied[pool.offset[w] + _flat(s, i, j, k)] != 0


@numba.njit(cache=True, inline="always")
def move(pool: PoolArrays, w: int, here: np.ndarray, goal: np.ndarray, a: int,
         rho: float) -> tuple[int, int, int, bool, bool, float]:
    """One move by the shared rule: ``(i, j, k, collided, reached, reward)``.

    The rule is :func:`quadnav.navigation.rules.transition`, the one that fills every
    task's transition table, applied to the true occupancy of the move's target, so
    the rule cannot drift from :class:`~quadnav.envs.QuadnavEnv`'s.
    """
    i, j, k = here[0], here[1], here[2]
    ti, tj, tk = i + MOVES[a, 0], j + MOVES[a, 1], k + MOVES[a, 2]
    return transition(i, j, k, ti, tj, tk, not _blocked(pool, w, ti, tj, tk), goal,
                      goal_distance(i, j, k, goal), rho, _GOAL_REWARD, _COLLISION_REWARD)


# --------------------------------------------------------------- perception
@numba.njit(cache=True, inline="always")
def block_of(s: np.ndarray, i: int, j: int, k: int) -> int:
    """Index of the :data:`BLOCK`-voxel block holding voxel ``(i, j, k)`` in a world ``s``."""
    nj = (s[1] + BLOCK - 1) // BLOCK
    nk = (s[2] + BLOCK - 1) // BLOCK
    return ((i // BLOCK) * nj + j // BLOCK) * nk + k // BLOCK


@numba.njit(cache=True, inline="always")
def _mark(row: np.ndarray, blocks: np.ndarray, s: np.ndarray, v: int, i: int, j: int,
          k: int, kind: int) -> None:
    """Record voxel ``(i, j, k)`` (flat index ``v``) as ``kind``; its block counts it
    once. (Voxels only go from unknown to known: the sensor and the bumps report the
    true, unchanging map.)"""
    if row[v] & 3 == UNKNOWN:
        row[v] |= kind
        blocks[3 * block_of(s, i, j, k) + kind - 1] += 1


@numba.njit(cache=True, inline="always")
def steps_inside(p: int, d: int, size: int) -> int:
    """How many steps of ``d`` (−1, 0 or 1) a ray from ``p`` takes inside ``0..size − 1``."""
    return size - 1 - p if d > 0 else p if d < 0 else 1 << 30


@numba.njit(cache=True, inline="always")
def sense(pool: PoolArrays, state: BatchState, e: int, ray_range: int,
          rays_out: np.ndarray) -> None:
    """March the 14 rays from robot ``e``'s voxel: record what they cross in its belief
    row and their readings in ``rays_out`` and ``state.rays[e]``; count a visit. A
    reading is the steps to the first occupied voxel, or one past the grid's edge when
    the ray leaves the grid first, or 0 when neither is within range."""
    # Scalars are read once: numba does not know the belief stores cannot alias them.
    w = state.world[e]
    s = pool.shape[w]
    s0, s1, s2 = s[0], s[1], s[2]
    base = pool.offset[w]
    occupied = pool.occupied
    row = state.belief[e]
    blocks = state.blocks[e]
    p0, p1, p2 = state.pos[e, 0], state.pos[e, 1], state.pos[e, 2]
    here = (p0 * s1 + p1) * s2 + p2
    for d in range(14):
        di, dj, dk = _RAYS[d, 0], _RAYS[d, 1], _RAYS[d, 2]
        # The ray's steps inside the grid, counted up front: the march needs no bounds
        # test, and a ray that leaves the grid within range reads the step it leaves at.
        inside = min(steps_inside(p0, di, s0), steps_inside(p1, dj, s1),
                     steps_inside(p2, dk, s2))
        last, reading = (inside, inside + 1) if inside < ray_range else (ray_range, 0)
        stride = (di * s1 + dj) * s2 + dk
        v, i, j, k = here, p0, p1, p2
        for step in range(1, last + 1):
            v += stride
            i += di
            j += dj
            k += dk
            if occupied[base + v]:
                _mark(row, blocks, s, v, i, j, k, OCCUPIED)
                reading = step
                break
            _mark(row, blocks, s, v, i, j, k, FREE)
        rays_out[d] = reading
    # Copied once the rays are marched, element by element: stores into the state's
    # row during the march made the env's steps 30 % slower, a slice copy 10 % (1,024
    # robots, bench_generalist.py env).
    for d in range(14):
        state.rays[e, d] = rays_out[d]
    _mark(row, blocks, s, here, p0, p1, p2, FREE)
    if row[here] < 4:
        blocks[3 * block_of(s, p0, p1, p2) + 2] += 1
    if row[here] < 0xFC:
        row[here] += 4


_SHARE = np.array([c * (1.0 / BLOCK**3) for c in range(BLOCK**3 + 1)], dtype=np.float32)
"""The share ``c / 27`` of a block's voxels, per count ``c`` (rounded from float64)."""


@numba.njit(cache=True)
def _observe_coarse(s0: int, s1: int, s2: int, blocks: np.ndarray, p0: int, p1: int,
                    p2: int, obs: np.ndarray) -> None:
    """The coarse window: the 7 × 7 × 3 blocks around the robot's block, per block the
    share of its 27 voxels known free, known occupied or outside the grid, visited
    (world shape ``s0, s1, s2``, robot at ``p0, p1, p2``)."""
    n = ((s0 + BLOCK - 1) // BLOCK, (s1 + BLOCK - 1) // BLOCK, (s2 + BLOCK - 1) // BLOCK)
    ci, cj, ck = p0 // BLOCK, p1 // BLOCK, p2 // BLOCK
    b = 0
    for bi in range(ci - COARSE[0] // 2, ci + COARSE[0] // 2 + 1):
        in_i = 0 <= bi < n[0]
        size_i = min(BLOCK, s0 - BLOCK * bi)
        for bj in range(cj - COARSE[1] // 2, cj + COARSE[1] // 2 + 1):
            in_ij = in_i and 0 <= bj < n[1]
            size_ij = size_i * min(BLOCK, s1 - BLOCK * bj)
            base = (bi * n[1] + bj) * n[2]
            for bk in range(ck - COARSE[2] // 2, ck + COARSE[2] // 2 + 1):
                if in_ij and 0 <= bk < n[2]:
                    inside = size_ij * min(BLOCK, s2 - BLOCK * bk)
                    q = 3 * (base + bk)
                    obs[FINE_SIZE + b] = _SHARE[blocks[q]]
                    obs[FINE_SIZE + _BLOCKS + b] = _SHARE[blocks[q + 1] + BLOCK**3 - inside]
                    obs[FINE_SIZE + 2 * _BLOCKS + b] = _SHARE[blocks[q + 2]]
                else:
                    obs[FINE_SIZE + b] = 0.0
                    obs[FINE_SIZE + _BLOCKS + b] = 1.0
                    obs[FINE_SIZE + 2 * _BLOCKS + b] = 0.0
                b += 1


_BELIEF_OBS = np.array([1.0 if c & 3 == FREE else -1.0 if c & 3 == OCCUPIED else 0.0
                        for c in range(256)], dtype=np.float32)
"""The window's belief value of each byte of a belief row (+1 free, −1 occupied, 0 unknown)."""
_VISIT_OBS = np.array([min(c >> 2, 7) / 7.0 for c in range(256)], dtype=np.float32)
"""The window's visit value of each byte of a belief row, ``min(visits, 7) / 7``."""


@numba.njit(cache=True, inline="always")
def observe(pool: PoolArrays, state: BatchState, e: int, rays: np.ndarray, ray_range: int,
            obs: np.ndarray, mask: np.ndarray) -> None:
    """Write robot ``e``'s observation (see the module docstring) and its action mask
    (1 unless the belief knows the move's target is occupied or outside the grid)."""
    # Scalars are read once: numba does not know the float32 stores cannot alias them.
    w = state.world[e]
    s = pool.shape[w]
    s0, s1, s2 = s[0], s[1], s[2]
    row = state.belief[e]
    p = state.pos[e]
    p0, p1, p2 = p[0], p[1], p[2]
    hx, hy, hz = WINDOW[0] // 2, WINDOW[1] // 2, WINDOW[2] // 2
    c = 0
    for i in range(p0 - hx, p0 + hx + 1):
        for j in range(p1 - hy, p1 + hy + 1):
            if 0 <= i < s0 and 0 <= j < s1:
                base = (i * s1 + j) * s2
                for k in range(p2 - hz, p2 + hz + 1):
                    if 0 <= k < s2:
                        b = row[base + k]
                        obs[c] = _BELIEF_OBS[b]
                        obs[_CELLS + c] = _VISIT_OBS[b]
                    else:
                        obs[c] = -1.0
                        obs[_CELLS + c] = 0.0
                    c += 1
            else:
                for _ in range(WINDOW[2]):
                    obs[c] = -1.0
                    obs[_CELLS + c] = 0.0
                    c += 1
    c = 2 * _CELLS
    for d in range(14):
        obs[c + d] = 1.0 if rays[d] == 0 else rays[d] / (ray_range + 1.0)
    c += 14
    g = state.goal[e]
    dx, dy, dz = float(g[0] - p0), float(g[1] - p1), float(g[2] - p2)
    dist = np.sqrt(dx * dx + dy * dy + dz * dz)
    inv = 1.0 / dist if dist > 0.0 else 0.0
    obs[c], obs[c + 1], obs[c + 2] = dx * inv, dy * inv, dz * inv
    obs[c + 3] = min(max(dx / 10.0, -1.0), 1.0)
    obs[c + 4] = min(max(dy / 10.0, -1.0), 1.0)
    obs[c + 5] = min(max(dz / 10.0, -1.0), 1.0)
    obs[c + 6] = dist / (dist + 10.0)
    obs[OWN_VISITS] = min(row[(p0 * s1 + p1) * s2 + p2] >> 2, 16) / 16.0  # = c + 7
    _observe_coarse(s0, s1, s2, state.blocks[e], p0, p1, p2, obs)
    # The window holds every move's target: −1 there is known occupied or outside.
    for a in range(NUM_ACTIONS):
        mask[a] = 0 if obs[BELIEF_OF_MOVE[a]] == -1.0 else 1


# ----------------------------------------------------------------- batches
@numba.njit(cache=True)
def reset_one(pool: PoolArrays, state: BatchState, e: int, w: int, start: np.ndarray,
              goal: np.ndarray, ray_range: int, obs: np.ndarray, mask: np.ndarray) -> None:
    """Put robot ``e`` at ``start`` of world ``w`` with goal ``goal`` and an empty belief."""
    state.world[e] = w
    state.pos[e, :] = start
    state.goal[e, :] = goal
    state.steps[e] = 0
    state.belief[e, : pool.offset[w + 1] - pool.offset[w]] = 0
    sw = pool.shape[w]
    state.blocks[e, : 3 * block_of(sw, sw[0] - 1, sw[1] - 1, sw[2] - 1) + 3] = 0
    rays = np.empty(14, dtype=np.int64)
    sense(pool, state, e, ray_range, rays)
    observe(pool, state, e, rays, ray_range, obs, mask)


@numba.njit(cache=True)
def step_robots(pool: PoolArrays, state: BatchState, actions: np.ndarray, rho: float,
                ray_range: int, stay_on_collision: bool, max_steps: int, obs: np.ndarray,
                mask: np.ndarray, reward: np.ndarray, collided: np.ndarray,
                reached: np.ndarray, truncated: np.ndarray, first: int, stop: int) -> None:
    """Step robots ``first..stop − 1``: move, sense, observe; their rewards and flags.

    One call per run of robots, not per robot: a call passes some twenty arrays,
    which cost a tenth of a robot's step. (A per-robot function compiled with
    ``inline="always"`` into the parallel loop instead gave wrong truncation flags
    and bump marks in numba 0.68; the test of parallel against serial steps caught
    it.) A terminated robot is not reset here: the env resets it (drawing its next
    world from its own random generator) and overwrites its rows.
    """
    rays = np.empty(14, dtype=np.int64)
    for e in range(first, stop):
        w = state.world[e]
        p = state.pos[e]
        action = actions[e]
        i, j, k, hit, done, r = move(pool, w, p, state.goal[e], action, rho)
        reward[e], collided[e], reached[e] = r, hit, done
        state.steps[e] += 1
        if hit:
            # A bump is sensed too: the target is known to be occupied (when inside).
            s = pool.shape[w]
            ti, tj, tk = p[0] + MOVES[action, 0], p[1] + MOVES[action, 1], p[2] + MOVES[action, 2]
            if 0 <= ti < s[0] and 0 <= tj < s[1] and 0 <= tk < s[2]:
                _mark(state.belief[e], state.blocks[e], s, _flat(s, ti, tj, tk), ti, tj, tk,
                      OCCUPIED)
        p[0], p[1], p[2] = i, j, k
        sense(pool, state, e, ray_range, rays)
        observe(pool, state, e, rays, ray_range, obs[e], mask[e])
        ended = done or (hit and not stay_on_collision)
        truncated[e] = (not ended) and state.steps[e] >= max_steps


_CHUNKS_PER_THREAD = 4


def batch_chunks(robots: int) -> int:
    """How many runs of robots :func:`step_batch` makes: a few per thread (load balance),
    each allocating its work arrays once."""
    return max(1, min(robots, _CHUNKS_PER_THREAD * numba.get_num_threads()))


@numba.njit(cache=True, parallel=True)
def step_batch(pool: PoolArrays, state: BatchState, actions: np.ndarray, rho: float,
               ray_range: int, stay_on_collision: bool, max_steps: int, obs: np.ndarray,
               mask: np.ndarray, reward: np.ndarray, collided: np.ndarray,
               reached: np.ndarray, truncated: np.ndarray, chunks: int) -> int:
    """:func:`step_robots` for every robot, in parallel: ``chunks`` runs of robots
    (:func:`batch_chunks` of the robots). Returns −1, or the first robot whose action
    is not a move (then nothing is stepped)."""
    n = len(actions)
    bad = first_invalid_action(actions)
    if bad >= 0:
        return bad
    for c in numba.prange(chunks):
        step_robots(pool, state, actions, rho, ray_range, stay_on_collision, max_steps, obs,
                    mask, reward, collided, reached, truncated, c * n // chunks,
                    (c + 1) * n // chunks)
    return -1


@numba.njit(cache=True)
def step_batch_serial(pool: PoolArrays, state: BatchState, actions: np.ndarray, rho: float,
                      ray_range: int, stay_on_collision: bool, max_steps: int,
                      obs: np.ndarray, mask: np.ndarray, reward: np.ndarray,
                      collided: np.ndarray, reached: np.ndarray, truncated: np.ndarray) -> int:
    """:func:`step_robots` for every robot on one thread: for a few robots, where
    starting threads costs more than it saves (and competes with the agent's BLAS
    threads). Returns as :func:`step_batch`."""
    bad = first_invalid_action(actions)
    if bad >= 0:
        return bad
    step_robots(pool, state, actions, rho, ray_range, stay_on_collision, max_steps, obs, mask,
                reward, collided, reached, truncated, 0, len(actions))
    return -1


@numba.njit(cache=True)
def first_invalid_action(actions: np.ndarray) -> int:
    """The first index whose action is not one of the :data:`NUM_ACTIONS` moves, or −1."""
    for e in range(len(actions)):
        if not 0 <= actions[e] < NUM_ACTIONS:
            return e
    return -1


@numba.njit(cache=True, parallel=True)
def teacher_q(pool: PoolArrays, state: BatchState, blocked_q: float, floor_q: float,
              out: np.ndarray) -> None:
    """The privileged teacher's action values at each robot's voxel (full map).

    ``out[e, a] = C(s) − (c(a) + C(s'))``, the optimal Q shifted by the state's
    cost-to-go ``C(s)`` so that optimal moves score 0 (same argmax as
    ``Q*(s, a) = −(c(a) + C(s'))``), clipped below at ``floor_q``; blocked moves
    and moves into voxels with no path to the goal score ``blocked_q``.
    """
    for e in numba.prange(out.shape[0]):
        w = state.world[e]
        s = pool.shape[w]
        base = pool.offset[w]
        p = state.pos[e]
        here = pool.cost_to_go[base + _flat(s, p[0], p[1], p[2])]
        for a in range(NUM_ACTIONS):
            i, j, k = p[0] + MOVES[a, 0], p[1] + MOVES[a, 1], p[2] + MOVES[a, 2]
            if _blocked(pool, w, i, j, k):
                out[e, a] = blocked_q
                continue
            there = pool.cost_to_go[base + _flat(s, i, j, k)]
            if not np.isfinite(there):
                out[e, a] = blocked_q
            else:
                out[e, a] = max(here - (_COSTS[a] + there), floor_q)


@numba.njit(cache=True, parallel=True)
def reset_batch(pool: PoolArrays, state: BatchState, robots: np.ndarray, worlds: np.ndarray,
                ray_range: int, obs: np.ndarray, mask: np.ndarray) -> None:
    """Reset each robot ``robots[m]`` at the start of world ``worlds[m]`` (its own goal)."""
    for m in numba.prange(len(robots)):
        e, w = robots[m], worlds[m]
        reset_one(pool, state, e, w, pool.start[w], pool.goal[w], ray_range, obs[e], mask[e])
