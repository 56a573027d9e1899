"""``quadnav plan``: plan a path through a world and write it as JSON and PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadnav.cli.options import (
    add_endpoint_options,
    add_grid_options,
    add_limit_options,
    positive_int,
)
from quadnav.cli.world import path_problem
from quadnav.grid import VoxelGrid
from quadnav.io import staged_files
from quadnav.limits import ASTAR_BYTES_PER_VOXEL, DSTAR_BYTES_PER_VOXEL
from quadnav.planners import DStarLiteResult, PlanResult
from quadnav.planners.documents import write_path_document
from quadnav.planners.registry import PLANNERS, PlanRequest, run_planner
from quadnav.sensing import PAPER_RAY_RANGE
from quadnav.worlds import World

__all__ = ["PLANNERS", "register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    plan = subparsers.add_parser("plan", help="plan a path through a world")
    plan.add_argument("world", help="world JSON file or 'fixed'")
    plan.add_argument("--planner", choices=list(PLANNERS), default="astar",
                      help="planner (default: astar): "
                           + "; ".join(f"{p.name}: {p.summary}" for p in PLANNERS.values()))
    plan.add_argument("--heuristic", choices=["euclidean", "octile"], default=None,
                      help="A* and D* Lite heuristic: the 3D octile distance (exact on an "
                           "empty grid, fewest expansions) or the paper's Euclidean distance; "
                           "both give the optimum (default: octile for astar, euclidean for "
                           "dstar-lite)")
    add_grid_options(plan)
    plan.add_argument("-o", "--output", default=None,
                      help="path JSON (default: WORLD_PLANNER.json); the PNG goes beside it")
    plan.add_argument("--no-png", action="store_true", help="do not draw the PNG")
    plan.add_argument("--sensor", choices=["rays14", "sphere"], default="rays14",
                      help="dstar-lite sensor: the learner's 14 rays, or every voxel within "
                           "the range (default: rays14)")
    plan.add_argument("--sensor-range", type=positive_int, default=PAPER_RAY_RANGE,
                      help="dstar-lite sensor range, voxels (default: 20, the paper's)")
    add_endpoint_options(plan)
    add_limit_options(plan)
    plan.set_defaults(handler=_plan)


def _plan(args: argparse.Namespace) -> int:
    problem = path_problem(
        args, f"{Path(args.world).stem}_{args.planner}.json",
        bytes_per_voxel=DSTAR_BYTES_PER_VOXEL if args.planner == "dstar-lite"
        else ASTAR_BYTES_PER_VOXEL, what=f"the grid and {args.planner}'s arrays")
    output, world, grid = problem.output, problem.world, problem.grid
    request = PlanRequest(grid, problem.start, problem.goal, world.start, world.goal,
                          heuristic=args.heuristic, sensor=args.sensor,
                          sensor_range=args.sensor_range)
    png = None if args.no_png else output.with_suffix(".png")
    result = run_planner(args.planner, request)
    # The JSON and the PNG are published together or not at all.
    with staged_files(output, png) as (staged_json, staged_png):
        if isinstance(result, DStarLiteResult):
            label = f"dstar-lite ({args.sensor}, R={args.sensor_range})"
            summary = _describe_navigation(label, result, world, grid, staged_png)
        else:
            summary = _describe_plan(args.planner, result, world, grid, staged_png)
        assert staged_json is not None
        write_path_document(staged_json, world, grid, result)
    print(summary)
    print(f"wrote {output}" + ("" if png is None else f" and {png}"))
    return 0


def _describe_plan(label: str, result: PlanResult, world: World, grid: VoxelGrid,
                   png: Path | None) -> str:
    if png is not None:
        from quadnav.plots import plot_world, save_figure

        title = f"{label}: {result.cost:.2f} voxels ({result.cost_m:.2f} m)"
        save_figure(plot_world(world, grid=grid, paths={label: result.metric_path},
                               title=title), png)
    return (f"{label}: cost {result.cost:.4f} voxels ({result.cost_m:.3f} m), "
            f"{result.num_steps} steps, {result.nodes_expanded} nodes expanded in "
            f"{result.time_s * 1e3:.2f} ms")


def _describe_navigation(label: str, result: DStarLiteResult, world: World, grid: VoxelGrid,
                         png: Path | None) -> str:
    if png is not None:
        from quadnav.plots import plot_world, save_figure

        title = (f"{label}: travelled {result.cost:.2f} voxels, "
                 f"{result.cost_ratio:.3f} × A* optimal, {result.replans} replans")
        fig = plot_world(world, grid=grid, paths={"D* Lite, travelled": result.metric_path},
                         title=title)
        ax = fig.axes[0]
        ax.plot(*result.optimal_metric_path.T, "--", color="tab:green", lw=1.5,
                label="A* optimal (full map)")
        ax.legend(loc="upper left", fontsize=8)
        save_figure(fig, png)
    return (
        f"{label}: travelled cost {result.cost:.4f} voxels ({result.cost_m:.3f} m), "
        f"cost ÷ A* optimal {result.cost_ratio:.4f} (A* {result.optimal_cost:.4f} voxels), "
        f"{result.replans} replans, {result.collisions} collisions, {result.num_steps} steps, "
        f"{result.nodes_expanded} nodes expanded in {result.time_s * 1e3:.2f} ms planning")
