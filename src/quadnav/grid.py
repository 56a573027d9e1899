"""The voxel grid: occupancy of a world at a resolution and margin, and the 27 actions.

A voxel is occupied when the distance between its box and a block's box is at
most the margin (docs/design.md, "Grid": the rule of RotorPy's ``OccupancyMap``). Points map to
the voxel that contains them (floor); voxels to their centres.

>>> from quadnav.worlds import paper_world
>>> VoxelGrid.from_world(paper_world()).shape
(20, 16, 8)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadnav.errors import InvalidPointError, MissingEndpointError
from quadnav.worlds import World

__all__ = [
    "ACTIONS",
    "ACTION_COSTS",
    "NULL_ACTION",
    "PAPER_MARGIN_M",
    "PAPER_RESOLUTION_M",
    "IndexLike",
    "VoxelGrid",
    "action_set",
]

PAPER_RESOLUTION_M = 0.25
PAPER_MARGIN_M = 0.2

ACTIONS: np.ndarray = np.array(list(itertools.product((-1, 0, 1), repeat=3)), dtype=np.int64)
"""The 27 offsets in {-1, 0, 1}³ in lexicographic order; index 13 is the null move."""
ACTIONS.setflags(write=False)

ACTION_COSTS: np.ndarray = np.linalg.norm(ACTIONS, axis=1)
"""Step cost of each action in voxels: 0, 1, √2 or √3."""
ACTION_COSTS.setflags(write=False)

NULL_ACTION = 13

IndexLike = Sequence[int] | np.ndarray
"""A voxel index ``(i, j, k)`` as a sequence or an int array."""


def action_set(include_null: bool = True) -> np.ndarray:
    """Indices into :data:`ACTIONS` of the allowed actions (27, or 26 without the null move)."""
    indices = np.arange(len(ACTIONS))
    return indices if include_null else indices[indices != NULL_ACTION]


@dataclass(frozen=True, eq=False)
class VoxelGrid:
    """Boolean occupancy on a regular grid covering a world's bounds.

    Attributes
    ----------
    occupied
        ``(nx, ny, nz)`` bool array, True where the voxel is inflated obstacle.
    origin
        Metric lower corner of voxel ``(0, 0, 0)``, m.
    resolution
        Voxel side length, m.
    margin
        Inflation distance used to build ``occupied``, m.
    """

    occupied: np.ndarray
    origin: np.ndarray
    resolution: float
    margin: float = 0.0

    @classmethod
    def from_world(
        cls,
        world: World,
        resolution: float = PAPER_RESOLUTION_M,
        margin: float = PAPER_MARGIN_M,
    ) -> VoxelGrid:
        """Voxelise ``world``: ``ceil(extent / resolution)`` voxels per axis, blocks
        inflated by ``margin`` (vectorised over voxels, one pass per block).

        Where an extent is not a multiple of ``resolution`` the last layer of voxels
        overhangs the bounds; a voxel of it whose centre lies beyond them is occupied,
        as a robot there would stand outside the world (``docs/design.md``, Grid)."""
        if not (math.isfinite(resolution) and resolution > 0):
            raise InvalidPointError(f"resolution must be a positive number of m, got {resolution}")
        if not (math.isfinite(margin) and margin >= 0):
            raise InvalidPointError(f"margin must be a non-negative number of m, got {margin}")
        lower, upper = world.lower, world.upper
        # A small tolerance keeps 5.0 / 0.25 from becoming 21 through rounding.
        shape = tuple(
            math.ceil((u - lo) / resolution - 1e-9) for lo, u in zip(lower, upper, strict=True)
        )
        occupied = np.zeros(shape, dtype=bool)
        voxel_lo = [lower[k] + resolution * np.arange(shape[k]) for k in range(3)]
        for k in range(3):
            outside = voxel_lo[k] + resolution / 2 > upper[k] + 1e-9  # the centre beyond
            occupied[(slice(None),) * k + (outside,)] = True
        # A nanometre of tolerance keeps touching voxels occupied despite rounding.
        margin_sq = (margin + 1e-9) ** 2
        for block in world.blocks:
            # Only the voxels of the block's box grown by the margin (and one voxel for
            # rounding) can be within the margin: work on that window alone.
            first = np.maximum(
                np.floor((block.lower - margin - lower) / resolution).astype(int) - 1, 0)
            last = np.minimum(
                np.ceil((block.upper + margin - lower) / resolution).astype(int) + 1, shape)
            gaps = [
                np.maximum(0.0, np.maximum(
                    block.lower[k] - (voxel_lo[k][first[k]:last[k]] + resolution),
                    voxel_lo[k][first[k]:last[k]] - block.upper[k])) ** 2
                for k in range(3)
            ]
            dist_sq = gaps[0][:, None, None] + gaps[1][None, :, None] + gaps[2][None, None, :]
            occupied[first[0]:last[0], first[1]:last[1], first[2]:last[2]] |= (
                dist_sq <= margin_sq
            )
        return cls(occupied=occupied, origin=lower.copy(), resolution=float(resolution),
                   margin=float(margin))

    # -------------------------------------------------------------- geometry
    @property
    def shape(self) -> tuple[int, int, int]:
        """Voxels per axis."""
        s = self.occupied.shape
        return (int(s[0]), int(s[1]), int(s[2]))

    @property
    def size(self) -> int:
        """Total number of voxels."""
        return int(self.occupied.size)

    def in_bounds(self, index: IndexLike) -> np.ndarray | bool:
        """Whether voxel index (or each row of an ``(n, 3)`` array) lies in the grid."""
        idx = np.asarray(index)
        ok = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=-1)
        return bool(ok) if ok.ndim == 0 else ok

    def is_free(self, index: IndexLike) -> bool:
        """Whether a voxel lies in the grid and is not occupied."""
        idx = tuple(int(i) for i in index)
        return bool(self.in_bounds(idx)) and not bool(self.occupied[idx])

    def point_to_index(self, point: Sequence[float] | np.ndarray) -> np.ndarray:
        """Index of the voxel containing a metric point (or of each row), by floor."""
        p = np.asarray(point, dtype=float)
        return np.floor((p - self.origin) / self.resolution + 1e-9).astype(np.int64)

    def index_to_point(self, index: IndexLike) -> np.ndarray:
        """Metric centre of a voxel (or of each row of an ``(n, 3)`` array)."""
        return self.origin + (np.asarray(index, dtype=float) + 0.5) * self.resolution

    def is_occupied_point(self, point: Sequence[float]) -> bool:
        """Whether a metric point lies outside the grid or in an occupied voxel."""
        return not self.is_free(self.point_to_index(point))

    def check_free(self, index: IndexLike, what: str) -> tuple[int, int, int]:
        """Return ``index`` as a tuple, raising :class:`InvalidPointError` if it is
        outside the grid or occupied. ``what`` names it in the message ("start")."""
        idx = np.asarray(index)
        if idx.shape != (3,) or not np.issubdtype(idx.dtype, np.integer):
            raise InvalidPointError(f"{what} must be 3 integer voxel indices, got {index!r}")
        t = (int(idx[0]), int(idx[1]), int(idx[2]))
        if not self.in_bounds(t):
            raise InvalidPointError(
                f"{what} voxel {list(t)} lies outside the grid {list(self.shape)}"
            )
        if self.occupied[t]:
            raise InvalidPointError(
                f"{what} voxel {list(t)} (centre {self.index_to_point(t).round(3).tolist()} m) "
                f"lies inside an obstacle inflated by {self.margin} m"
            )
        return t

    def check_free_point(
        self, point: Sequence[float] | None, what: str
    ) -> tuple[int, int, int]:
        """Voxel of a metric point, raising :class:`InvalidPointError` as :meth:`check_free`.

        ``None`` (a world without a start or goal, as RotorPy's) raises
        :class:`~quadnav.errors.MissingEndpointError` naming the option to give.
        """
        if point is None:
            raise MissingEndpointError(f"the world has no {what}; give --{what} X Y Z")
        idx = self.point_to_index(point)
        shown = np.round(np.asarray(point, dtype=float), 3).tolist()
        if not self.in_bounds(idx):
            raise InvalidPointError(f"{what} {shown} m lies outside the grid")
        if self.occupied[tuple(idx)]:
            raise InvalidPointError(
                f"{what} {shown} m lies inside an obstacle inflated by {self.margin} m"
            )
        return (int(idx[0]), int(idx[1]), int(idx[2]))
