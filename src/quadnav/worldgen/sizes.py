"""World sizes: the named ones of the suites and any explicit ``WxDxH`` in metres.

>>> resolve_size("paper").upper
(3.0, 2.0, 2.0)
>>> resolve_size("12x6x3").size_m
(12.0, 6.0, 3.0)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from quadnav.errors import InfeasibleWorldError
from quadnav.worlds import Extents, Point

__all__ = ["MAX_SIDE_M", "SIZES", "WorldSize", "resolve_size"]

MAX_SIDE_M = 100.0
"""Longest side accepted for an explicit size (a 0.25 m grid of 100 m is 400 voxels)."""


@dataclass(frozen=True)
class WorldSize:
    """The bounds of one world size, and the arguments of the paper's generator for it."""

    name: str
    lower: Point
    upper: Point
    num_blocks: int
    block_width: float = 0.5
    block_height: float = 1.5

    @property
    def bounds(self) -> Extents:
        """``(xmin, xmax, ymin, ymax, zmin, zmax)``, m."""
        lo, hi = self.lower, self.upper
        return (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])

    @property
    def size_m(self) -> tuple[float, float, float]:
        """Side lengths, m."""
        return (
            self.upper[0] - self.lower[0],
            self.upper[1] - self.lower[1],
            self.upper[2] - self.lower[2],
        )


SIZES: dict[str, WorldSize] = {
    "paper": WorldSize("paper", (-2.0, -2.0, 0.0), (3.0, 2.0, 2.0), num_blocks=4),
    "medium": WorldSize(
        "medium", (0.0, 0.0, 0.0), (10.0, 8.0, 3.0), num_blocks=12, block_height=2.5
    ),
    "large": WorldSize(
        "large", (0.0, 0.0, 0.0), (25.0, 25.0, 5.0), num_blocks=60, block_height=4.0
    ),
}
"""The named sizes: the paper's 5×4×2 m, a medium 10×8×3 m, a large 25×25×5 m."""

# Pillars per m² of floor for explicit sizes: the medium size's density (12 in 80 m²).
_PILLARS_PER_M2 = 0.15
_EXPLICIT = re.compile(r"^\s*([0-9.]+)\s*[x×]\s*([0-9.]+)\s*[x×]\s*([0-9.]+)\s*$")


def resolve_size(size: str | WorldSize) -> WorldSize:
    """A :class:`WorldSize` from a name in :data:`SIZES` or ``"WxDxH"`` (metres).

    An explicit size spans ``[0, W] × [0, D] × [0, H]``; its pillar count for the
    random family follows the medium size's density, 0.15 per m², and its pillars
    stand ``H − 0.5`` m tall (at least 1 m, at most ``H``).
    """
    if isinstance(size, WorldSize):
        return size
    if not isinstance(size, str):
        raise InfeasibleWorldError(
            f"world size must be one of {sorted(SIZES)} or 'WxDxH' in m, got {size!r}"
        )
    if size in SIZES:
        return SIZES[size]
    match = _EXPLICIT.match(size)
    if match is None:
        raise InfeasibleWorldError(
            f"world size must be one of {sorted(SIZES)} or 'WxDxH' in m, got {size!r}"
        )
    try:
        sides = [float(v) for v in match.groups()]
    except ValueError:
        raise InfeasibleWorldError(f"world size {size!r} must hold three numbers") from None
    if not all(math.isfinite(s) and 0 < s <= MAX_SIDE_M for s in sides):
        raise InfeasibleWorldError(
            f"world size {size!r}: each side must be above 0 and at most {MAX_SIDE_M:g} m"
        )
    width, depth, height = sides
    pillars = round(_PILLARS_PER_M2 * width * depth)
    return WorldSize(
        f"{width:g}x{depth:g}x{height:g}", (0.0, 0.0, 0.0), (width, depth, height),
        num_blocks=pillars, block_height=min(height, max(1.0, height - 0.5)),
    )
