"""A pool of voxelised worlds for the batched multi-world env and the generalist's teacher.

:class:`WorldPool` voxelises many worlds at the env's resolution and margin and
concatenates their occupancy, so that one numba call steps robots that live in
different worlds (:mod:`quadnav.envs.belief`). With ``teacher=True`` it also holds
every voxel's optimal cost to its world's goal
(:func:`quadnav.planners.cost_to_go`): the privileged teacher of the generalist,
never part of an observation.

>>> from quadnav.worlds import paper_world
>>> pool = WorldPool.from_worlds([paper_world()])
>>> len(pool), pool.arrays.shape[0].tolist(), pool.arrays.start[0].tolist()
(1, [20, 16, 8], [2, 2, 2])
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from quadnav.envs.belief import PoolArrays
from quadnav.envs.tables import EnvArgumentError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid, with_free_endpoints
from quadnav.io import atomic_path
from quadnav.worlds import World

__all__ = ["DEFAULT_SIZES", "WorldPool", "generate_worlds"]

DEFAULT_SIZES: tuple[str, ...] = ("paper", "medium", "large", "8x6x3", "12x10x6")
"""World sizes of a generated pool: the suites' three and two in between."""


class WorldPool:
    """Many worlds voxelised into one flat occupancy array (plus optional teacher costs).

    Parameters
    ----------
    arrays
        The concatenated arrays the kernels read (:class:`~quadnav.envs.belief.PoolArrays`).
    names
        One name per world (its ``World.name``), for reports.
    resolution, margin
        The voxelisation, m.
    """

    def __init__(self, arrays: PoolArrays, names: Sequence[str], resolution: float,
                 margin: float) -> None:
        self.arrays = arrays
        self.names = list(names)
        self.resolution, self.margin = float(resolution), float(margin)

    def __len__(self) -> int:
        return len(self.names)

    @property
    def has_teacher(self) -> bool:
        """Whether the pool holds the optimal cost-to-go of every voxel."""
        return self.arrays.cost_to_go.size == self.arrays.occupied.size

    @property
    def max_voxels(self) -> int:
        """Voxels of the largest world (the length of a robot's belief row)."""
        return int(np.diff(self.arrays.offset).max())

    @property
    def max_blocks(self) -> int:
        """Blocks of 3 × 3 × 3 voxels of the world with the most (see :mod:`.belief`)."""
        from quadnav.envs.belief import BLOCK

        return int(np.prod(-(-self.arrays.shape // BLOCK), axis=1).max())

    def occupancy(self, w: int) -> np.ndarray:
        """World ``w``'s ``(nx, ny, nz)`` bool occupancy (a copy)."""
        a = self.arrays
        s = tuple(int(x) for x in a.shape[w])
        return a.occupied[a.offset[w]:a.offset[w + 1]].reshape(s).astype(bool)

    @classmethod
    def from_grids(cls, grids: Sequence[np.ndarray], starts: Sequence[Sequence[int]],
                   goals: Sequence[Sequence[int]], names: Sequence[str] | None = None, *,
                   teacher: bool = False, resolution: float = PAPER_RESOLUTION_M,
                   margin: float = PAPER_MARGIN_M) -> WorldPool:
        """A pool of bool occupancy arrays with their start and goal voxels."""
        if not grids:
            raise EnvArgumentError("a world pool needs at least one world, got none")
        sizes = np.array([g.size for g in grids], dtype=np.int64)
        offset = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        occupied = np.concatenate([np.ascontiguousarray(g, dtype=np.uint8).ravel()
                                   for g in grids])
        shape = np.array([g.shape for g in grids], dtype=np.int64)
        start = np.array(starts, dtype=np.int64).reshape(-1, 3)
        goal = np.array(goals, dtype=np.int64).reshape(-1, 3)
        for w, (g, s, t) in enumerate(zip(grids, start, goal, strict=True)):
            for what, v in (("start", s), ("goal", t)):
                if np.any(v < 0) or np.any(v >= g.shape) or g[tuple(v)]:
                    raise EnvArgumentError(
                        f"world {w}: {what} voxel {v.tolist()} is outside the grid "
                        f"{list(g.shape)} or occupied"
                    )
        if teacher:
            from quadnav.planners import cost_to_go

            ctg = np.concatenate([cost_to_go(np.asarray(g, dtype=bool), tuple(t)).ravel()
                                  for g, t in zip(grids, goal, strict=True)]).astype(np.float32)
        else:
            ctg = np.zeros(0, dtype=np.float32)
        arrays = PoolArrays(occupied, offset, shape, start, goal, ctg)
        named = list(names) if names is not None else [f"world-{w}" for w in range(len(grids))]
        return cls(arrays, named, resolution, margin)

    @classmethod
    def from_worlds(cls, worlds: Sequence[World], *, teacher: bool = False,
                    resolution: float = PAPER_RESOLUTION_M,
                    margin: float = PAPER_MARGIN_M) -> WorldPool:
        """Voxelise ``worlds``; their starts and goals must lie in free voxels. A world
        without them (RotorPy's world files) gets the seeded ones ``quadnav bench`` draws
        for it (:func:`~quadnav.worldgen.endpoints.draw_endpoints`, seeded by its name)."""
        from quadnav.worldgen.endpoints import draw_endpoints, name_seed

        grids, starts, goals = [], [], []
        for world in worlds:
            if world.start is None or world.goal is None:
                start, goal = draw_endpoints(world, name_seed(world.name), resolution, margin)
                world = world.with_endpoints(world.start or start, world.goal or goal)
            grid = VoxelGrid.from_world(world, resolution, margin)
            world = with_free_endpoints(world, grid)
            grids.append(grid.occupied)
            starts.append(grid.check_free_point(world.start, "start"))
            goals.append(grid.check_free_point(world.goal, "goal"))
        return cls.from_grids(grids, starts, goals, [w.name for w in worlds], teacher=teacher,
                              resolution=resolution, margin=margin)

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the pool as one ``.npz`` (atomically)."""
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez(tmp, names=np.array(self.names), resolution=self.resolution,
                     margin=self.margin, **self.arrays._asdict())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> WorldPool:
        """Read a pool written by :meth:`save`."""
        with np.load(Path(path)) as data:
            arrays = PoolArrays(*(np.array(data[f]) for f in PoolArrays._fields))
            return cls(arrays, [str(n) for n in data["names"]], float(data["resolution"]),
                       float(data["margin"]))


def generate_worlds(count: int, *, seed: int, families: Sequence[str] | None = None,
                    sizes: Sequence[str] = DEFAULT_SIZES) -> list[World]:
    """``count`` seeded worlds of :func:`quadnav.worldgen.generate_world`, cycling over
    ``families`` (default: every registered family) × ``sizes``.

    World ``n`` is seeded by ``(seed, n)``, so a longer list starts with the shorter one.
    """
    from quadnav import worldgen

    fams = list(families) if families else sorted(worldgen.FAMILIES)
    unknown = sorted(set(fams) - set(worldgen.FAMILIES))
    if unknown:
        raise EnvArgumentError(
            f"unknown world families {unknown}; expected some of {sorted(worldgen.FAMILIES)}")
    combos = [(f, s) for f in fams for s in sizes]
    out = []
    for n in range(count):
        family, size = combos[n % len(combos)]
        world_seed = int(np.random.SeedSequence([seed, n]).generate_state(1)[0])
        out.append(worldgen.generate_world(family, size, world_seed))
    return out
