"""Two methods' cost ratios compared on the worlds both reach, per family and size.

A method's mean cost ratio in a bench summary is over the worlds it reached; where
one method reaches fewer (D* Lite with the 14 rays in the exploration families),
its mean is over the easier worlds. This pairs the rows of ``quadnav bench``
results folders by world and seed and prints, per family and size (a suite world
``FAMILY-SIZE-SEED-i`` names its size; other worlds count under their family), the
mean ratio of each method over the worlds both reached, and in how many cells the
first method's is no worse.

    python benchmarks/paired_cost_ratio.py runs/bench-generalist-onset/* runs/bench-generalist/* \\
        --methods generalist dstar-lite
"""

from __future__ import annotations

import argparse
import collections
from pathlib import Path

import numpy as np

from quadnav.bench.runner import BenchRow, read_rows
from quadnav.errors import QuadnavError


def _cell(row: BenchRow) -> tuple[str, str]:
    parts = row.world.split("-")
    return row.family, parts[1] if len(parts) == 4 else ""


def paired_table(folders: list[Path], first: str, second: str) -> tuple[str, int, int]:
    """The markdown table, the cells where ``first``'s paired mean is no worse than
    ``second``'s, and the cells with a world both reached."""
    rows: dict[tuple[str, str, int], BenchRow] = {}
    for folder in folders:
        for row in read_rows(folder / "results.csv"):
            rows.setdefault((row.world, row.method, row.seed), row)
    pairs: dict[tuple[str, str], list[tuple[float, float]]] = collections.defaultdict(list)
    for (world, method, seed), a in sorted(rows.items()):
        b = rows.get((world, second, seed))
        if method == first and b is not None and a.success and b.success:
            pairs[_cell(a)].append((a.cost_ratio, b.cost_ratio))
    lines = [f"| family | size | worlds both reach | {first} | {second} |", "|---|---|---|---|---|"]
    no_worse = 0
    for (family, size), ratios in sorted(pairs.items()):
        mean_a, mean_b = np.mean(ratios, axis=0)
        no_worse += bool(mean_a <= mean_b)
        lines.append(f"| {family} | {size or '—'} | {len(ratios)} | {mean_a:.3f} | {mean_b:.3f} |")
    return "\n".join(lines), no_worse, len(pairs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="quadnav bench output folders")
    parser.add_argument("--methods", nargs=2, required=True, metavar=("FIRST", "SECOND"))
    args = parser.parse_args()
    for folder in args.folders:
        if not (folder / "results.csv").is_file():
            parser.error(f"{str(folder)!r}: no results.csv (expected a quadnav bench output "
                         "folder)")
    try:
        table, no_worse, cells = paired_table(args.folders, *args.methods)
    except QuadnavError as exc:
        parser.error(str(exc))
    print(table)
    first, second = args.methods
    print(f"\n{first}'s paired mean ratio is no worse than {second}'s in {no_worse} of "
          f"{cells} cells")


if __name__ == "__main__":
    main()
