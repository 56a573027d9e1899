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
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadnav.errors import InvalidPointError, MissingEndpointError, QuadnavWarning
from quadnav.worlds import World
from quadnav.worlds.world import Point

__all__ = [
    "ACTIONS",
    "ACTION_COSTS",
    "NULL_ACTION",
    "PAPER_MARGIN_M",
    "PAPER_RESOLUTION_M",
    "SNAP_REACH_VOXELS",
    "IndexLike",
    "VoxelGrid",
    "action_set",
    "with_free_endpoints",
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

    def free_endpoint(self, world: World, point: Sequence[float] | None,
                      what: str) -> tuple[Point, float]:
        """``(point, 0.0)`` when its voxel is free; when the point lies in free space but
        its voxel within the margin of a block (a start 0.1 m from a wall), the centre of
        the nearest free voxel that a straight segment from the point reaches without
        entering a block, at most :data:`SNAP_REACH_VOXELS` voxels beyond the margin
        away, and its distance (m; docs/design.md, "Endpoints near obstacles").

        Raises :class:`InvalidPointError` as :meth:`check_free_point` for a point
        outside the grid, inside a block, or with no such voxel within reach."""
        idx = None if point is None else self.point_to_index(point)
        if idx is None or not self.in_bounds(idx) or not self.occupied[tuple(idx)]:
            self.check_free_point(point, what)  # a missing point, or one off the grid
            assert point is not None
            return _point(point), 0.0
        p = np.asarray(point, dtype=float)
        shown = np.round(p, 3).tolist()
        if _inside_blocks(world, p[None, :]).any():
            raise InvalidPointError(f"{what} {shown} m lies inside an obstacle")
        reach = self.margin + SNAP_REACH_VOXELS * self.resolution
        idx = self.point_to_index(p)
        r = math.ceil(reach / self.resolution) + 1
        lo = np.maximum(idx - r, 0)
        hi = np.minimum(idx + r + 1, np.array(self.shape))
        window = self.occupied[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        candidates = np.argwhere(~window) + lo
        centres = self.index_to_point(candidates)
        distances = np.linalg.norm(centres - p, axis=1)
        # Nearest first; equal distances in index order (argwhere's), so the choice is fixed.
        for c in np.argsort(distances, kind="stable"):
            if distances[c] > reach:
                break
            steps = max(2, math.ceil(distances[c] / (self.resolution / 16)) + 1)
            segment = p + np.linspace(0.0, 1.0, steps)[:, None] * (centres[c] - p)
            if not _inside_blocks(world, segment).any():
                return _point(centres[c]), float(distances[c])
        raise InvalidPointError(
            f"{what} {shown} m lies within the {self.margin} m margin of an obstacle, and no "
            f"free voxel's centre within {reach:g} m of it is in plain sight; move it or "
            "lower --margin")


SNAP_REACH_VOXELS = 2.0
"""How far beyond the margin :meth:`VoxelGrid.free_endpoint` looks for a free voxel, in
voxels: a point on a block's face has one within ``margin + √3/2`` voxels."""


def with_free_endpoints(world: World, grid: VoxelGrid, *, warn: bool = True) -> World:
    """``world`` with each endpoint whose voxel is occupied though the point is free (within
    the margin of an obstacle) moved to the nearest free voxel's centre
    (:meth:`VoxelGrid.free_endpoint`); the world itself when none moved. With ``warn``
    each move is a :class:`~quadnav.errors.QuadnavWarning` naming the world, the point
    and where it went (the commands print it as one line)."""
    moved: dict[str, Point] = {}
    for what in ("start", "goal"):
        point = getattr(world, what)
        if point is None:
            continue  # a RotorPy world's: its users ask for it (World.endpoints)
        new, distance = grid.free_endpoint(world, point, what)
        if distance > 0.0:
            moved[what] = new
            if warn:
                warnings.warn(f"world {world.name!r}: {what} "
                              f"{np.round(np.asarray(point), 3).tolist()} m lies within the "
                              f"{grid.margin} m margin of an obstacle; moved {distance:.3f} m "
                              f"to {np.round(np.asarray(new), 3).tolist()} m, the centre of "
                              "the nearest free voxel", QuadnavWarning, stacklevel=2)
    if not moved:
        return world
    return world.with_endpoints(moved.get("start"), moved.get("goal"))


def _point(values: Sequence[float] | np.ndarray) -> Point:
    return (float(values[0]), float(values[1]), float(values[2]))


def _inside_blocks(world: World, points: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: which of ``points`` (``(n, 3)``, m) lie in a block (faces included)."""
    if not world.blocks:
        return np.zeros(len(points), dtype=bool)
    lower = np.array([b.lower for b in world.blocks])
    upper = np.array([b.upper for b in world.blocks])
    inside = np.all((points[:, None, :] >= lower) & (points[:, None, :] <= upper), axis=2)
    return np.asarray(np.any(inside, axis=1), dtype=bool)
