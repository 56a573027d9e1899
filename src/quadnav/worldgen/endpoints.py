"""Seeded start and goal points for a world that has none (RotorPy's world files).

The benchmark (``quadnav bench --worlds DIR``) and the generalist's world pools
(:meth:`quadnav.envs.pool.WorldPool.from_worlds`) draw them the same way, seeded by
the world's name, so that a pool built from a bench's world folder has the bench's
endpoints.
"""

from __future__ import annotations

import zlib

import numpy as np

from quadnav.errors import InfeasibleWorldError, QuadnavError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid
from quadnav.worlds import World

__all__ = ["ENDPOINT_TRIES", "draw_endpoints", "name_seed"]

ENDPOINT_TRIES = 200
"""Endpoint pairs tried for a world without start and goal."""


def draw_endpoints(world: World, seed: int | np.random.Generator,
                   resolution: float = PAPER_RESOLUTION_M,
                   margin: float = PAPER_MARGIN_M) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A seeded start and goal (voxel centres, m) for a world that has none.

    Both lie in free voxels of the grid at ``resolution`` and ``margin``, are
    joined by a path (A*), and lie at least half the bounds' diagonal apart; when
    :data:`ENDPOINT_TRIES` pairs give no such pair, the farthest connected pair
    found is taken. Raises :class:`~quadnav.errors.InfeasibleWorldError` when no
    connected pair exists.
    """
    from quadnav.planners import astar

    rng = np.random.default_rng(seed)
    grid = VoxelGrid.from_world(world, resolution, margin)
    free = np.argwhere(~grid.occupied)
    if len(free) < 2:
        raise InfeasibleWorldError(
            f"world {world.name!r} has fewer than 2 free voxels at resolution "
            f"{resolution} m and margin {margin} m: no start and goal to draw")
    wanted = 0.5 * float(np.linalg.norm(world.upper - world.lower))
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for _ in range(ENDPOINT_TRIES):
        a, b = free[rng.choice(len(free), size=2, replace=False)]
        distance = float(np.linalg.norm((a - b) * grid.resolution))
        if best is not None and distance <= best[0]:
            continue
        try:
            astar(grid, a, b)
        except QuadnavError:
            continue
        best = (distance, a, b)
        if distance >= wanted:
            break
    if best is None:
        raise InfeasibleWorldError(
            f"world {world.name!r}: no connected start and goal found in "
            f"{ENDPOINT_TRIES} tries; give them with --start/--goal")
    start, goal = (tuple(float(v) for v in grid.index_to_point(p)) for p in best[1:])
    return start, goal


def name_seed(name: str) -> int:
    """The seed of a world's drawn endpoints: its name's CRC-32, so that every run,
    method and pool draws the same ones for the same world file."""
    return zlib.crc32(name.encode())
