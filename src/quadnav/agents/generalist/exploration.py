"""What each move would show: the generalist's view gain, from its belief map only.

The view gain of a move is the number of the 14 rays that, cast from the move's
target over the robot's belief map, would end in a voxel the rays have never
crossed: a ray that runs through known-free voxels into an unknown one is bound to
reveal at least one voxel, whatever lies there, while a ray that ends at a known
obstacle, at the grid's edge or at its range reveals nothing new
(``docs/design.md``, the decision rule). Only belief rows are read, never the
true map.

A robot sweeping a floor or a wall for the opening gains from moves that bring new
columns of it under its rays; moves back over what it has already seen gain
nothing. In open space every move gains about equally, so the term changes little
there.

>>> import numpy as np
>>> from quadnav.envs.belief import FREE, MOVES
>>> row = np.full((1, 5 * 5 * 5), FREE, dtype=np.uint8)      # one robot, all known free
>>> row[0, (2 * 5 + 2) * 5 + 4] = 0                          # but voxel (2, 2, 4) unknown
>>> gain = view_gains(row, np.zeros(1, np.int64), np.array([[2, 2, 2]]),
...                   np.array([[5, 5, 5]]), 20, np.ones(1, bool), np.zeros((1, 26)))
>>> [m for m, g in zip(MOVES.tolist(), gain[0]) if g]        # the moves whose rays reach it
[[-1, -1, 1], [-1, 1, 1], [0, 0, -1], [0, 0, 1], [1, -1, 1], [1, 1, 1]]
"""

from __future__ import annotations

import numba
import numpy as np

from quadnav.envs.belief import MOVES, NUM_ACTIONS, OCCUPIED, UNKNOWN, steps_inside
from quadnav.sensing import RAY_DIRECTIONS

__all__ = ["view_gains"]

_RAYS = np.ascontiguousarray(RAY_DIRECTIONS, dtype=np.int64)


@numba.njit(cache=True, inline="always")
def _gain_of_move(row: np.ndarray, nx: int, ny: int, nz: int, x0: int, y0: int, z0: int,
                  ray_range: int) -> int:
    if not (0 <= x0 < nx and 0 <= y0 < ny and 0 <= z0 < nz):
        return 0
    v0 = (x0 * ny + y0) * nz + z0
    if row[v0] & 3 == OCCUPIED:
        return 0
    gain = 0
    for d in range(_RAYS.shape[0]):
        # The ray's steps inside the grid and range, counted up front; a flat stride.
        di, dj, dk = _RAYS[d, 0], _RAYS[d, 1], _RAYS[d, 2]
        last = min(steps_inside(x0, di, nx), steps_inside(y0, dj, ny),
                   steps_inside(z0, dk, nz), ray_range)
        stride = (di * ny + dj) * nz + dk
        v = v0
        for _ in range(last):
            v += stride
            belief = row[v] & 3
            if belief == UNKNOWN:
                gain += 1
                break
            if belief == OCCUPIED:
                break
    return gain


@numba.njit(cache=True, inline="always")
def _gains_of_robot(belief: np.ndarray, world: np.ndarray, pos: np.ndarray,
                    shapes: np.ndarray, ray_range: int, out: np.ndarray, e: int) -> None:
    s = shapes[world[e]]
    for a in range(NUM_ACTIONS):
        out[e, a] = _gain_of_move(belief[e], s[0], s[1], s[2], pos[e, 0] + MOVES[a, 0],
                                  pos[e, 1] + MOVES[a, 1], pos[e, 2] + MOVES[a, 2], ray_range)


@numba.njit(cache=True, parallel=True)
def _gains_parallel(belief: np.ndarray, world: np.ndarray, pos: np.ndarray, shapes: np.ndarray,
                    ray_range: int, active: np.ndarray, out: np.ndarray) -> None:
    for e in numba.prange(belief.shape[0]):
        if active[e]:
            _gains_of_robot(belief, world, pos, shapes, ray_range, out, e)


@numba.njit(cache=True)
def _gains_serial(belief: np.ndarray, world: np.ndarray, pos: np.ndarray, shapes: np.ndarray,
                  ray_range: int, active: np.ndarray, out: np.ndarray) -> None:
    for e in range(belief.shape[0]):
        if active[e]:
            _gains_of_robot(belief, world, pos, shapes, ray_range, out, e)


_PARALLEL_FROM = 16
"""Robots from which the gains are computed on all cores."""


def view_gains(belief: np.ndarray, world: np.ndarray, pos: np.ndarray, shapes: np.ndarray,
               ray_range: int, active: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out[e, a]``: the rays from robot ``e``'s move ``a`` target that would end in an
    unknown voxel (0 for a move off the grid or into a known obstacle); rows of
    inactive robots are left as they are. ``belief`` holds the robots' belief rows
    (:class:`~quadnav.envs.belief.BatchState` layout), ``shapes`` each world's voxel
    shape. Returns ``out``."""
    kernel = _gains_parallel if len(belief) >= _PARALLEL_FROM else _gains_serial
    kernel(belief, np.ascontiguousarray(world, dtype=np.int64),
           np.ascontiguousarray(pos, dtype=np.int64), np.ascontiguousarray(shapes, dtype=np.int64),
           int(ray_range), np.ascontiguousarray(active, dtype=np.bool_), out)
    return out
