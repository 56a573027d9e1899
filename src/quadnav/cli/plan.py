"""``quadnav plan``: plan a path through a world and write it as JSON and PNG."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from quadnav import __version__
from quadnav.cli.options import (
    add_endpoint_options,
    apply_endpoints,
    finite_float,
    positive_int,
)
from quadnav.cli.world import load_world
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid
from quadnav.io import write_json
from quadnav.planners import DStarLiteResult, PlanResult, astar, dijkstra, dstar_lite
from quadnav.planners.dstar_lite import warm_up as warm_up_dstar_lite
from quadnav.sensing import PAPER_RAY_RANGE
from quadnav.worlds import World

__all__ = ["PLANNERS", "register"]

PLANNERS: dict[str, Callable[..., PlanResult]] = {"astar": astar, "dijkstra": dijkstra}
"""Full-knowledge planners by CLI name."""


def register(subparsers: argparse._SubParsersAction) -> None:
    plan = subparsers.add_parser("plan", help="plan a path through a world")
    plan.add_argument("world", help="world JSON file or 'fixed'")
    plan.add_argument("--planner", choices=[*PLANNERS, "dstar-lite"], default="astar",
                      help="planner (default: astar); dstar-lite navigates the unknown world "
                           "with limited perception")
    plan.add_argument("--heuristic", choices=["euclidean", "octile"], default=None,
                      help="A* and D* Lite heuristic: the 3D octile distance (exact on an "
                           "empty grid, fewest expansions) or the paper's Euclidean distance; "
                           "both give the optimum (default: octile for astar, euclidean for "
                           "dstar-lite)")
    plan.add_argument("--resolution", type=finite_float, default=PAPER_RESOLUTION_M,
                      help="voxel size, m (default: 0.25)")
    plan.add_argument("--margin", type=finite_float, default=PAPER_MARGIN_M,
                      help="obstacle inflation, m (default: 0.2)")
    plan.add_argument("-o", "--output", default=None,
                      help="path JSON (default: WORLD_PLANNER.json); the PNG goes beside it")
    plan.add_argument("--no-png", action="store_true", help="do not draw the PNG")
    plan.add_argument("--sensor", choices=["rays14", "sphere"], default="rays14",
                      help="dstar-lite sensor: the learner's 14 rays, or every voxel within "
                           "the range (default: rays14)")
    plan.add_argument("--sensor-range", type=positive_int, default=PAPER_RAY_RANGE,
                      help="dstar-lite sensor range, voxels (default: 20, the paper's)")
    add_endpoint_options(plan)
    plan.set_defaults(handler=_plan)


def _plan(args: argparse.Namespace) -> int:
    world = apply_endpoints(load_world(args.world), args)
    grid = VoxelGrid.from_world(world, args.resolution, args.margin)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    output = Path(args.output or f"{Path(args.world).stem}_{args.planner}.json")
    png = None if args.no_png else output.with_suffix(".png")
    plan = _plan_dstar_lite if args.planner == "dstar-lite" else _plan_known_map
    result, summary = plan(args, world, grid, start, goal, png)
    # The PNG (if any) is written first: a failure there leaves no JSON behind.
    write_json(output, {
        "quadnav_version": __version__,
        "world": world.to_dict(),
        "resolution_m": grid.resolution,
        "margin_m": grid.margin,
        **result.to_dict(),
    })
    print(summary)
    print(f"wrote {output}" + ("" if png is None else f" and {png}"))
    return 0


def _plan_known_map(args: argparse.Namespace, world: World, grid: VoxelGrid,
                    start: tuple[int, int, int], goal: tuple[int, int, int],
                    png: Path | None) -> tuple[PlanResult, str]:
    options = {"heuristic": args.heuristic or "octile"} if args.planner == "astar" else {}
    result = PLANNERS[args.planner](
        grid, start, goal, start_point=world.start, goal_point=world.goal, **options
    )
    if png is not None:
        from quadnav.plots import plot_world, save_figure

        title = f"{args.planner}: {result.cost:.2f} voxels ({result.cost_m:.2f} m)"
        save_figure(plot_world(world, grid=grid, paths={args.planner: result.metric_path},
                               title=title), png)
    return result, (f"{args.planner}: cost {result.cost:.4f} voxels ({result.cost_m:.3f} m), "
                    f"{result.num_steps} steps, {result.nodes_expanded} nodes expanded in "
                    f"{result.time_s * 1e3:.2f} ms")


def _plan_dstar_lite(args: argparse.Namespace, world: World, grid: VoxelGrid,
                     start: tuple[int, int, int], goal: tuple[int, int, int],
                     png: Path | None) -> tuple[DStarLiteResult, str]:
    warm_up_dstar_lite()  # so that the printed time is planning, not numba's first call
    result = dstar_lite(grid, start, goal, sensor=args.sensor, sensor_range=args.sensor_range,
                        heuristic=args.heuristic or "euclidean", start_point=world.start,
                        goal_point=world.goal)
    label = f"dstar-lite ({args.sensor}, R={args.sensor_range})"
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
    return result, (
        f"{label}: travelled cost {result.cost:.4f} voxels ({result.cost_m:.3f} m), "
        f"cost ÷ A* optimal {result.cost_ratio:.4f} (A* {result.optimal_cost:.4f} voxels), "
        f"{result.replans} replans, {result.collisions} collisions, {result.num_steps} steps, "
        f"{result.nodes_expanded} nodes expanded in {result.time_s * 1e3:.2f} ms planning")
