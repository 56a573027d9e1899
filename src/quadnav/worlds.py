"""Worlds: axis-aligned boxes in a bounded box, in the RotorPy / MEAM-620 JSON format.

A world document is ``{"bounds": {"extents": [xmin, xmax, ymin, ymax, zmin, zmax]},
"blocks": [{"extents": [...], "color": [r, g, b]}, ...], "start": [x, y, z],
"goal": [x, y, z]}`` in metres (SPEC §1), so that files are interchangeable with
RotorPy's ``World.from_file``.

>>> world = paper_world()
>>> world.size_m
(5.0, 4.0, 2.0)
>>> len(world.blocks)
4
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from quadnav.errors import InfeasibleWorldError, QuadnavError, WorldFormatError
from quadnav.io import read_json, write_json

__all__ = [
    "SIZES",
    "Block",
    "World",
    "WorldSize",
    "paper_world",
    "random_block",
    "world_suite",
]

Extents = tuple[float, float, float, float, float, float]
Point = tuple[float, float, float]

DEFAULT_BLOCK_COLOR = (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class Block:
    """An axis-aligned box obstacle, ``extents = (xmin, xmax, ymin, ymax, zmin, zmax)`` in m."""

    extents: Extents
    color: tuple[float, float, float] = DEFAULT_BLOCK_COLOR

    @property
    def lower(self) -> np.ndarray:
        return np.array(self.extents[0::2], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        return np.array(self.extents[1::2], dtype=float)

    def distance_to_point(self, point: Sequence[float]) -> float:
        """Euclidean distance in m from ``point`` to this box (0 inside it)."""
        p = np.asarray(point, dtype=float)
        gap = np.maximum(0.0, np.maximum(self.lower - p, p - self.upper))
        return float(np.linalg.norm(gap))


@dataclass(frozen=True)
class World:
    """A bounded world of box obstacles with a start and a goal (all in metres)."""

    bounds: Extents
    blocks: tuple[Block, ...] = ()
    start: Point = (0.0, 0.0, 0.0)
    goal: Point = (0.0, 0.0, 0.0)
    name: str = field(default="world", compare=False)

    def __post_init__(self) -> None:
        _check_extents(self.bounds, "bounds")
        for index, block in enumerate(self.blocks):
            where = f"block {index}"
            _check_extents(block.extents, where)
            b, e = self.bounds, block.extents
            inside = all(b[2 * k] <= e[2 * k] and e[2 * k + 1] <= b[2 * k + 1] for k in range(3))
            if not inside:
                raise WorldFormatError(
                    f"{where} extents {list(e)} lie outside the bounds {list(b)}"
                )
        for label, point in (("start", self.start), ("goal", self.goal)):
            _check_point(point, label)
            if not self.contains(point):
                raise WorldFormatError(
                    f"{label} {list(point)} lies outside the bounds {list(self.bounds)}"
                )

    # ----------------------------------------------------------------- geometry
    @property
    def lower(self) -> np.ndarray:
        """Lower corner of the bounds, m."""
        return np.array(self.bounds[0::2], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        """Upper corner of the bounds, m."""
        return np.array(self.bounds[1::2], dtype=float)

    @property
    def size_m(self) -> tuple[float, float, float]:
        """Side lengths of the bounds, m."""
        size = self.upper - self.lower
        return (float(size[0]), float(size[1]), float(size[2]))

    def contains(self, point: Sequence[float]) -> bool:
        """Whether ``point`` lies inside the bounds (boundary included)."""
        p = np.asarray(point, dtype=float)
        return bool(np.all(p >= self.lower) and np.all(p <= self.upper))

    def distance_to_blocks(self, point: Sequence[float]) -> float:
        """Distance in m from ``point`` to the nearest block (inf without blocks)."""
        return min((b.distance_to_point(point) for b in self.blocks), default=math.inf)

    def distance_to_bounds(self, point: Sequence[float]) -> float:
        """Distance in m from ``point`` to the nearest face of the bounds."""
        p = np.asarray(point, dtype=float)
        return float(np.min(np.minimum(p - self.lower, self.upper - p)))

    def with_endpoints(self, start: Sequence[float], goal: Sequence[float]) -> World:
        """A copy with another start and goal."""
        return replace(self, start=_as_point(start), goal=_as_point(goal))

    # ---------------------------------------------------------------- JSON I/O
    def to_dict(self) -> dict[str, Any]:
        """The flightsim / RotorPy document of this world."""
        return {
            "bounds": {"extents": list(self.bounds)},
            "blocks": [
                {"extents": list(b.extents), "color": list(b.color)} for b in self.blocks
            ],
            "start": list(self.start),
            "goal": list(self.goal),
        }

    @classmethod
    def from_dict(cls, data: Any, name: str = "world") -> World:
        """Build a world from a flightsim document, raising :class:`WorldFormatError`."""
        if not isinstance(data, dict):
            raise WorldFormatError(f"a world must be a JSON object, got {type(data).__name__}")
        for key in ("bounds", "start", "goal"):
            if key not in data:
                raise WorldFormatError(f"world is missing the key {key!r}")
        bounds = data["bounds"]
        if not isinstance(bounds, dict) or "extents" not in bounds:
            raise WorldFormatError("world 'bounds' must be an object with key 'extents'")
        blocks_data = data.get("blocks", [])
        if not isinstance(blocks_data, list):
            raise WorldFormatError("world 'blocks' must be a list")
        blocks = []
        for index, item in enumerate(blocks_data):
            if not isinstance(item, dict) or "extents" not in item:
                raise WorldFormatError(f"block {index} must be an object with key 'extents'")
            color = item.get("color", DEFAULT_BLOCK_COLOR)
            blocks.append(
                Block(
                    extents=_as_extents(item["extents"], f"block {index}"),
                    color=_as_color(color, f"block {index} color"),
                )
            )
        return cls(
            bounds=_as_extents(bounds["extents"], "bounds"),
            blocks=tuple(blocks),
            start=_as_point(data["start"], "start"),
            goal=_as_point(data["goal"], "goal"),
            name=name,
        )

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> World:
        """Read a world JSON file (RotorPy / flightsim format)."""
        name = os.path.splitext(os.path.basename(os.fspath(path)))[0]
        try:
            return cls.from_dict(read_json(path), name=name)
        except WorldFormatError as exc:
            raise WorldFormatError(f"{os.fspath(path)!r}: {exc}") from None

    def to_file(self, path: str | os.PathLike[str]) -> None:
        """Write this world as JSON, atomically."""
        write_json(path, self.to_dict())


def paper_world() -> World:
    """The paper's fixed map (SPEC §1): 5×4×2 m, four 0.5 m pillars."""
    pillars = (
        (-1.5, -1.0, -1.0, -0.5, 0.0, 2.0),
        (0.0, 0.5, -1.0, -0.5, 0.0, 2.0),
        (1.5, 2.0, 1.0, 1.5, 0.0, 2.0),
        (1.5, 2.0, -1.0, -0.5, 0.0, 2.0),
    )
    return World(
        bounds=(-2.0, 3.0, -2.0, 2.0, 0.0, 2.0),
        blocks=tuple(Block(extents=e) for e in pillars),
        start=(-1.5, -1.5, 0.5),
        goal=(2.0, 0.0, 1.5),
        name="paper",
    )


# ------------------------------------------------------------------ generator
PAPER_DIAGONAL_M = math.sqrt(5.0**2 + 4.0**2 + 2.0**2)
PAPER_MIN_START_GOAL_M = 3.0


def random_block(
    lower: Sequence[float] = (-2.0, -2.0, 0.0),
    upper: Sequence[float] = (3.0, 2.0, 2.0),
    block_width: float = 0.5,
    block_height: float = 1.5,
    num_blocks: int = 4,
    robot_radius: float = 0.25,
    margin: float = 0.2,
    *,
    seed: int | np.random.Generator | None = None,
    min_start_goal_m: float | None = None,
    resolution: float = 0.25,
    max_tries: int = 1000,
    name: str = "random",
) -> World:
    """A random world of ``num_blocks`` square pillars with a start and a goal.

    Arguments follow the paper's ``World.random_block`` (SPEC §1; defaults are its
    values). Pillars are ``block_width`` × ``block_width`` × ``block_height`` m
    standing on the floor, fully inside the bounds, with centres at least
    ``2·sqrt(2·w²) + 2r + 2m`` apart. Start and goal keep ``r + m`` from every
    block and from the bounds, lie more than ``min_start_goal_m`` apart
    (default: the paper's 3 m scaled by the world's diagonal), sit in free voxels
    of the grid at ``resolution`` and ``margin``, and are joined by an A* path.

    Parameters
    ----------
    seed
        An integer seed or a :class:`numpy.random.Generator` (all randomness comes from it).
    max_tries
        The budget of whole-world attempts (and of tries per block); past it
        :class:`~quadnav.errors.InfeasibleWorldError` is raised instead of looping.

    >>> w = random_block(seed=0)
    >>> len(w.blocks), w == random_block(seed=0)
    (4, True)
    """
    lo = _as_point(lower, "lower bound")
    hi = _as_point(upper, "upper bound")
    bounds: Extents = (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
    _check_extents(bounds, "bounds")
    _check_positive(block_width, "block width")
    _check_positive(block_height, "block height")
    _check_positive(resolution, "resolution")
    if not isinstance(num_blocks, int | np.integer) or num_blocks < 0:
        raise InfeasibleWorldError(f"number of blocks must be an integer >= 0, got {num_blocks!r}")
    if not (robot_radius >= 0 and margin >= 0):
        raise InfeasibleWorldError(
            f"robot radius and margin must be >= 0, got {robot_radius!r} and {margin!r}"
        )
    if max_tries < 1:
        raise InfeasibleWorldError(f"max_tries must be >= 1, got {max_tries!r}")
    size = np.array(hi) - np.array(lo)
    if block_width > min(size[0], size[1]) or block_height > size[2]:
        raise InfeasibleWorldError(
            f"a {block_width}×{block_width}×{block_height} m block does not fit in "
            f"bounds of {size.tolist()} m"
        )
    clearance = robot_radius + margin
    if np.any(size <= 2 * clearance):
        raise InfeasibleWorldError(
            f"bounds of {size.tolist()} m leave no room for a start {clearance} m from every face"
        )
    if min_start_goal_m is None:
        min_start_goal_m = PAPER_MIN_START_GOAL_M * float(np.linalg.norm(size)) / PAPER_DIAGONAL_M
    free_diagonal = float(np.linalg.norm(size - 2 * clearance))
    if min_start_goal_m >= free_diagonal:
        raise InfeasibleWorldError(
            f"start and goal must be more than {min_start_goal_m:.3g} m apart, but the free "
            f"space is only {free_diagonal:.3g} m across"
        )
    rng = np.random.default_rng(seed)
    separation = 2 * math.sqrt(2 * block_width**2) + 2 * robot_radius + 2 * margin
    most = _max_separated_points(size[0] - block_width, size[1] - block_width, separation)
    if num_blocks > most:
        raise InfeasibleWorldError(
            f"{num_blocks} blocks cannot be placed: centres {separation:.3g} m apart fit at most "
            f"{most} blocks in bounds {list(bounds)}"
        )

    for _ in range(max_tries):
        centres = _place_centres(rng, lo, hi, block_width, num_blocks, separation, max_tries)
        if centres is None:
            continue
        blocks = tuple(
            Block(
                extents=(
                    cx - block_width / 2, cx + block_width / 2,
                    cy - block_width / 2, cy + block_width / 2,
                    lo[2], lo[2] + block_height,
                ),
            )
            for cx, cy in centres
        )
        world = World(bounds=bounds, blocks=blocks, start=lo, goal=lo, name=name)
        endpoints = _place_endpoints(
            rng, world, clearance, min_start_goal_m, resolution, margin, max_tries
        )
        if endpoints is not None:
            return world.with_endpoints(*endpoints)
    raise InfeasibleWorldError(
        f"could not place {num_blocks} blocks of width {block_width} m (centres "
        f"{separation:.3g} m apart) with a connected start and goal in bounds {list(bounds)} "
        f"within {max_tries} tries"
    )


def _max_separated_points(width: float, depth: float, separation: float) -> int:
    """Groemer's bound on how many points ``separation`` apart fit in a rectangle."""
    area_term = 2 * width * depth / (math.sqrt(3) * separation**2)
    return int(area_term + (width + depth) / separation + 1)


def _place_centres(
    rng: np.random.Generator,
    lo: Point,
    hi: Point,
    width: float,
    count: int,
    separation: float,
    max_tries: int,
) -> list[tuple[float, float]] | None:
    """Sequentially sample pillar centres at least ``separation`` apart, or ``None``."""
    centres: list[tuple[float, float]] = []
    low = np.array([lo[0] + width / 2, lo[1] + width / 2])
    high = np.array([hi[0] - width / 2, hi[1] - width / 2])
    for _ in range(count):
        for _ in range(max_tries):
            candidate = rng.uniform(low, high)
            if all(math.dist(candidate, c) >= separation for c in centres):
                centres.append((float(candidate[0]), float(candidate[1])))
                break
        else:
            return None
    return centres


def _place_endpoints(
    rng: np.random.Generator,
    world: World,
    clearance: float,
    min_distance: float,
    resolution: float,
    margin: float,
    max_tries: int,
) -> tuple[Point, Point] | None:
    """Sample a start and goal meeting every constraint of SPEC §1, or ``None``."""
    from quadnav.grid import VoxelGrid
    from quadnav.planners import astar

    grid = VoxelGrid.from_world(world, resolution=resolution, margin=margin)
    low, high = world.lower + clearance, world.upper - clearance

    def sample() -> Point | None:
        for _ in range(max_tries):
            p = _as_point(rng.uniform(low, high))
            if world.distance_to_blocks(p) >= clearance and not grid.is_occupied_point(p):
                return p
        return None

    for _ in range(max_tries):
        start, goal = sample(), sample()
        if start is None or goal is None:
            return None
        if math.dist(start, goal) <= min_distance:
            continue
        try:
            astar(grid, grid.point_to_index(start), grid.point_to_index(goal))
        except QuadnavError:
            continue
        return start, goal
    return None


@dataclass(frozen=True)
class WorldSize:
    """Arguments of :func:`random_block` for one size of the suite."""

    name: str
    lower: Point
    upper: Point
    num_blocks: int
    block_width: float = 0.5
    block_height: float = 1.5


SIZES: dict[str, WorldSize] = {
    "paper": WorldSize("paper", (-2.0, -2.0, 0.0), (3.0, 2.0, 2.0), num_blocks=4),
    "medium": WorldSize(
        "medium", (0.0, 0.0, 0.0), (10.0, 8.0, 3.0), num_blocks=12, block_height=2.5
    ),
    "large": WorldSize(
        "large", (0.0, 0.0, 0.0), (25.0, 25.0, 5.0), num_blocks=60, block_height=4.0
    ),
}
"""The suite's sizes: the paper's 5×4×2 m, a medium 10×8×3 m, a large 25×25×5 m."""


def world_suite(count: int, size: str = "paper", seed: int = 0) -> list[World]:
    """``count`` random worlds of one size, the same for the same ``seed``.

    World ``i`` comes from its own child of ``numpy.random.SeedSequence(seed)``, so
    the first worlds of a longer suite equal those of a shorter one.

    >>> [w.start for w in world_suite(2, seed=1)] == [w.start for w in world_suite(3, seed=1)[:2]]
    True
    """
    if size not in SIZES:
        raise QuadnavError(f"unknown world size {size!r}; expected one of {sorted(SIZES)}")
    if count < 0:
        raise QuadnavError(f"suite size must be >= 0, got {count!r}")
    spec = SIZES[size]
    children = np.random.SeedSequence(seed).spawn(count)
    return [
        random_block(
            spec.lower, spec.upper, spec.block_width, spec.block_height, spec.num_blocks,
            seed=np.random.default_rng(child), name=f"{size}-{seed}-{i}",
        )
        for i, child in enumerate(children)
    ]


# ------------------------------------------------------------------ validation
def _finite_floats(values: Any, length: int, what: str) -> tuple[float, ...]:
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise WorldFormatError(f"{what} must be a list of {length} numbers, got {values!r}")
    if len(values) != length:
        raise WorldFormatError(f"{what} must have {length} numbers, got {len(values)}")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise WorldFormatError(f"{what} must hold numbers, got {v!r}")
        if not math.isfinite(v):
            raise WorldFormatError(f"{what} must be finite, got {list(values)}")
        out.append(float(v))
    return tuple(out)


def _as_extents(values: Any, what: str) -> Extents:
    e = _finite_floats(values, 6, f"{what} extents")
    return (e[0], e[1], e[2], e[3], e[4], e[5])


def _as_point(values: Any, what: str = "point") -> Point:
    p = _finite_floats(values, 3, what)
    return (p[0], p[1], p[2])


def _as_color(values: Any, what: str) -> tuple[float, float, float]:
    c = _finite_floats(values, 3, what)
    return (c[0], c[1], c[2])


def _check_extents(extents: Extents, what: str) -> None:
    _finite_floats(extents, 6, f"{what} extents")
    for k, axis in enumerate("xyz"):
        if not extents[2 * k] < extents[2 * k + 1]:
            raise WorldFormatError(
                f"{what} extents {list(extents)}: {axis}min must be below {axis}max"
            )


def _check_point(point: Point, what: str) -> None:
    _finite_floats(point, 3, what)


def _check_positive(value: float, what: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise InfeasibleWorldError(f"{what} must be a positive number of metres, got {value!r}")
