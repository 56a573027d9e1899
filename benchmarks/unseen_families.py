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
  each with one 1.2 m gap.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

import numpy as np

Box = list[float]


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


FAMILIES = {"city": city, "beams": beams, "rooms": rooms, "racks": racks}


def write(folder: Path, count: int, seed: int) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    written = 0
    for n in range(count):
        for family, make in FAMILIES.items():
            bounds, blocks = make(rng)
            document = {"bounds": {"extents": bounds}, "family": family,
                        "blocks": [{"extents": [round(float(v), 3) for v in b]} for b in blocks]}
            path = folder / f"{family}-{n}.json"
            fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")  # all or nothing
            with os.fdopen(fd, "w") as handle:
                json.dump(document, handle)
            os.replace(tmp, path)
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
    if args.folder.exists() and not args.folder.is_dir():
        parser.error(f"folder must be a directory, got the file {str(args.folder)!r}")
    print(f"wrote {write(args.folder, args.count, args.seed)} worlds into {args.folder}")


if __name__ == "__main__":
    main()
