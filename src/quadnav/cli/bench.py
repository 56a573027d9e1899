"""``quadnav bench``: every method on the same worlds, side by side (results, summary, figures)."""

from __future__ import annotations

import argparse
import sys

from quadnav.cli.options import (
    add_endpoint_options,
    add_grid_options,
    add_limit_options,
    limits_from_args,
    positive_int,
)
from quadnav.io import check_output_dir

__all__ = ["DEFAULT_METHODS", "register"]

DEFAULT_METHODS = "astar,dstar-lite"


def register(subparsers: argparse._SubParsersAction) -> None:
    from quadnav.bench.methods import METHODS

    parser = subparsers.add_parser(
        "bench", help="benchmark methods side by side on many worlds",
        description="Run every method on every world (and seed) with the same start, goal, "
                    "grid and step budget; write OUT/results.csv (one row per world, method "
                    "and seed), OUT/summary.md and summary.csv (per family and method) and "
                    "the figures cost_ratio.png, success.png and gallery.png. A rerun into "
                    "the same OUT keeps the rows it holds and computes only the others.",
    )
    parser.add_argument("--worlds", required=True, metavar="DIR|FILE|SUITE",
                        help="directories of world JSON files (their subfolders too: "
                             "city/03.json is a city), world files and suites "
                             "FAMILY:SIZE:N[:SEED], joined by commas (e.g. random:paper:200 "
                             "or worlds/,extra.json); worlds without a start and goal get "
                             "seeded, connected, far-apart ones")
    parser.add_argument("--methods", default=DEFAULT_METHODS, metavar="M1,M2,...",
                        help=f"methods, NAME or NAME:OPTION, from {', '.join(METHODS)} "
                             f"(default: {DEFAULT_METHODS})")
    parser.add_argument("--output-dir", required=True, metavar="OUT",
                        help="folder of the results, summary and figures")
    parser.add_argument("--seeds", type=positive_int, default=1,
                        help="seeds 0..K-1 per world and method (default: 1)")
    parser.add_argument("--jobs", type=positive_int, default=1,
                        help="rows at once; results do not depend on it (default: 1)")
    parser.add_argument("--engine", choices=["process", "ray"], default="process",
                        help="a local process pool of --jobs workers, or Ray tasks (a local "
                             "cluster of --jobs CPUs or the one RAY_ADDRESS names) "
                             "(default: process)")
    parser.add_argument("--fly", action="store_true",
                        help="fly every successful path through RotorPy; adds flight_* columns")
    parser.add_argument("--agent", default=None, metavar="PATH",
                        help="trained agent file for the sb3 and generalist methods")
    parser.add_argument("--max-steps", type=positive_int, default=None,
                        help="step budget of every row (default: max(500, 10 x the optimal "
                             "step count))")
    add_grid_options(parser)
    bar = parser.add_mutually_exclusive_group()
    bar.add_argument("--progress", action="store_true", default=None,
                     help="a progress bar over rows on stderr (default: on a terminal)")
    bar.add_argument("--no-progress", dest="progress", action="store_false",
                     help="no progress bar")
    add_endpoint_options(parser)
    add_limit_options(parser)
    parser.set_defaults(handler=_bench)


def _bench(args: argparse.Namespace) -> int:
    from quadnav.bench import make_method, parse_worlds, run_bench, write_report
    from quadnav.bench.suites import BenchError

    check_output_dir(args.output_dir)
    specs = [s.strip() for s in args.methods.split(",") if s.strip()]
    if not specs:
        raise BenchError(f"--methods {args.methods!r} names no method")
    methods = [make_method(s, agent=args.agent) for s in specs]
    worlds = parse_worlds(args.worlds, resolution=args.resolution, margin=args.margin,
                          start=args.start, goal=args.goal, limits=limits_from_args(args))
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    result = run_bench(worlds, methods, args.output_dir, seeds=args.seeds, jobs=args.jobs,
                       engine=args.engine, resolution=args.resolution, margin=args.margin,
                       max_steps=args.max_steps, fly=args.fly, progress=progress)
    files = write_report(result.output_dir, result.rows, [m.name for m in methods])
    print((result.output_dir / "summary.md").read_text(), end="")
    print(f"{result.computed} rows computed, {result.kept} kept from an earlier run; wrote "
          f"{result.output_dir}/results.csv and " + ", ".join(f.name for f in files))
    return 0
