"""Fly the successful paths of a ``quadnav bench --fly`` folder again under other flight
settings, and count clean flights per method against the folder's own verdicts.

    python benchmarks/refly_bench_paths.py runs/bench-generalist-fly-paper \\
        --tracking-margin-m 0.1 --jobs 2
    python benchmarks/refly_bench_paths.py runs/bench-generalist-fly-paper \\
        --methods generalist --output /tmp/refly.csv --only-unclean-in /tmp/refly.csv

Each row's world and path are the folder's (``worlds/``, ``paths/``); the grid is
the bench's (its ``bench.json`` resolution and margin). Only the flight settings
given here change.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import csv
import json
from pathlib import Path
from typing import Any

import numpy as np


def _fly(job: tuple[str, str, str, float, float, dict[str, Any]]) -> tuple[str, str, int]:
    from quadnav.bench.problem import Problem
    from quadnav.bench.runner import path_file, world_file
    from quadnav.flight import FlightSettings, TrajectoryError, fly_path
    from quadnav.worlds import World

    folder, world_name, method, resolution, margin, settings = job
    out = Path(folder)
    world = World.from_file(world_file(out, world_name))
    source = next(path_file(out, (world_name, method, 0)).parent.glob(f"*{method}*"))
    path = np.array(json.loads(source.read_text())["path"])
    problem = Problem.from_world(world, resolution, margin, None)
    try:
        flight = fly_path(problem.world, problem.grid, path, FlightSettings(**settings))
    except TrajectoryError:
        return world_name, method, 0
    return world_name, method, int(flight.success)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="a quadnav bench --fly output folder")
    parser.add_argument("--tracking-margin-m", type=float, default=None)
    parser.add_argument("--speed-m-s", type=float, default=None)
    parser.add_argument("--max-acceleration-m-s2", type=float, default=None)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--methods", nargs="+", default=None,
                        help="fly only these methods' paths (default: all)")
    parser.add_argument("--only-unclean-in", default=None, metavar="CSV",
                        help="fly only the flights an earlier --output CSV judged not clean")
    parser.add_argument("--output", default=None, metavar="CSV",
                        help="write each flight's verdict (world, method, flight_success)")
    args = parser.parse_args()
    if args.jobs < 1:
        parser.error(f"--jobs must be 1 or more, got {args.jobs}")
    for name, file in (("folder", Path(args.folder) / "bench.json"),
                       ("--only-unclean-in", args.only_unclean_in)):
        if file is not None and not Path(file).is_file():
            parser.error(f"{name}: no file {str(file)!r}"
                         + (" (expected a quadnav bench --fly output folder)"
                            if name == "folder" else ""))
    settings = {k: v for k, v in {"tracking_margin_m": args.tracking_margin_m,
                                  "speed_m_s": args.speed_m_s,
                                  "max_acceleration_m_s2": args.max_acceleration_m_s2}.items()
                if v is not None}
    folder = Path(args.folder)
    bench = json.loads((folder / "bench.json").read_text())
    rows = [r for r in csv.DictReader((folder / "results.csv").open())
            if r["success"] == "1" and r.get("flight_success", "") != ""
            and (args.methods is None or r["method"] in args.methods)]
    if not rows:
        parser.error(f"no successful flown paths in {args.folder!r}"
                     + (f" for the methods {args.methods}" if args.methods else ""))
    if args.only_unclean_in:
        unclean = {(r["world"], r["method"]) for r in
                   csv.DictReader(Path(args.only_unclean_in).open())
                   if r["flight_success"] == "0"}
        rows = [r for r in rows if (r["world"], r["method"]) in unclean]
    jobs = [(str(folder), r["world"], r["method"], float(bench["resolution_m"]),
             float(bench["margin_m"]), settings) for r in rows]
    before = {(r["world"], r["method"]): int(r["flight_success"]) for r in rows}
    with concurrent.futures.ProcessPoolExecutor(max_workers=args.jobs) as pool:
        after = {(w, m): ok for w, m, ok in pool.map(_fly, jobs, chunksize=4)}
    counts: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0, 0, 0, 0])
    for key, ok in after.items():
        c = counts[key[1]]
        c[0] += 1
        c[1] += before[key]
        c[2] += ok
        c[3] += ok and not before[key]
        c[4] += before[key] and not ok
    if args.output:
        from quadnav.io import atomic_write_text

        lines = ["world,method,flight_success"] + [f"{w},{m},{ok}" for (w, m), ok in
                                                  sorted(after.items())]
        atomic_write_text(args.output, "\n".join(lines) + "\n")
    print(f"flight settings: {settings or 'defaults'}")
    print("| method | flights | clean before | clean now | became clean | no longer clean |")
    print("|---|---|---|---|---|---|")
    for method, (n, was, now, gained, lost) in counts.items():
        print(f"| {method} | {n} | {was} ({100 * was / n:.1f} %) | {now} ({100 * now / n:.1f} %)"
              f" | {gained} | {lost} |")


if __name__ == "__main__":
    main()
