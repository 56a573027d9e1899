"""`quadnav bench --worlds random:paper:200 --methods astar,dstar-lite` end to end.

Target (issue 9): under 30 s on 2 cores. Runs the command as a user would (a fresh
process, into an empty folder), with ``--jobs 1`` and ``--jobs 2``, and reports
the wall time against the target, rows per second, and the share of the rows'
time spent in each method (from the ``wall_s`` column) and outside the rows
(start-up, world generation, grids and A* optima, CSV, figures). A third run into
the same folder measures a resume (every row kept).

    .venv/bin/python benchmarks/bench_bench.py [--worlds random:paper:200] [--jobs 1,2]
"""

from __future__ import annotations

import argparse
import csv
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

TARGET_S = 30.0


def _run(worlds: str, methods: str, out: Path, jobs: int) -> float:
    quadnav = Path(sys.executable).with_name("quadnav")
    began = time.perf_counter()
    subprocess.run([str(quadnav), "bench", "--worlds", worlds, "--methods", methods,
                    "--output-dir", str(out), "--jobs", str(jobs), "--no-progress"],
                   check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", default="random:paper:200")
    parser.add_argument("--methods", default="astar,dstar-lite")
    parser.add_argument("--jobs", default="1,2", help="comma-separated job counts to time")
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_bench_"))
    try:
        print(f"quadnav bench --worlds {args.worlds} --methods {args.methods}")
        print("| jobs | wall (s) | ÷ 30 s target | rows/s | rows | share of row time per "
              "method | rows' share of wall |")
        print("|---|---|---|---|---|---|---|")
        for jobs in (int(j) for j in args.jobs.split(",")):
            out = root / f"jobs{jobs}"
            wall = _run(args.worlds, args.methods, out, jobs)
            with (out / "results.csv").open() as handle:
                rows = list(csv.DictReader(handle))
            per_method: dict[str, float] = defaultdict(float)
            for row in rows:
                per_method[row["method"]] += float(row["wall_s"])
            busy = sum(per_method.values())
            shares = ", ".join(f"{m} {100 * t / busy:.0f} %" for m, t in per_method.items())
            print(f"| {jobs} | {wall:.1f} | {wall / TARGET_S:.2f} | {len(rows) / wall:.1f} "
                  f"| {len(rows)} | {shares} | {100 * busy / (wall * jobs):.0f} % of "
                  f"{jobs} core(s) |")
        resume = _run(args.worlds, args.methods, out, jobs)
        print(f"\nresume into the last folder (every row kept): {resume:.1f} s "
              f"({resume / TARGET_S:.2f} of the target)")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
