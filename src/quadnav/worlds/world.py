"""Worlds: axis-aligned boxes in a bounded box, in the RotorPy / MEAM-620 JSON format.

A world document is ``{"bounds": {"extents": [xmin, xmax, ymin, ymax, zmin, zmax]},
"blocks": [{"extents": [...], "color": [r, g, b]}, ...], "start": [x, y, z],
"goal": [x, y, z]}`` in metres, so that files are interchangeable with RotorPy's
``World.from_file`` (docs/design.md, "Worlds"). As in RotorPy, ``start`` and
``goal`` are optional (its own worlds have none; commands take ``--start X Y Z
--goal X Y Z``), and an optional ``family`` names the generator of the world.
Reading a document is lenient where flightsim and RotorPy are: a block that
sticks out of the bounds is clipped to them and one wholly outside is dropped,
each with a :class:`QuadnavWarning`.

>>> world = paper_world()
>>> world.size_m
(5.0, 4.0, 2.0)
>>> len(world.blocks)
4
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from quadnav.errors import (
    InfeasibleWorldError,
    MissingEndpointError,
    QuadnavWarning,
    WorldFormatError,
)
from quadnav.io import read_json, write_json

__all__ = ["Block", "Extents", "Point", "World", "paper_world"]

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
    """A bounded world of box obstacles, with an optional start and goal (all in metres).

    Blocks must lie inside the bounds (:meth:`from_dict` clips those of documents
    read in the wild); ``start`` and ``goal`` are ``None`` when the document has
    none (:meth:`endpoints` then names the missing one).
    """

    bounds: Extents
    blocks: tuple[Block, ...] = ()
    start: Point | None = None
    goal: Point | None = None
    name: str = field(default="world", compare=False)
    family: str | None = None
    """The generator family that made this world (``"walls"``, ...), kept in the JSON."""

    def __post_init__(self) -> None:
        _check_extents(self.bounds, "bounds")
        for index, block in enumerate(self.blocks):
            where = f"block {index}"
            _check_extents(block.extents, where, flat=True)
            b, e = self.bounds, block.extents
            inside = all(b[2 * k] <= e[2 * k] and e[2 * k + 1] <= b[2 * k + 1] for k in range(3))
            if not inside:
                raise WorldFormatError(
                    f"{where} extents {list(e)} lie outside the bounds {list(b)}"
                )
        for label, point in (("start", self.start), ("goal", self.goal)):
            if point is None:
                continue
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

    def with_endpoints(
        self, start: Sequence[float] | None, goal: Sequence[float] | None
    ) -> World:
        """A copy with another start and goal (``None`` keeps the world's own)."""
        return replace(
            self,
            start=self.start if start is None else _as_point(start, "start"),
            goal=self.goal if goal is None else _as_point(goal, "goal"),
        )

    def endpoints(self) -> tuple[Point, Point]:
        """``(start, goal)``, raising :class:`MissingEndpointError` if either is missing.

        >>> World((0, 1, 0, 1, 0, 1)).endpoints()
        Traceback (most recent call last):
        ...
        quadnav.errors.MissingEndpointError: world 'world' has no start; give --start X Y Z
        """
        for label, point in (("start", self.start), ("goal", self.goal)):
            if point is None:
                raise MissingEndpointError(
                    f"world {self.name!r} has no {label}; give --{label} X Y Z"
                )
        assert self.start is not None and self.goal is not None
        return self.start, self.goal

    # ---------------------------------------------------------------- JSON I/O
    def to_dict(self) -> dict[str, Any]:
        """The flightsim / RotorPy document of this world."""
        document: dict[str, Any] = {
            "bounds": {"extents": list(self.bounds)},
            "blocks": [
                {"extents": list(b.extents), "color": list(b.color)} for b in self.blocks
            ],
        }
        for key, value in (("start", self.start), ("goal", self.goal)):
            if value is not None:
                document[key] = list(value)
        if self.family is not None:
            document["family"] = self.family
        return document

    @classmethod
    def from_dict(cls, data: Any, name: str = "world") -> World:
        """Build a world from a flightsim / RotorPy document (lists or numpy arrays).

        Raises :class:`WorldFormatError` on a malformed document. Blocks past the
        bounds are clipped to them, blocks wholly outside dropped, with one
        :class:`QuadnavWarning` each for the clipped and the dropped ones.
        """
        if not isinstance(data, dict):
            raise WorldFormatError(f"a world must be a JSON object, got {type(data).__name__}")
        if "bounds" not in data:
            raise WorldFormatError("world is missing the key 'bounds'")
        bounds = data["bounds"]
        if not isinstance(bounds, dict) or "extents" not in bounds:
            raise WorldFormatError("world 'bounds' must be an object with key 'extents'")
        box = _as_extents(bounds["extents"], "bounds")
        _check_extents(box, "bounds")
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
        family = data.get("family")
        if family is not None and not isinstance(family, str):
            raise WorldFormatError(f"world 'family' must be a string, got {family!r}")
        for index, block in enumerate(blocks):
            _check_extents(block.extents, f"block {index}", flat=True)
        return cls(
            bounds=box,
            blocks=_clip_to_bounds(box, blocks, name),
            start=None if data.get("start") is None else _as_point(data["start"], "start"),
            goal=None if data.get("goal") is None else _as_point(data["goal"], "goal"),
            name=name,
            family=family,
        )

    @classmethod
    def from_rotorpy(cls, world: Any, name: str = "world") -> World:
        """A world from a ``rotorpy.world.World`` (its ``world`` dict) or such a dict."""
        data = getattr(world, "world", world)
        return cls.from_dict(data, name=name)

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
    """The paper's fixed map (docs/design.md, "Worlds"): 5×4×2 m, four 0.5 m pillars."""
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


def _clip_to_bounds(bounds: Extents, blocks: Sequence[Block], name: str) -> tuple[Block, ...]:
    """``blocks`` clipped to ``bounds``; those clipping leaves with no volume are dropped
    (a block flat from the start, a sheet inside the bounds, is kept). One
    :class:`QuadnavWarning` names the clipped blocks, one the dropped."""
    lo, hi = np.array(bounds[0::2]), np.array(bounds[1::2])
    kept: list[Block] = []
    clipped: list[int] = []
    dropped: list[int] = []
    overhang = 0.0
    for index, block in enumerate(blocks):
        low, high = np.maximum(block.lower, lo), np.minimum(block.upper, hi)
        if np.any(low > high) or np.any((low == high) & (block.lower < block.upper)):
            dropped.append(index)
            continue
        if np.array_equal(low, block.lower) and np.array_equal(high, block.upper):
            kept.append(block)
            continue
        clipped.append(index)
        overhang = max(overhang, float(np.max(np.maximum(lo - block.lower, block.upper - hi))))
        extents = _as_extents([low[0], high[0], low[1], high[1], low[2], high[2]], "block")
        kept.append(replace(block, extents=extents))
    for indices, what in ((clipped, f"clipped to the bounds {list(bounds)} (by up to "
                                     f"{overhang:.3g} m)"),
                          (dropped, f"dropped: wholly outside the bounds {list(bounds)}")):
        if indices:
            noun = "block" if len(indices) == 1 else f"{len(indices)} blocks"
            warnings.warn(f"world {name!r}: {noun} {indices} {what}", QuadnavWarning,
                          stacklevel=3)
    return tuple(kept)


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
        try:
            number = float(v)
        except OverflowError:  # an integer like 10**400 has no float
            raise WorldFormatError(f"{what} must be finite, got an integer of "
                                   f"{len(str(abs(int(v))))} digits") from None
        if not math.isfinite(number):
            raise WorldFormatError(f"{what} must be finite, got {list(values)}")
        out.append(number)
    return tuple(out)


def _as_extents(values: Any, what: str) -> Extents:
    e = _finite_floats(values, 6, f"{what} extents")
    return (e[0], e[1], e[2], e[3], e[4], e[5])


def _as_point(values: Any, what: str = "point") -> Point:
    p = _finite_floats(values, 3, what)
    return (p[0], p[1], p[2])


def _as_color(values: Any, what: str) -> tuple[float, float, float]:
    c = _finite_floats(values, 3, what)
    if not all(0.0 <= v <= 1.0 for v in c):
        raise WorldFormatError(f"{what} must be 3 numbers in [0, 1] (RGB), got {list(c)}")
    return (c[0], c[1], c[2])


def _check_extents(extents: Extents, what: str, *, flat: bool = False) -> None:
    """Finite extents with each min below its max; with ``flat`` (a block) a min may
    equal its max: a sheet or a bar of no thickness, which RotorPy's worlds may hold
    and the margin inflates like any block."""
    _finite_floats(extents, 6, f"{what} extents")
    for k, axis in enumerate("xyz"):
        lo, hi = extents[2 * k], extents[2 * k + 1]
        if not (lo <= hi if flat else lo < hi):
            relation = "at most" if flat else "below"
            raise WorldFormatError(
                f"{what} extents {list(extents)}: {axis}min must be {relation} {axis}max"
            )


def _check_point(point: Point, what: str) -> None:
    _finite_floats(point, 3, what)


def _check_positive(value: float, what: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise InfeasibleWorldError(f"{what} must be a positive number of metres, got {value!r}")
