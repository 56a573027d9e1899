"""World families that neither the generalist's training pool nor ``quadnav.worldgen``
makes, written as world JSON files for ``quadnav bench --worlds DIR``: a check of
how the methods fare on structure nobody tuned them for.

    python benchmarks/unseen_families.py runs/unseen-worlds --count 10 --seed 4242
    quadnav bench --worlds runs/unseen-worlds --methods astar,dstar-lite,generalist \\
        --output-dir runs/bench-unseen

The families (the bench draws each world's start and goal, seeded):

- ``city`` (12 × 10 × 6 m): 14–21 buildings from the ground up, footprints
  0.6–2.2 m, 2–6 m tall;
- ``beams`` (10 × 8 × 5 m): 10–15 beams 0.2–0.5 m thick spanning the world along
  x or y at random heights;
- ``rooms`` (12 × 10 × 3 m): a 3 × 3 grid of rooms, every inner wall across y with
  one 1 m door, each across x with one with probability 0.6;
- ``racks`` (12 × 10 × 4 m): warehouse shelves 3.2 m tall along y, 1.6–2.4 m apart,
  each with one 1.2 m gap;
- ``caves`` (10 × 8 × 4 m): rock where a smoothed random field is high (about a
  quarter of the space), organic shapes with no straight face;
- ``terrain`` (12 × 10 × 4 m): a smooth height field of 0.5 m columns, its crests
  reaching the ceiling as ridges to go around, its valleys flown over;
- ``pipes`` (12 × 10 × 6 m): a 3D maze, solid rock with 1.25 m rooms on a 2 m
  lattice joined by 1.25 m tunnels along x, y and z (a random spanning tree of
  the rooms and a tenth of the remaining tunnels);
- ``windows`` (12 × 10 × 6 m): 3 or 4 full walls across x, each with one window
  0.9–1.5 m square at a random height;
- ``bugtrap`` (10 × 8 × 4 m): the start inside a box open only on the side away
  from the goal (the classic trap of a planner that heads for the goal), and a
  few blocks on the way; start and goal are in the file.

Eight more, added later (after the agent and its decision rule were fixed; a check,
never tuned on):

- ``slalom`` (12 × 10 × 3 m): 4–6 full walls across x, each open only at one end
  (1.2–2 m), the ends alternating, so that the way zigzags; start and goal in the file;
- ``spiral`` (10 × 10 × 3 m): three nested square rings of walls, each with one
  0.9–1.3 m door, the doors on alternate sides; the goal at the centre, the start
  in a corner outside (both in the file);
- ``cage`` (10 × 8 × 4 m): the goal inside a closed 2.4 m box whose only opening
  is a 1 m window in the face away from the start, a few blocks on the way (start
  and goal in the file);
- ``jungle`` (8 × 8 × 4 m): a jungle gym of bars 0.1 m thick on a 1 m lattice
  along x, y and z, about half of them left out;
- ``plates`` (10 × 8 × 4 m): 8–14 sheets 3 cm thick (thinner than a voxel),
  upright or flat, 0.6–2 m on a side;
- ``chimney`` (10 × 8 × 5 m): the start at the bottom of a shaft 1.2–1.8 m wide
  whose only opening is its top, 3.5–4.4 m up; the goal on the floor outside
  (both in the file);
- ``ribs`` (12 × 6 × 4 m): walls across the way every 1.5 m, each with a 0.9 m
  slot across its width at a random height, half of them closed but for a 1 m
  window;
- ``empty`` (12 × 10 × 6 m): nothing; the bench's start and goal.

Seven more, added after the decision rule's plan weight was last set (a check, never
tuned on):

- ``stairs`` (12 × 4 × 6 m): 2–3 floors across the whole world, each open only by a
  1–1.6 m stairwell at one end, the ends alternating; the start on the ground, the
  goal on the top floor at the end away from its stairwell (both in the file);
- ``lattice`` (12 × 10 × 4 m): a regular grid of full-height pillars 0.3 m square,
  0.9–1.1 m apart (an orchard, not a random forest);
- ``fence`` (12 × 10 × 4 m): 2–3 fences of bars 0.15 m thick every 0.45 m (the gaps
  too narrow to pass), each with one 1.1 m gate; start and goal on either side (in
  the file);
- ``vshaft`` (4 × 4 × 6 m): a vertical slalom, plates across a shaft open at
  alternate sides, from the start at the bottom to the goal at the top (in the file);
- ``offset`` (10 × 8 × 3 m): random boxes in bounds that do not start at the origin
  (each corner drawn in −8…3 m), below zero in z too;
- ``bigboxes`` (12 × 10 × 5 m): 3–5 boxes 2–5 m on a side;
- ``table`` (12 × 10 × 3 m): the goal 0.45 m above the floor under a table 0.9 m high
  whose three other sides reach the floor, open on one side drawn at random, and a
  few blocks about; the start high up on the far side (both in the file).

Nine more, added after the shipped agent and every setting of its rule were last
changed before the loop guard (a check, never tuned on):

- ``office`` (12 × 10 × 3 m): a corridor along x between four rooms on each side,
  each room with one 1 m door onto it; the start in a room on one side, the goal in
  a room on the other (both in the file);
- ``dense`` (8 × 6 × 3 m): 60–90 cubes 0.2–0.5 m on a side anywhere in the space;
- ``lowceiling`` (12 × 10 × 1.2 m): thin full-height walls 1–5 m long under a ceiling
  1.2 m high, a world five voxels high;
- ``comb`` (12 × 10 × 4 m): a wall across x open only at its far end in y, and on the
  start's side teeth 2 m deep every 1.2 m making dead-end bays; start and goal at the
  closed end (in the file);
- ``cup`` (12 × 10 × 6 m): the start at the bottom of a box 5–7 m wide, 3–5 m high and
  3–4.5 m deep, open only on the side away from the goal (a bug trap four times the
  size; in the file);
- ``stalactites`` (10 × 8 × 4 m): 25–40 columns 0.3–0.7 m thick, half hanging from
  the ceiling and half rising from the floor, leaving gaps at every height;
- ``tunnel`` (12 × 10 × 4 m): one winding tunnel 1 m across in solid rock, straight
  runs along x, y and z; the start at one end, the goal where it stops (in the file);
- ``poles`` (10 × 8 × 3 m): 80–140 full-height poles 4 cm thick (thinner than a voxel);
- ``slice`` (12 × 1.5 × 6 m): a world 1.5 m deep, 3–5 walls across it each open by a
  1.2 m slot at a random height.

Three more, added after the loop guard (2026-12-25; a check, never tuned on):

- ``diagonal`` (10 × 10 × 2–4 m): one corridor 0.9–1.4 m wide at 45° across the
  world, its walls stepped at 0.25 m, along either diagonal; start and goal at its
  ends (in the file): the way runs along edge diagonals, which no ray of the
  voxel before looks along;
- ``curtains`` (12 × 8 × 3 m): 4–6 sheets 2 cm thick across x, each with one
  1.1 m square hole at a random place; start and goal at either end (in the file);
- ``gravel`` (8 × 6 × 3 m): 300–500 cubes 5–10 cm on a side anywhere in the space.

Each family draws from its own seeded stream, so adding a family leaves the others'
worlds as they are.
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import numpy as np

from quadnav.io import atomic_write_text

Box = list[float]
Made = tuple[Box, list[Box]] | tuple[Box, list[Box], list[float], list[float]]
_CELL = 0.25
"""Side of the lattice cells of the families drawn as solid/free cells (m)."""


def boxes_of_cells(solid: np.ndarray, cell: float = _CELL) -> list[Box]:
    """Boxes covering the solid cells of a 3D lattice: each run of solid cells along x."""
    blocks = []
    for j, k in zip(*np.nonzero(solid.any(axis=0)), strict=True):
        row = np.concatenate(([False], solid[:, j, k], [False]))
        edges = np.flatnonzero(row[1:] != row[:-1])
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            blocks.append([a * cell, b * cell, j * cell, (j + 1) * cell, k * cell,
                           (k + 1) * cell])
    return blocks


def city(rng: np.random.Generator) -> tuple[Box, list[Box]]:
    w, d, h = 12.0, 10.0, 6.0
    blocks = []
    for _ in range(int(rng.integers(14, 22))):
        x, y = rng.uniform(0, w - 1), rng.uniform(0, d - 1)
        sx, sy = rng.uniform(0.6, 2.2, 2)
        blocks.append([x, min(w, x + sx), y, min(d, y + sy), 0.0, rng.uniform(2.0, h)])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def beams(rng: np.random.Generator) -> tuple[Box, list[Box]]:
    w, d, h = 10.0, 8.0, 5.0
    blocks = []
    for _ in range(int(rng.integers(10, 16))):
        z, t = rng.uniform(0.3, h - 0.6), rng.uniform(0.2, 0.5)
        if rng.random() < 0.5:
            y = rng.uniform(0, d - t)
            blocks.append([0.0, w, y, y + t, z, z + t])
        else:
            x = rng.uniform(0, w - t)
            blocks.append([x, x + t, 0.0, d, z, z + t])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def rooms(rng: np.random.Generator) -> tuple[Box, list[Box]]:
    w, d, h, t, door = 12.0, 10.0, 3.0, 0.2, 1.0
    blocks = []
    for i in (1, 2):  # walls across y at x = w/3, 2w/3: one room side each, a door or not
        x = i * w / 3
        for j in range(3):
            y0, y1 = j * d / 3, (j + 1) * d / 3
            gap = rng.uniform(y0 + 0.2, y1 - door - 0.2)
            if rng.random() < 0.6:
                blocks += [[x, x + t, y0, gap, 0.0, h], [x, x + t, gap + door, y1, 0.0, h]]
            else:
                blocks.append([x, x + t, y0, y1, 0.0, h])
    for j in (1, 2):  # walls across x: a door in every room side
        y = j * d / 3
        for i in range(3):
            x0, x1 = i * w / 3, (i + 1) * w / 3
            gap = rng.uniform(x0 + 0.2, x1 - door - 0.2)
            blocks += [[x0, gap, y, y + t, 0.0, h], [gap + door, x1, y, y + t, 0.0, h]]
    return [0.0, w, 0.0, d, 0.0, h], blocks


def racks(rng: np.random.Generator) -> tuple[Box, list[Box]]:
    w, d, h = 12.0, 10.0, 4.0
    blocks = []
    x = 1.0
    while x < w - 1.0:
        gap = rng.uniform(1.0, d - 2.0)
        blocks += [[x, x + 0.6, 0.8, gap, 0.0, 3.2], [x, x + 0.6, gap + 1.2, d - 0.8, 0.0, 3.2]]
        x += rng.uniform(1.6, 2.4)
    return [0.0, w, 0.0, d, 0.0, h], blocks


def caves(rng: np.random.Generator) -> Made:
    from scipy.ndimage import gaussian_filter

    w, d, h = 10.0, 8.0, 4.0
    field = gaussian_filter(rng.standard_normal((40, 32, 16)), sigma=2.5, mode="reflect")
    return [0.0, w, 0.0, d, 0.0, h], boxes_of_cells(field > np.quantile(field, 0.75))


def terrain(rng: np.random.Generator) -> Made:
    from scipy.ndimage import gaussian_filter

    w, d, h = 12.0, 10.0, 4.0
    field = gaussian_filter(rng.standard_normal((24, 20)), sigma=2.0, mode="reflect")
    field = (field - field.mean()) / field.std()
    heights = np.clip(1.2 + 1.6 * field, 0.0, h)  # about a tenth of the columns are ridges
    blocks = [[i * 0.5, (i + 1) * 0.5, j * 0.5, (j + 1) * 0.5, 0.0, round(float(z), 2)]
              for (i, j), z in np.ndenumerate(heights) if z >= 0.25]
    return [0.0, w, 0.0, d, 0.0, h], blocks


def pipes(rng: np.random.Generator) -> Made:
    pitch, room = 8, 5  # lattice cells: rooms of 5 cells (1.25 m) every 8 (2 m)
    shape = (6, 5, 3)
    solid = np.ones((48, 40, 24), dtype=bool)
    lo = (pitch - room) // 2

    def carve(a: tuple[int, ...], b: tuple[int, ...]) -> None:
        corner = [min(p, q) * pitch + lo for p, q in zip(a, b, strict=True)]
        far = [max(p, q) * pitch + lo + room for p, q in zip(a, b, strict=True)]
        solid[corner[0]:far[0], corner[1]:far[1], corner[2]:far[2]] = False

    def neighbours(c: tuple[int, ...]) -> list[tuple[int, ...]]:
        out = []
        for axis in range(3):
            for step in (-1, 1):
                n = list(c)
                n[axis] += step
                if 0 <= n[axis] < shape[axis]:
                    out.append(tuple(n))
        return out

    seen, stack, tunnels = {(0, 0, 0)}, [(0, 0, 0)], set()
    while stack:  # a random depth-first spanning tree of the rooms
        options = [n for n in neighbours(stack[-1]) if n not in seen]
        if not options:
            stack.pop()
            continue
        n = options[int(rng.integers(len(options)))]
        tunnels.add(frozenset((stack[-1], n)))
        seen.add(n)
        stack.append(n)
    for c in np.ndindex(*shape):
        for n in neighbours(c):
            if frozenset((c, n)) not in tunnels and c < n and rng.random() < 0.1:
                tunnels.add(frozenset((c, n)))
    for pair in tunnels:
        a, b = sorted(pair)
        carve(a, b)
    return [0.0, 12.0, 0.0, 10.0, 0.0, 6.0], boxes_of_cells(solid)


def windows(rng: np.random.Generator) -> Made:
    w, d, h, t = 12.0, 10.0, 6.0, 0.2
    blocks = []
    count = int(rng.integers(3, 5))
    for x in np.linspace(0, w, count + 2)[1:-1] + rng.uniform(-0.5, 0.5, count):
        side = rng.uniform(0.9, 1.5)
        y0, z0 = rng.uniform(0.2, d - side - 0.2), rng.uniform(0.2, h - side - 0.2)
        y1, z1 = y0 + side, z0 + side
        blocks += [[x, x + t, 0.0, y0, 0.0, h], [x, x + t, y1, d, 0.0, h],
                   [x, x + t, y0, y1, 0.0, z0], [x, x + t, y0, y1, z1, h]]
    return [0.0, w, 0.0, d, 0.0, h], blocks


def bugtrap(rng: np.random.Generator) -> Made:
    w, d, h, t = 10.0, 8.0, 4.0, 0.2
    depth, half, up = rng.uniform(1.2, 2.0), rng.uniform(0.8, 1.4), rng.uniform(0.8, 1.2)
    # The open side at least 1 m from the world's edge, so that the way out is flyable.
    cx = rng.uniform(depth + 1.0, depth + 1.8)
    cy, cz = rng.uniform(2.5, d - 2.5), rng.uniform(1.5, h - 1.5)
    x0, x1 = cx - depth, cx + 0.5  # open at x0, the face towards the goal at x1
    y0, y1, z0, z1 = cy - half, cy + half, max(0.0, cz - up), min(h, cz + up)
    blocks = [[x1, x1 + t, y0 - t, y1 + t, z0, z1],          # the face towards the goal
              [x0, x1, y0 - t, y0, z0, z1], [x0, x1, y1, y1 + t, z0, z1],  # sides
              [x0, x1 + t, y0 - t, y1 + t, max(0.0, z0 - t), z0] if z0 > 0 else None,
              [x0, x1 + t, y0 - t, y1 + t, z1, min(h, z1 + t)] if z1 < h else None]
    blocks = [b for b in blocks if b is not None and b[5] > b[4]]
    for _ in range(int(rng.integers(3, 7))):
        # Clear of the goal, which lies 0.5-1.2 m from the far end.
        x, y, z = rng.uniform(x1 + 1.0, w - 2.5), rng.uniform(0, d - 1), rng.uniform(0, h - 1)
        blocks.append([x, x + rng.uniform(0.3, 1.0), y, y + rng.uniform(0.3, 1.0), z,
                       z + rng.uniform(0.3, 1.0)])
    goal = [round(float(rng.uniform(w - 1.2, w - 0.5)), 3), round(float(cy), 3),
            round(float(cz), 3)]
    start = [round(float(cx - 0.3), 3), round(float(cy), 3), round(float(cz), 3)]
    return [0.0, w, 0.0, d, 0.0, h], blocks, start, goal


def slalom(rng: np.random.Generator) -> Made:
    w, d, h, t = 12.0, 10.0, 3.0, 0.15
    count = int(rng.integers(4, 7))
    blocks = []
    for n, x in enumerate(np.linspace(0.0, w, count + 2)[1:-1]):
        gap = rng.uniform(1.2, 2.0)  # at the end of the wall away from its side
        blocks.append([x, x + t, 0.0, d - gap, 0.0, h] if n % 2 == 0 else
                      [x, x + t, gap, d, 0.0, h])
    return [0.0, w, 0.0, d, 0.0, h], blocks, [0.5, d / 2, h / 2], [w - 0.5, d / 2, h / 2]


def _ring(c: float, r: float, t: float, h: float, door_east: bool, door_y: float,
          width: float) -> list[Box]:
    """A square ring of walls round ``(c, c)`` of half-side ``r``, with one door of
    ``width`` from ``y = door_y`` on, in its east (``x = c + r``) or west wall."""
    lo, hi = c - r, c + r
    blocks = [[lo, hi, lo, lo + t, 0.0, h], [lo, hi, hi - t, hi, 0.0, h]]  # south, north
    for x, east in ((lo, False), (hi - t, True)):
        if east == door_east:
            blocks += [[x, x + t, lo, door_y, 0.0, h], [x, x + t, door_y + width, hi, 0.0, h]]
        else:
            blocks.append([x, x + t, lo, hi, 0.0, h])
    return blocks


def spiral(rng: np.random.Generator) -> Made:
    w, h, t, c = 10.0, 3.0, 0.15, 5.0
    blocks = []
    for n, r in enumerate((4.2, 3.0, 1.8)):  # rings, their doors on alternate sides
        width = rng.uniform(0.9, 1.3)
        door_y = rng.uniform(c - r + 0.3, c + r - width - 0.3)
        blocks += _ring(c, r, t, h, n % 2 == 0, door_y, width)
    return [0.0, w, 0.0, w, 0.0, h], blocks, [0.4, 0.4, h / 2], [c, c, h / 2]


def cage(rng: np.random.Generator) -> Made:
    w, d, h, t, r, hole = 10.0, 8.0, 4.0, 0.15, 1.2, 0.5
    cx, cy, cz = rng.uniform(6.5, 8.0), rng.uniform(3.0, 5.0), rng.uniform(1.6, 2.4)
    x0, x1, y0, y1, z0, z1 = cx - r, cx + r, cy - r, cy + r, cz - r, cz + r
    blocks = [[x0, x1, y0, y0 + t, z0, z1], [x0, x1, y1 - t, y1, z0, z1],
              [x0, x1, y0, y1, z0, z0 + t], [x0, x1, y0, y1, z1 - t, z1],
              [x0, x0 + t, y0, y1, z0, z1],  # the face towards the start: closed
              # the far face, with a 1 m square window at the goal's height
              [x1 - t, x1, y0, cy - hole, z0, z1], [x1 - t, x1, cy + hole, y1, z0, z1],
              [x1 - t, x1, cy - hole, cy + hole, z0, cz - hole],
              [x1 - t, x1, cy - hole, cy + hole, cz + hole, z1]]
    for _ in range(int(rng.integers(3, 8))):
        x, y, z = rng.uniform(1.5, 5.0), rng.uniform(0, d - 1), rng.uniform(0, h - 1)
        blocks.append([x, x + rng.uniform(0.3, 1.0), y, y + rng.uniform(0.3, 1.0), z,
                       z + rng.uniform(0.3, 1.0)])
    return [0.0, w, 0.0, d, 0.0, h], blocks, [0.5, cy, cz], [cx, cy, cz]


def jungle(rng: np.random.Generator) -> Made:
    w, d, h, t = 8.0, 8.0, 4.0, 0.1
    blocks = []  # bars 0.1 m thick on a 1 m lattice, along x, y and z, some left out
    for y, z in itertools.product(np.arange(1.0, d, 1.0), np.arange(1.0, h, 1.0)):
        if rng.random() < 0.6:
            blocks.append([0.0, w, y, y + t, z, z + t])
    for x, z in itertools.product(np.arange(1.0, w, 1.0), np.arange(1.0, h, 1.0)):
        if rng.random() < 0.6:
            blocks.append([x, x + t, 0.0, d, z, z + t])
    for x, y in itertools.product(np.arange(1.0, w, 1.0), np.arange(1.0, d, 1.0)):
        if rng.random() < 0.5:
            blocks.append([x, x + t, y, y + t, 0.0, h])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def plates(rng: np.random.Generator) -> Made:
    w, d, h, t = 10.0, 8.0, 4.0, 0.03
    blocks = []  # sheets 3 cm thick, thinner than a voxel, upright or flat
    for _ in range(int(rng.integers(8, 15))):
        x, y, z = rng.uniform(0.5, w - 2.0), rng.uniform(0.0, d - 2.0), rng.uniform(0.3, h - 2.0)
        a, b = rng.uniform(0.6, 2.0, 2)
        blocks.append([[x, x + t, y, y + a, z, z + b], [x, x + a, y, y + t, z, z + b],
                       [x, x + a, y, y + b, z, z + t]][int(rng.integers(3))])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def chimney(rng: np.random.Generator) -> Made:
    w, d, h, t = 10.0, 8.0, 5.0, 0.15
    cx, cy, r, top = rng.uniform(2.0, 4.0), rng.uniform(2.0, 6.0), rng.uniform(0.6, 0.9), \
        rng.uniform(3.5, 4.4)
    blocks = [[cx - r, cx + r, cy - r, cy - r + t, 0.0, top],
              [cx - r, cx + r, cy + r - t, cy + r, 0.0, top],
              [cx - r, cx - r + t, cy - r, cy + r, 0.0, top],
              [cx + r - t, cx + r, cy - r, cy + r, 0.0, top]]
    return [0.0, w, 0.0, d, 0.0, h], blocks, [cx, cy, 0.5], [w - 1.0, d - cy, 0.5]


def ribs(rng: np.random.Generator) -> Made:
    w, d, h, t, slot = 12.0, 6.0, 4.0, 0.2, 0.9
    blocks = []
    for x in np.arange(1.5, w - 1.0, 1.5):  # walls across the way, each with a slot
        z0 = rng.uniform(0.4, h - slot - 0.4)
        blocks += [[x, x + t, 0.0, d, 0.0, z0], [x, x + t, 0.0, d, z0 + slot, h]]
        if rng.random() < 0.5:  # the slot closed but for a 1 m window
            y0 = rng.uniform(0.3, d - 1.3)
            blocks += [[x, x + t, 0.0, y0, z0, z0 + slot], [x, x + t, y0 + 1.0, d, z0, z0 + slot]]
    return [0.0, w, 0.0, d, 0.0, h], blocks


def empty(rng: np.random.Generator) -> Made:
    return [0.0, 12.0, 0.0, 10.0, 0.0, 6.0], []


def stairs(rng: np.random.Generator) -> Made:
    w, d, h, t = 12.0, 4.0, 6.0, 0.2
    floors = int(rng.integers(2, 4))
    blocks = []
    for n in range(1, floors + 1):  # floor n open by a stairwell at its east or west end
        z, well = n * h / (floors + 1), rng.uniform(1.0, 1.6)
        blocks.append([0.0, w - well, 0.0, d, z - t / 2, z + t / 2] if n % 2 else
                      [well, w, 0.0, d, z - t / 2, z + t / 2])
    goal_x = 1.0 if floors % 2 else w - 1.0  # the top floor's end away from its stairwell
    return [0.0, w, 0.0, d, 0.0, h], blocks, [1.0, d / 2, 0.5], [goal_x, d / 2, h - 0.4]


def lattice(rng: np.random.Generator) -> Made:
    w, d, h, side = 12.0, 10.0, 4.0, 0.3
    pitch = rng.uniform(0.9, 1.1)
    blocks = [[x, x + side, y, y + side, 0.0, h]
              for x in np.arange(1.0, w - 1.0, pitch) for y in np.arange(0.8, d - 0.8, pitch)]
    return [0.0, w, 0.0, d, 0.0, h], blocks


def fence(rng: np.random.Generator) -> Made:
    w, d, h, bar, pitch, gate = 12.0, 10.0, 4.0, 0.15, 0.45, 1.1
    blocks = []
    for x in np.linspace(3.0, 9.0, int(rng.integers(2, 4))):
        at = rng.uniform(0.5, d - gate - 0.5)
        blocks += [[x, x + bar, y, y + bar, 0.0, h] for y in np.arange(0.0, d - bar, pitch)
                   if not at - bar < y < at + gate]
    return ([0.0, w, 0.0, d, 0.0, h], blocks, [0.8, rng.uniform(1.0, d - 1.0), h / 2],
            [w - 0.8, rng.uniform(1.0, d - 1.0), h / 2])


def vshaft(rng: np.random.Generator) -> Made:
    w, h, t, reach = 4.0, 6.0, 0.15, 2.6
    blocks = []  # plates across the shaft, each leaving 1.4 m open at alternate sides
    for n, z in enumerate(np.arange(1.2, h - 1.1, rng.uniform(1.0, 1.4))):
        blocks.append([w - reach, w, 0.0, w, z, z + t] if n % 2 == 0 else
                      [0.0, reach, 0.0, w, z, z + t])
    return [0.0, w, 0.0, w, 0.0, h], blocks, [w / 2, w / 2, 0.4], [w / 2, w / 2, h - 0.3]


def offset(rng: np.random.Generator) -> Made:
    size = np.array([10.0, 8.0, 3.0])
    # Corners on the 1 mm grid the blocks are written on, so none pokes out by rounding.
    lower = np.round(rng.uniform([-8.0, -8.0, -2.0], [3.0, 3.0, 0.5]), 3)
    upper = np.round(lower + size, 3)
    blocks = []
    for _ in range(int(rng.integers(15, 26))):
        lo = rng.uniform(lower, upper - 0.3)
        hi = np.minimum(lo + rng.uniform(0.3, 1.5, 3), upper)
        blocks.append([lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]])
    return [float(v) for pair in zip(lower, upper, strict=True) for v in pair], blocks


def bigboxes(rng: np.random.Generator) -> Made:
    w, d, h = 12.0, 10.0, 5.0
    blocks = []
    for _ in range(int(rng.integers(3, 6))):
        lo = rng.uniform([0.0, 0.0, 0.0], [w - 3.0, d - 3.0, 2.0])
        hi = np.minimum(lo + rng.uniform(2.0, 5.0, 3), [w, d, h])
        blocks.append([lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def table(rng: np.random.Generator) -> Made:
    w, d, h, t, top = 12.0, 10.0, 3.0, 0.15, 0.9
    x0, y0 = rng.uniform(3.0, 5.0), rng.uniform(2.5, 3.5)
    x1, y1 = x0 + rng.uniform(3.0, 4.5), y0 + rng.uniform(3.0, 4.0)
    sides = {"west": [x0, x0 + t, y0, y1, 0.0, top], "east": [x1 - t, x1, y0, y1, 0.0, top],
             "south": [x0, x1, y0, y0 + t, 0.0, top], "north": [x0, x1, y1 - t, y1, 0.0, top]}
    del sides[["west", "east", "south", "north"][int(rng.integers(4))]]  # the open side
    blocks = [[x0, x1, y0, y1, top, top + t], *sides.values()]
    for _ in range(int(rng.integers(2, 6))):
        x, y = rng.uniform(0.0, w - 1.0), rng.uniform(0.0, d - 1.0)
        if not (x0 - 1.5 < x < x1 + 0.5 and y0 - 1.5 < y < y1 + 0.5):  # not on the table
            blocks.append([x, x + rng.uniform(0.3, 1.0), y, y + rng.uniform(0.3, 1.0), 0.0,
                           rng.uniform(0.5, h)])
    start = [w - 0.6 if x0 + x1 < w else 0.6, rng.uniform(1.0, d - 1.0), h - 0.5]
    return [0.0, w, 0.0, d, 0.0, h], blocks, start, [(x0 + x1) / 2, (y0 + y1) / 2, 0.45]


def office(rng: np.random.Generator) -> Made:
    w, d, h, t, door = 12.0, 10.0, 3.0, 0.15, 1.0
    south, north = 4.4, 5.6  # the corridor along x between them
    ends = np.linspace(0.0, w, 5)  # four rooms each side, 3 m wide
    blocks = []
    for x in ends[1:-1]:  # the walls between rooms
        blocks += [[x, x + t, 0.0, south - t, 0.0, h], [x, x + t, north + t, d, 0.0, h]]
    for y0, y1 in ((south - t, south), (north, north + t)):  # the corridor's walls
        xs = [0.0]
        for a, b in itertools.pairwise(ends):  # one door into each room
            x = rng.uniform(a + 0.6, b - door - 0.6)
            xs += [x, x + door]
        xs.append(w)
        blocks += [[a, b, y0, y1, 0.0, h] for a, b in zip(xs[::2], xs[1::2], strict=True)]
    i, j = rng.integers(0, 4, 2)  # the start in a south room, the goal in a north one
    return ([0.0, w, 0.0, d, 0.0, h], blocks, [float(ends[i]) + 1.5, 1.5, 1.5],
            [float(ends[j]) + 1.5, d - 1.5, 1.5])


def _cubes(rng: np.random.Generator, counts: tuple[int, int],
           sides: tuple[float, float]) -> Made:
    # counts[0]..counts[1] - 1 cubes, their sides in ``sides``, anywhere in 8 x 6 x 3 m.
    w, d, h = 8.0, 6.0, 3.0
    blocks = []
    for _ in range(int(rng.integers(*counts))):
        side = rng.uniform(*sides)
        x, y, z = rng.uniform(0.0, [w - side, d - side, h - side])
        blocks.append([x, x + side, y, y + side, z, z + side])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def dense(rng: np.random.Generator) -> Made:
    return _cubes(rng, (60, 91), (0.2, 0.5))


def lowceiling(rng: np.random.Generator) -> Made:
    w, d, h, t = 12.0, 10.0, 1.2, 0.15
    blocks = []
    for _ in range(int(rng.integers(8, 15))):
        length = rng.uniform(1.0, 5.0)
        if rng.random() < 0.5:
            x, y = rng.uniform(0.0, w - t), rng.uniform(0.0, d - length)
            blocks.append([x, x + t, y, y + length, 0.0, h])
        else:
            x, y = rng.uniform(0.0, w - length), rng.uniform(0.0, d - t)
            blocks.append([x, x + length, y, y + t, 0.0, h])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def comb(rng: np.random.Generator) -> Made:
    w, d, h, t, depth = 12.0, 10.0, 4.0, 0.15, 2.0
    x, gap = rng.uniform(6.0, 8.0), rng.uniform(1.2, 1.6)
    blocks = [[x, x + t, 0.0, d - gap, 0.0, h]]  # open only at the far end in y
    for y in np.arange(rng.uniform(0.6, 1.0), d - gap - 0.5, 1.2):  # dead-end bays
        blocks.append([x - depth, x, y, y + t, 0.0, h])
    return [0.0, w, 0.0, d, 0.0, h], blocks, [1.0, 1.5, h / 2], [w - 1.0, 1.5, h / 2]


def cup(rng: np.random.Generator) -> Made:
    w, d, h, t = 12.0, 10.0, 6.0, 0.2
    x1, half, depth, up = (rng.uniform(5.5, 7.0), rng.uniform(2.5, 3.5), rng.uniform(3.0, 4.5),
                           rng.uniform(1.5, 2.5))
    y, z = d / 2, h / 2
    x0, y0, y1, z0, z1 = x1 - depth, y - half, y + half, z - up, z + up
    blocks = [[x1, x1 + t, y0, y1, z0, z1],  # the bottom, towards the goal
              [x0, x1, y0, y0 + t, z0, z1], [x0, x1, y1 - t, y1, z0, z1],
              [x0, x1, y0, y1, z0, z0 + t], [x0, x1, y0, y1, z1 - t, z1]]
    return [0.0, w, 0.0, d, 0.0, h], blocks, [x1 - 0.6, y, z], [w - 0.8, y, z]


def stalactites(rng: np.random.Generator) -> Made:
    w, d, h = 10.0, 8.0, 4.0
    blocks = []
    for _ in range(int(rng.integers(25, 41))):
        side = rng.uniform(0.3, 0.7)
        x, y = rng.uniform(0.0, [w - side, d - side])
        blocks.append([x, x + side, y, y + side, 0.0, rng.uniform(1.0, 3.2)] if rng.random() < 0.5
                      else [x, x + side, y, y + side, rng.uniform(0.8, 3.0), h])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def tunnel(rng: np.random.Generator) -> Made:
    w, d, h, bore = 12.0, 10.0, 4.0, 4  # the bore in cells of _CELL: 1 m
    shape = np.array([int(w / _CELL), int(d / _CELL), int(h / _CELL)])
    solid = np.ones(shape, dtype=bool)
    p = np.array([2, 2, 2])
    solid[2:2 + bore, 2:2 + bore, 2:2 + bore] = False
    for _ in range(60):  # straight runs of 4-15 cells along a random axis
        axis, sign = int(rng.integers(3)), int(rng.choice([-1, 1]))
        for _ in range(int(rng.integers(4, 16))):
            q = p.copy()
            q[axis] += sign
            if (q < 1).any() or (q > shape - bore - 1).any():
                break
            p = q
            solid[p[0]:p[0] + bore, p[1]:p[1] + bore, p[2]:p[2] + bore] = False
    start = [3.5 * _CELL] * 3
    goal = [float((c + bore / 2) * _CELL) for c in p]
    return [0.0, w, 0.0, d, 0.0, h], boxes_of_cells(solid), start, goal


def poles(rng: np.random.Generator) -> Made:
    w, d, h, t = 10.0, 8.0, 3.0, 0.04
    blocks = []
    for _ in range(int(rng.integers(80, 141))):
        x, y = rng.uniform(0.0, [w - t, d - t])
        blocks.append([x, x + t, y, y + t, 0.0, h])
    return [0.0, w, 0.0, d, 0.0, h], blocks


def slice_(rng: np.random.Generator) -> Made:
    w, d, h, t, gap = 12.0, 1.5, 6.0, 0.2, 1.2
    blocks = []
    for x in np.linspace(1.5, w - 1.5, int(rng.integers(3, 6))):
        z = rng.uniform(0.5, h - gap - 0.5)
        blocks += [[x, x + t, 0.0, d, 0.0, z], [x, x + t, 0.0, d, z + gap, h]]
    return [0.0, w, 0.0, d, 0.0, h], blocks


def diagonal(rng: np.random.Generator) -> Made:
    w = d = 10.0
    h, width = round(float(rng.uniform(2.0, 4.0)), 2), rng.uniform(0.9, 1.4)
    reach = width / np.sqrt(2.0)  # half the corridor's width, along y
    blocks = []
    for x in np.arange(0.0, w, _CELL):  # walls stepped at the lattice: a 45° corridor
        low, high = x - reach, x + _CELL + reach
        if low > 0.0:
            blocks.append([x, x + _CELL, 0.0, low, 0.0, h])
        if high < d:
            blocks.append([x, x + _CELL, high, d, 0.0, h])
    start, goal = [0.4, 0.4, h / 2], [w - 0.4, d - 0.4, h / 2]
    if rng.random() < 0.5:  # the other diagonal
        blocks = [[b[0], b[1], d - b[3], d - b[2], b[4], b[5]] for b in blocks]
        start, goal = [0.4, d - 0.4, h / 2], [w - 0.4, 0.4, h / 2]
    return [0.0, w, 0.0, d, 0.0, h], blocks, start, goal


def curtains(rng: np.random.Generator) -> Made:
    w, d, h, t, hole = 12.0, 8.0, 3.0, 0.02, 1.1
    blocks = []
    for x in np.linspace(1.5, w - 1.5, int(rng.integers(4, 7))):
        y, z = rng.uniform(0.0, d - hole), rng.uniform(0.0, h - hole)
        blocks += [[x, x + t, 0.0, y, 0.0, h], [x, x + t, y + hole, d, 0.0, h],
                   [x, x + t, y, y + hole, 0.0, z], [x, x + t, y, y + hole, z + hole, h]]
    return [0.0, w, 0.0, d, 0.0, h], blocks, [0.5, d / 2, h / 2], [w - 0.5, d / 2, h / 2]


def gravel(rng: np.random.Generator) -> Made:
    return _cubes(rng, (300, 501), (0.05, 0.1))


FAMILIES = {"city": city, "beams": beams, "rooms": rooms, "racks": racks, "caves": caves,
            "terrain": terrain, "pipes": pipes, "windows": windows, "bugtrap": bugtrap,
            "slalom": slalom, "spiral": spiral, "cage": cage, "jungle": jungle,
            "plates": plates, "chimney": chimney, "ribs": ribs, "empty": empty,
            "stairs": stairs, "lattice": lattice, "fence": fence, "vshaft": vshaft,
            "offset": offset, "bigboxes": bigboxes, "table": table,
            "office": office, "dense": dense, "lowceiling": lowceiling, "comb": comb,
            "cup": cup, "stalactites": stalactites, "tunnel": tunnel, "poles": poles,
            "slice": slice_, "diagonal": diagonal, "curtains": curtains, "gravel": gravel}


def write(folder: Path, count: int, seed: int) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    streams = {f: np.random.default_rng([seed, k]) for k, f in enumerate(FAMILIES)}
    written = 0
    for n in range(count):
        for family, make in FAMILIES.items():
            bounds, blocks, *endpoints = make(streams[family])
            document: dict[str, object] = {
                "bounds": {"extents": bounds}, "family": family,
                "blocks": [{"extents": [round(float(v), 3) for v in b]} for b in blocks]}
            if endpoints:
                document["start"], document["goal"] = endpoints
            atomic_write_text(folder / f"{family}-{n}.json", json.dumps(document))
            written += 1
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--count", type=int, default=10, help="worlds per family")
    parser.add_argument("--seed", type=int, default=4242)
    args = parser.parse_args()
    if args.count < 1:
        parser.error(f"--count must be at least 1, got {args.count}")
    if args.seed < 0:
        parser.error(f"--seed must be an integer >= 0, got {args.seed}")
    if args.folder.exists() and not args.folder.is_dir():
        parser.error(f"folder must be a directory, got the file {str(args.folder)!r}")
    print(f"wrote {write(args.folder, args.count, args.seed)} worlds into {args.folder}")


if __name__ == "__main__":
    main()
