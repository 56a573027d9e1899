"""Limited perception: the paper's 14-ray range sensor, precomputed for a whole grid.

From the current voxel, 14 rays go along the 6 axis directions and the 8 main
(corner) diagonals. Each reads the number of steps to the first occupied or
out-of-bounds voxel, ``1..R``, or 0 when none lies within ``R`` steps (paper
``R = 20``; docs/design.md, "Sensing"). Face diagonals such as ``(1, 1, 0)`` are not sensed.

The readings of every voxel are computed at once (``R`` shifted array
comparisons per direction, no loop over voxels), so a reading is a table lookup.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.worlds import paper_world
>>> sensor = RaySensor(VoxelGrid.from_world(paper_world()))
>>> sensor.read((2, 2, 2)).tolist()
[18, 3, 1, 3, 6, 3, 1, 1, 3, 3, 1, 1, 3, 3]
"""

from __future__ import annotations

import numpy as np

from quadnav.grid import IndexLike, VoxelGrid

__all__ = ["PAPER_RAY_RANGE", "RAY_DIRECTIONS", "RaySensor", "ray_table"]

PAPER_RAY_RANGE = 20

RAY_DIRECTIONS: np.ndarray = np.array(
    [
        (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1),
        (1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1),
        (-1, 1, 1), (-1, 1, -1), (-1, -1, 1), (-1, -1, -1),
    ],
    dtype=np.int64,
)
"""The 14 ray directions: +x, -x, +y, -y, +z, -z, then the 8 corner diagonals."""
RAY_DIRECTIONS.setflags(write=False)


def ray_table(occupied: np.ndarray, max_range: int = PAPER_RAY_RANGE) -> np.ndarray:
    """Readings of all 14 rays at every voxel: an ``(nx, ny, nz, 14)`` uint8 array.

    Entry ``[i, j, k, d]`` is the smallest ``s`` in ``1..max_range`` such that
    voxel ``(i, j, k) + s · RAY_DIRECTIONS[d]`` is occupied or outside the grid,
    or 0 if there is none.
    """
    if not 1 <= max_range <= 255:
        raise ValueError(f"ray range must be in 1..255 steps, got {max_range}")
    shape = occupied.shape
    pad = max_range
    # Outside the grid counts as a hit: pad with occupied voxels.
    padded = np.pad(occupied.astype(bool), pad, mode="constant", constant_values=True)
    table = np.zeros((*shape, len(RAY_DIRECTIONS)), dtype=np.uint8)
    for d, direction in enumerate(RAY_DIRECTIONS):
        reading = table[..., d]
        for step in range(max_range, 0, -1):
            # Walking back from the far end leaves the nearest hit in place.
            lo = [pad + step * int(c) for c in direction]
            window = padded[lo[0]:lo[0] + shape[0], lo[1]:lo[1] + shape[1], lo[2]:lo[2] + shape[2]]
            reading[window] = step
    return table


class RaySensor:
    """The 14-ray sensor over one grid, with every reading precomputed.

    Parameters
    ----------
    grid
        The occupancy the rays see.
    max_range
        Ray length ``R`` in voxels (paper: 20).
    """

    def __init__(self, grid: VoxelGrid, max_range: int = PAPER_RAY_RANGE) -> None:
        self.grid = grid
        self.max_range = int(max_range)
        self.table = ray_table(grid.occupied, self.max_range)

    def read(self, index: IndexLike) -> np.ndarray:
        """The 14 readings (uint8) at one voxel, or at each row of an ``(n, 3)`` array."""
        idx = np.asarray(index, dtype=np.int64)
        return self.table[idx[..., 0], idx[..., 1], idx[..., 2]]

    def seen_voxels(self, index: IndexLike) -> tuple[np.ndarray, np.ndarray]:
        """Voxels the rays cross from ``index``: ``(free, occupied)`` index arrays.

        ``free`` holds every in-grid voxel strictly before each ray's first hit (all
        ``R`` of them when the ray reads 0); ``occupied`` holds the hit voxels that
        lie inside the grid.
        """
        origin = np.asarray(index, dtype=np.int64)
        readings = self.read(origin).astype(np.int64)
        free, hits = [], []
        for direction, reading in zip(RAY_DIRECTIONS, readings, strict=True):
            n_free = self.max_range if reading == 0 else reading - 1
            steps = np.arange(1, n_free + 1)[:, None]
            free.append(origin + steps * direction)
            if reading:
                hit = origin + reading * direction
                if self.grid.in_bounds(hit):
                    hits.append(hit[None, :])
        free_arr = np.concatenate(free) if free else np.empty((0, 3), np.int64)
        free_arr = free_arr[np.asarray(self.grid.in_bounds(free_arr), dtype=bool)]
        hit_arr = np.concatenate(hits) if hits else np.empty((0, 3), np.int64)
        return free_arr, hit_arr
