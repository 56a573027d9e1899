"""Outdoor families: forests of thin poles, and large fields of mixed clutter.

Each function draws one :class:`~quadnav.worldgen.layout.Layout` in the family
frame ``[0, L] × [0, W] × [0, H]`` (``L ≥ W``, metres), the start at the low-x
end and the goal at the high-x end.
"""

from __future__ import annotations

import numpy as np

from quadnav.worldgen.layout import CRATE, POLE, WALL, Layout, box
from quadnav.worlds import Block

__all__ = ["draw_clutter", "draw_forest"]


def _spaced_points(rng: np.random.Generator, size: tuple[float, float], spacing: float,
                   count: int) -> np.ndarray:
    """Up to ``count`` points in ``[0, size[0]] × [0, size[1]]`` at least ``spacing``
    apart: dart throwing with a fixed budget of candidates, so it always ends."""
    cell = spacing / np.sqrt(2)  # at most one point per cell
    taken: dict[tuple[int, int], np.ndarray] = {}
    for point in rng.uniform((0.0, 0.0), size, size=(8 * count, 2)):
        i, j = int(point[0] // cell), int(point[1] // cell)
        if all(np.linalg.norm(q - point) >= spacing
               for di in range(-2, 3) for dj in range(-2, 3)
               if (q := taken.get((i + di, j + dj))) is not None):
            taken[(i, j)] = point
            if len(taken) == count:
                break
    return np.array(list(taken.values())).reshape(-1, 2)


def draw_forest(dims: tuple[float, float, float], rng: np.random.Generator) -> Layout:
    """A forest of thin poles (0.08–0.3 m square), with fallen logs and low branches.

    Pole centres lie at least 0.9–1.6 m apart (the spacing is drawn per world),
    filling 50–100 % of the room that spacing allows; most poles stand full
    height, some end lower. Logs lie on the floor across the way and branches
    stick out at a random height, so that some gaps close in 3D only.
    """
    length, width, height = dims
    spacing = float(rng.uniform(0.9, 1.6))
    room = int(length * width / (0.87 * spacing**2))  # hexagonal packing at this spacing
    count = max(1, int(room * rng.uniform(0.5, 1.0)))
    centres = _spaced_points(rng, (length, width), spacing, count)
    blocks: list[Block] = []
    for cx, cy in centres:
        w = float(rng.uniform(0.08, 0.3))
        top = height if rng.random() < 0.8 else float(rng.uniform(0.5, height))
        blocks.append(box(cx - w / 2, cx + w / 2, cy - w / 2, cy + w / 2, 0.0, top, POLE))
        if rng.random() < 0.15:  # a branch at a random height, towards a random side
            z = float(rng.uniform(0.4, max(0.5, top - 0.2)))
            reach = float(rng.uniform(0.3, 0.6 * spacing))
            if rng.random() < 0.5:
                blocks.append(box(cx, cx + reach * rng.choice([-1, 1]), cy - 0.05, cy + 0.05,
                                  z - 0.05, z + 0.05, POLE))
            else:
                blocks.append(box(cx - 0.05, cx + 0.05, cy, cy + reach * rng.choice([-1, 1]),
                                  z - 0.05, z + 0.05, POLE))
    for _ in range(int(rng.integers(0, 2 + int(length * width / 30)))):  # fallen logs
        x = float(rng.uniform(0.15 * length, 0.85 * length))
        y0 = float(rng.uniform(0.0, width / 2))
        y1 = min(width, y0 + float(rng.uniform(1.0, 3.0)))
        d = float(rng.uniform(0.15, 0.35))
        blocks.append(box(x - d / 2, x + d / 2, y0, y1, 0.0, d, WALL))
    blocks = [_ordered(b) for b in blocks]
    end = min(1.0, 0.2 * length)
    return Layout(tuple(blocks), (0.0, end, 0.0, width, 0.0, height),
                  (length - end, length, 0.0, width, 0.0, height))


def _ordered(block: Block) -> Block:
    """The same box with each axis's extents in increasing order."""
    e = block.extents
    lo = [min(e[2 * k], e[2 * k + 1]) for k in range(3)]
    hi = [max(e[2 * k], e[2 * k + 1]) for k in range(3)]
    return Block((lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]), block.color)


def draw_clutter(dims: tuple[float, float, float], rng: np.random.Generator) -> Layout:
    """A large field of mixed boxes: crates, stacks, shelves, hanging and floating boxes.

    Boxes of 0.2–2.5 m sides (a third of them long and flat, as shelves and
    beams) until 8–25 % of the volume between the start and goal ends is
    filled; boxes may overlap, and stand on the floor, float, or hang from the
    ceiling. The start and goal are at opposite corners.
    """
    length, width, height = dims
    end = min(1.0, 0.2 * length)
    target = float(rng.uniform(0.08, 0.25)) * (length - 2 * end) * width * height
    filled = 0.0
    blocks: list[Block] = []
    budget = 20 + int(length * width * height)
    while filled < target and len(blocks) < budget:
        kind = rng.random()
        if kind < 0.35:  # a flat shelf or beam
            sides = [float(rng.uniform(0.8, 2.5)), float(rng.uniform(0.2, 0.6)),
                     float(rng.uniform(0.05, 0.2))]
            if rng.random() < 0.5:
                sides[0], sides[1] = sides[1], sides[0]
        else:  # a crate
            sides = [float(v) for v in rng.uniform(0.2, min(1.6, height * 0.8), size=3)]
        sx, sy, sz = min(sides[0], length), min(sides[1], width), min(sides[2], height)
        x0 = float(rng.uniform(end, length - end - sx)) if length - 2 * end > sx else end
        y0 = float(rng.uniform(0.0, width - sy))
        where = rng.random()
        if where < 0.5:
            z0 = 0.0  # on the floor
        elif where < 0.7:
            z0 = height - sz  # hanging from the ceiling
        else:
            z0 = float(rng.uniform(0.0, height - sz))  # floating
        blocks.append(box(x0, x0 + sx, y0, y0 + sy, z0, z0 + sz, CRATE))
        filled += sx * sy * sz
    corner = min(1.5, 0.3 * width)
    return Layout(tuple(blocks), (0.0, end, 0.0, corner, 0.0, height),
                  (length - end, length, width - corner, width, 0.0, height))
