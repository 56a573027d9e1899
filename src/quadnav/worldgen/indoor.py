"""Indoor families: walls with narrow openings, U-shaped traps, stacked floors, mazes.

Each function draws one :class:`~quadnav.worldgen.layout.Layout` in the family
frame ``[0, L] × [0, W] × [0, H]`` (``L ≥ W``, metres); the start goes at the
low-x end and the goal at the high-x end, so that they are far apart and the
structure lies between them. Openings, corridors and levels are at least
0.9 m across: a 0.25 m voxel is occupied when its box comes within the paper's
0.2 m margin of a block, so a gap of 0.9 m always holds a free voxel (0.65 m
is the least that can).
"""

from __future__ import annotations

import numpy as np

from quadnav.worldgen.layout import (
    CLEARANCE_M,
    SLAB,
    TRAP,
    WALL,
    Layout,
    box,
    slab_z,
    wall_x,
)
from quadnav.worlds import Block, Extents

__all__ = ["draw_floors", "draw_maze", "draw_traps", "draw_walls"]

MIN_OPENING_M = 0.9
"""Narrowest door, window, shaft, corridor or level a family leaves (one free voxel)."""


def _end_regions(dims: tuple[float, float, float], depth: float,
                 z: tuple[float, float] | None = None) -> tuple[Extents, Extents]:
    """The start's and the goal's regions: ``depth`` m at each end of the length."""
    length, width, height = dims
    z0, z1 = (0.0, height) if z is None else z
    return (0.0, depth, 0.0, width, z0, z1), (length - depth, length, 0.0, width, z0, z1)


def draw_walls(dims: tuple[float, float, float], rng: np.random.Generator) -> Layout:
    """Walls across the way, each with one to three narrow doors or windows.

    One to ⌊(L − 2)/1.2⌋ walls (at most 8), 0.1–0.3 m thick, at least 1.2 m
    apart between the start and goal ends; each has 1–3 openings 0.9–1.5 m
    wide, either doors from the floor or windows at a random height.
    """
    length, width, height = dims
    end = min(1.0, 0.2 * length)
    most = max(1, min(8, int((length - 2 * end) / 1.2)))
    count = int(rng.integers(1, most + 1))
    # Wall positions: evenly spread with jitter, keeping at least 1.2 m between walls.
    span = length - 2 * end
    slots = np.linspace(end, length - end, count + 2)[1:-1]
    jitter = (span / (count + 1) - 1.2) / 2
    xs = slots + rng.uniform(-1, 1, size=count) * max(0.0, jitter)
    blocks: list[Block] = []
    for x in xs:
        thickness = float(rng.uniform(0.1, 0.3))
        holes = []
        for _ in range(int(rng.integers(1, 4))):
            w = float(rng.uniform(MIN_OPENING_M, min(1.5, width / 2)))
            y0 = float(rng.uniform(0.0, width - w))
            if rng.random() < 0.6 or height < 2 * MIN_OPENING_M:
                z0, h = 0.0, float(rng.uniform(MIN_OPENING_M, min(2.2, height)))
            else:
                h = float(rng.uniform(MIN_OPENING_M, min(1.5, height)))
                z0 = float(rng.uniform(0.0, height - h))
            holes.append((y0, y0 + w, z0, z0 + h))
        blocks += wall_x(float(x), thickness, (0.0, width), (0.0, height), holes, WALL)
    start, goal = _end_regions(dims, end)
    return Layout(tuple(blocks), start, goal)


def _cup(x_back: float, y0: float, y1: float, depth: float, z0: float, z1: float,
         thickness: float, roofed: bool) -> list[Block]:
    """A U-shaped trap opening towards −x: a back wall at ``x_back`` and two side walls;
    ``roofed`` adds a lid and a floor, making a pocket that cannot be flown over."""
    blocks = [
        box(x_back, x_back + thickness, y0, y1, z0, z1, TRAP),
        box(x_back - depth, x_back, y0, y0 + thickness, z0, z1, TRAP),
        box(x_back - depth, x_back, y1 - thickness, y1, z0, z1, TRAP),
    ]
    if roofed:
        blocks.append(box(x_back - depth, x_back, y0, y1, z1 - thickness, z1, TRAP))
        if z0 > 0:
            blocks.append(box(x_back - depth, x_back, y0, y1, z0, z0 + thickness, TRAP))
    return blocks


def draw_traps(dims: tuple[float, float, float], rng: np.random.Generator) -> Layout:
    """U-shaped traps and pockets that open towards the start, in the goal's way.

    A greedy move towards the goal walks into them: each is a back wall facing
    the start with two side walls 0.8–2.5 m deep, 1.2 m to 70 % of the width
    wide. The first trap sits on the line from the start region to the goal;
    1–4 more (by area) are scattered. Traps stand full height or, as roofed
    pockets, span part of the height. In a quarter of the worlds the start
    lies inside the first trap, a dead end it must back out of.
    """
    length, width, height = dims
    end = min(1.0, 0.2 * length)
    thickness = float(rng.uniform(0.1, 0.25))
    blocks: list[Block] = []
    extra = int(rng.integers(0, 2 + min(3, int(length * width / 40))))
    start_region: Extents = _end_regions(dims, end)[0]
    for i in range(1 + extra):
        mouth = float(rng.uniform(1.2, max(1.3, 0.7 * width)))
        depth = float(rng.uniform(0.8, min(2.5, max(0.9, 0.35 * length))))
        if i == 0:
            x_back = float(rng.uniform(end + depth + 0.3, max(end + depth + 0.4,
                                                               length - end - 0.8)))
            y_mid = float(rng.uniform(mouth / 2, width - mouth / 2))
        else:
            x_back = float(rng.uniform(end + depth, max(end + depth + 0.1, length - end)))
            y_mid = float(rng.uniform(0.0, width))
        y0, y1 = max(0.0, y_mid - mouth / 2), min(width, y_mid + mouth / 2)
        full = rng.random() < 0.6 or height < 2.0
        if full:
            z0, z1 = 0.0, height
        else:
            h = float(rng.uniform(1.2, height))
            z0 = float(rng.uniform(0.0, height - h))
            z1 = z0 + h
        blocks += _cup(x_back, y0, y1, depth, z0, z1, thickness, roofed=not full)
        if i == 0 and rng.random() < 0.25:  # the start in the dead end
            start_region = (x_back - depth, x_back, y0, y1, z0, z1)
    goal = _end_regions(dims, end)[1]
    return Layout(tuple(blocks), start_region, goal)


MIN_END_LEVEL_M = 0.92
"""Least free height of the start's and the goal's level: 0.45 m of clearance above
and below the endpoint, whose voxel then stays free of the slabs' margin."""
MIN_MID_LEVEL_M = MIN_OPENING_M
"""Free height of a level between them (a free voxel after the margin)."""


LEVEL_SPARE_M = 0.05
"""Height left to share at random, so that slabs do not sit on the voxel boundaries."""


def max_levels(height: float, thickness: float = 0.1) -> int:
    """How many levels fit in ``height`` m: two end levels and any number of middle
    ones at their least free height, ``thickness`` m slabs, and :data:`LEVEL_SPARE_M`."""
    levels = 1
    while (2 * MIN_END_LEVEL_M + (levels - 1) * MIN_MID_LEVEL_M + levels * thickness
           + LEVEL_SPARE_M <= height):
        levels += 1
    return levels


def draw_floors(dims: tuple[float, float, float], rng: np.random.Generator) -> Layout:
    """Stacked levels joined only by vertical shafts through the slabs between them.

    2 to 5 levels (as many as the height holds); each slab has one or two
    shafts 0.9–1.5 m square, the shafts of successive slabs at opposite ends
    of the world, so that the way zigzags. Levels carry a few partition walls.
    The start is on the bottom or the top level at one end, the goal on the
    other level at the other end.
    """
    length, width, height = dims
    thickness = 0.1 if height < 4 else float(rng.uniform(0.1, 0.2))
    levels = int(rng.integers(2, min(5, max_levels(height, thickness)) + 1))
    # Free heights: the end levels get their minimum, the rest is shared at random.
    free = [MIN_END_LEVEL_M] + [MIN_MID_LEVEL_M] * (levels - 2) + [MIN_END_LEVEL_M]
    spare = height - sum(free) - (levels - 1) * thickness
    free = list(np.asarray(free) + spare * rng.dirichlet(np.ones(levels)))
    tops = np.cumsum(np.asarray(free) + thickness)[:-1]  # slab tops, from the bottom
    blocks: list[Block] = []
    far_end = bool(rng.integers(2))
    for k, top in enumerate(tops):
        z = float(top - thickness / 2)
        holes = []
        for _ in range(int(rng.integers(1, 3))):
            side = float(rng.uniform(MIN_OPENING_M, min(1.5, width / 2)))
            at_far = far_end ^ (k % 2 == 1)
            third = (0.6 * length, length - side) if at_far else (0.0, 0.4 * length - side)
            x0 = float(rng.uniform(third[0], max(third[0], third[1])))
            y0 = float(rng.uniform(0.0, width - side))
            holes.append((x0, x0 + side, y0, y0 + side))
        blocks += slab_z(z, thickness, (0.0, length), (0.0, width), holes, SLAB)
    bottoms = [0.0, *(tops.tolist())]
    for k in range(levels):
        floor, ceiling = bottoms[k], bottoms[k] + free[k]
        for _ in range(int(rng.integers(0, 3))):  # partitions with a door
            x = float(rng.uniform(0.3 * length, 0.7 * length))
            door = float(rng.uniform(MIN_OPENING_M, 1.5))
            y0 = float(rng.uniform(0.0, max(0.0, width - door)))
            blocks += wall_x(x, 0.1, (0.0, width), (floor, ceiling),
                             [(y0, y0 + door, floor, ceiling)], WALL)
    end = min(1.2, 0.25 * length)
    # Sample the endpoints only where they keep their clearance from floor and ceiling.
    low = (CLEARANCE_M, free[0] - CLEARANCE_M)
    high = (height - free[-1] + CLEARANCE_M, height - CLEARANCE_M)
    start_z, goal_z = (high, low) if rng.random() < 0.5 else (low, high)
    start = _end_regions(dims, end, start_z)[0]
    goal = _end_regions(dims, end, goal_z)[1]
    return Layout(tuple(blocks), start, goal)


def draw_maze(dims: tuple[float, float, float], rng: np.random.Generator) -> Layout:
    """A maze of full-height walls on a grid of cells 1.1 m to 1.3–1.6 m wide (by size).

    A perfect maze (random depth-first search, so exactly one way between any
    two cells) with 0–15 % of its remaining inner walls knocked out to add
    loops. The start is in a cell of the first column, the goal in the last.
    """
    length, width, height = dims
    cell = float(rng.uniform(1.1, min(1.6, max(1.3, length / 6))))
    nx, ny = max(2, int(length // cell)), max(1, int(width // cell))
    cx, cy = length / nx, width / ny
    thickness = float(rng.uniform(0.08, 0.18))
    # Walls between cells: east[i, j] between (i, j) and (i+1, j); north[i, j] between
    # (i, j) and (i, j+1). Depth-first search opens one wall per visited cell.
    east = np.ones((nx - 1, ny), dtype=bool)
    north = np.ones((nx, max(ny - 1, 0)), dtype=bool)
    seen = np.zeros((nx, ny), dtype=bool)
    stack = [(int(rng.integers(nx)), int(rng.integers(ny)))]
    seen[stack[0]] = True
    while stack:
        i, j = stack[-1]
        options = [(a, b) for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1))
                   if 0 <= a < nx and 0 <= b < ny and not seen[a, b]]
        if not options:
            stack.pop()
            continue
        a, b = options[int(rng.integers(len(options)))]
        if a != i:
            east[min(a, i), j] = False
        else:
            north[i, min(b, j)] = False
        seen[a, b] = True
        stack.append((a, b))
    braid = float(rng.uniform(0.0, 0.15))
    east &= rng.random(east.shape) >= braid
    north &= rng.random(north.shape) >= braid
    blocks: list[Block] = []
    half = thickness / 2
    for i, j in np.argwhere(east):
        x = (i + 1) * cx
        blocks.append(box(x - half, x + half, j * cy - half, (j + 1) * cy + half, 0.0,
                          height, WALL))
    for i, j in np.argwhere(north):
        y = (j + 1) * cy
        blocks.append(box(i * cx - half, (i + 1) * cx + half, y - half, y + half, 0.0,
                          height, WALL))
    row_s, row_g = int(rng.integers(ny)), int(rng.integers(ny))
    start = (0.0, cx, row_s * cy, (row_s + 1) * cy, 0.0, height)
    goal = (length - cx, length, row_g * cy, (row_g + 1) * cy, 0.0, height)
    return Layout(tuple(blocks), start, goal)

