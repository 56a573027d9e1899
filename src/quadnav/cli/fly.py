"""``quadnav fly``: fly a planned path through RotorPy and judge the flight.

See docs/design.md, "Flight".
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from quadnav import __version__
from quadnav.cli.options import (
    add_dataclass_arguments,
    add_endpoint_options,
    add_grid_options,
    add_limit_options,
    apply_endpoints,
    dataclass_from_args,
    finite_float,
    limits_from_args,
)
from quadnav.cli.world import load_world
from quadnav.errors import QuadnavError, QuadnavWarning
from quadnav.flight import FlightSettings, fly_path, validate_path
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid, with_free_endpoints
from quadnav.io import check_output_dir, read_json, staged_directory, write_json
from quadnav.limits import ASTAR_BYTES_PER_VOXEL, check_flight, check_grid
from quadnav.planners.documents import check_path_document, read_path_document
from quadnav.planners.registry import PLANNERS
from quadnav.worlds import World

__all__ = ["PLANNERS", "load_path_document", "register"]

load_path_document = read_path_document
"""Read a path JSON (``quadnav plan`` / ``best_path.json`` layout) meant for a world."""


def register(subparsers: argparse._SubParsersAction) -> None:
    fly = subparsers.add_parser(
        "fly", help="fly a path through RotorPy (Crazyflie or Hummingbird, min-snap, SE(3) "
                    "control, optional wind)",
        description="Fly a planned path in the RotorPy simulator and judge it: collision "
                    "with the blocks for the robot radius, stopped at the goal, flight time "
                    "and distance. --vehicle picks RotorPy's parameter set (crazyflie, "
                    "hummingbird; the robot radius follows it), --wind one of its wind "
                    "models. Exit code 0 for a clean flight, 1 for a flight that "
                    "collides or misses the goal, 2 for bad input.")
    fly.add_argument("world", help="world JSON file or 'fixed'")
    source = fly.add_mutually_exclusive_group(required=True)
    source.add_argument("--path", help="path JSON as written by 'quadnav plan'")
    source.add_argument("--planner", choices=list(PLANNERS), help="plan the path now")
    source.add_argument("--run", metavar="RUN_DIR",
                        help="a training run: fly its best_path.json")
    fly.add_argument("--speed", type=finite_float, default=1.0,
                     help="mean speed asked of the trajectory, m/s; lowered when it would "
                          "need more than --max-acceleration-m-s2 (default: 1.0)")
    fly.add_argument("--output-dir", metavar="OUT_DIR", default=None,
                     help="output folder (default: WORLD_flight)")
    fly.add_argument("-o", "--output", dest="output_dir", help=argparse.SUPPRESS)
    fly.add_argument("--video", action="store_true", help="write flight.mp4")
    fly.add_argument("--gif", action="store_true", help="write flight.gif")
    fly.add_argument("--fps", type=finite_float, default=None,
                     help="frames per simulated second (default: 20 for mp4, 10 for GIF)")
    fly.add_argument("--max-frames", type=int, default=300,
                     help="at most this many frames (2..10000); more sim time plays faster "
                          "(default: 300)")
    add_grid_options(fly, from_file=True)
    fly.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_dataclass_arguments(fly, FlightSettings, exclude=("speed_m_s",))
    add_endpoint_options(fly)
    add_limit_options(fly, sim_steps=True)
    fly.set_defaults(handler=_fly)


def _grid_settings(
    args: argparse.Namespace, document: dict[str, Any] | None
) -> tuple[float, float]:
    doc = document or {}
    resolution = args.resolution if args.resolution is not None else doc.get(
        "resolution_m", PAPER_RESOLUTION_M)
    margin = args.margin if args.margin is not None else doc.get("margin_m", PAPER_MARGIN_M)
    for name, value in (("resolution_m", resolution), ("margin_m", margin)):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise QuadnavError(f"path file {name} must be a number, got {value!r}")
    return float(resolution), float(margin)


def _plan_now(planner: str, world: World, grid: VoxelGrid) -> tuple[np.ndarray, float]:
    from quadnav.planners.registry import PlanRequest, run_planner

    request = PlanRequest(grid, grid.check_free_point(world.start, "start"),
                          grid.check_free_point(world.goal, "goal"), world.start, world.goal)
    result = run_planner(planner, request)
    return result.metric_path, float(result.time_s)


def _endpoints_of_path(world: World, document: Any, source: Path) -> World:
    """``world`` with the start and goal of the path file to fly (``document``, read
    from ``source``): where the world has none (a RotorPy world file run by ``quadnav
    bench``, which drew its endpoints), those of the world the file embeds, else the
    path's first and last points; where the file embeds this very world with other
    endpoints (``quadnav plan`` or ``navigate`` run with ``--start``/``--goal``), the
    file's. ``flight.validate_path`` then holds the path to them as to any world's."""
    if not isinstance(document, dict):
        return world  # check_path_document reports the file
    embedded, path = document.get("world"), document.get("path")
    if isinstance(embedded, dict):
        try:
            planned_for = World.from_dict(embedded)
        except QuadnavError:
            return world  # check_path_document reports the file
        if (planned_for.bounds, planned_for.blocks) == (world.bounds, world.blocks):
            if ((world.start is not None and planned_for.start != world.start)
                    or (world.goal is not None and planned_for.goal != world.goal)):
                warnings.warn(f"{str(source)!r} was planned from {planned_for.start} to "
                              f"{planned_for.goal} in this world: flying those, not the "
                              f"world file's start and goal", QuadnavWarning, stacklevel=2)
            return world.with_endpoints(planned_for.start, planned_for.goal)
        start, goal = planned_for.start, planned_for.goal
    elif world.start is not None and world.goal is not None:
        return world
    elif isinstance(path, list) and len(path) >= 2:
        start, goal = path[0], path[-1]
    else:
        return world
    try:
        return world.with_endpoints(None if world.start is not None else start,
                                    None if world.goal is not None else goal)
    except QuadnavError as error:  # a malformed point: name the file it came from
        raise QuadnavError(f"{str(source)!r}: the start or goal it gives: {error}") from None


def _fly(args: argparse.Namespace) -> int:
    out = check_output_dir(args.output_dir if args.output_dir is not None
                           else f"{Path(args.world).stem}_flight")
    limits = limits_from_args(args)
    # With --path (and no --start / --goal of the user's) the path file may give them.
    world = apply_endpoints(load_world(args.world), args, required=args.path is None)
    settings = dataclass_from_args(FlightSettings(speed_m_s=args.speed), args)
    # Each frame takes matplotlib ~30 ms: 10,000 frames are 5 minutes of drawing.
    if not 2 <= args.max_frames <= 10_000:
        raise QuadnavError(f"--max-frames must be in 2..10000, got {args.max_frames}")
    if args.fps is not None and not 0 < args.fps <= 240:
        raise QuadnavError(f"--fps must be in (0, 240] frames per simulated second, "
                           f"got {args.fps}")
    document: dict[str, Any] | None = None
    raw: Any = None
    given = args.path is not None or args.run is not None
    if given:
        source = Path(args.path) if args.path is not None else Path(args.run) / "best_path.json"
        if args.run is not None and not source.is_file():
            raise QuadnavError(f"no best_path.json in run folder {args.run!r} "
                               f"(did any episode reach the goal?)")
        raw = read_json(source)
    resolution, margin = _grid_settings(args, raw if isinstance(raw, dict) else None)
    check_grid(world.lower, world.upper, resolution, limits,
               bytes_per_voxel=ASTAR_BYTES_PER_VOXEL)
    grid = VoxelGrid.from_world(world, resolution, margin)
    # An endpoint within the margin moves to a free voxel, as it did for the path's planner.
    world = with_free_endpoints(world, grid)
    if given:
        if args.path is not None and args.start is None and args.goal is None:
            world = with_free_endpoints(_endpoints_of_path(world, raw, source), grid)
        world.endpoints()  # a start and a goal, or the one-line error naming --start / --goal
        document = check_path_document(raw, source, world)
        label = str(source)
    if document is not None:
        path, search_s = document["path"], float(document.get("time_s", 0.0) or 0.0)
    else:
        path, search_s = _plan_now(args.planner, world, grid)
        label = f"{args.planner} (planned now)"

    points = validate_path(grid, world, path)
    length_m = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    check_flight(length_m, settings.speed_m_s, settings.max_acceleration_m_s2,
                 settings.sim_rate_hz, settings.settle_time_s, limits,
                 max_jerk_m_s3=settings.max_jerk_m_s3)

    progress = not args.no_progress
    result = fly_path(world, grid, path, settings, search_time_s=search_s, progress=progress)
    # flight.json, flight.csv and the figures are published together or not at all.
    with staged_directory(out) as stage:
        written = _write_outputs(args, world, result, stage, progress)
        write_json(stage / "flight.json", {
            "quadnav_version": __version__,
            "world": world.to_dict(),
            "source": label,
            "resolution_m": grid.resolution,
            "margin_m": grid.margin,
            "settings": settings.to_dict(),
            "result": result.to_dict(),
        })
    print(f"{label}: {result.verdict()}")
    print(f"wrote {out}/ ({', '.join(['flight.json', *written])})")
    return 0 if result.success else 1


def _write_outputs(args: argparse.Namespace, world: World, result: Any, out: Path,
                   progress: bool) -> list[str]:
    from quadnav.flight.outputs import save_plots, write_animation, write_csv

    write_csv(result.data, out / "flight.csv")
    names = ["flight.csv", *(p.name for p in save_plots(world, result, out))]
    for wanted, name, fps in ((args.video, "flight.mp4", 20.0), (args.gif, "flight.gif", 10.0)):
        if wanted:
            write_animation(world, result, out / name, fps=args.fps or fps,
                            max_frames=args.max_frames if name.endswith("mp4")
                            else min(args.max_frames, 150), progress=progress)
            names.append(name)
    return names
