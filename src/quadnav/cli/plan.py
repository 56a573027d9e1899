"""``quadnav plan``: plan a path through a world and write it as JSON and PNG."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from quadnav import __version__
from quadnav.cli.options import finite_float
from quadnav.cli.world import load_world
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid
from quadnav.io import write_json
from quadnav.planners import PlanResult, astar, dijkstra

__all__ = ["PLANNERS", "register"]

PLANNERS: dict[str, Callable[..., PlanResult]] = {"astar": astar, "dijkstra": dijkstra}
"""Full-knowledge planners by CLI name."""


def register(subparsers: argparse._SubParsersAction) -> None:
    plan = subparsers.add_parser("plan", help="plan a path through a world")
    plan.add_argument("world", help="world JSON file or 'fixed'")
    plan.add_argument("--planner", choices=list(PLANNERS), default="astar",
                      help="planner (default: astar)")
    plan.add_argument("--resolution", type=finite_float, default=PAPER_RESOLUTION_M,
                      help="voxel size, m (default: 0.25)")
    plan.add_argument("--margin", type=finite_float, default=PAPER_MARGIN_M,
                      help="obstacle inflation, m (default: 0.2)")
    plan.add_argument("-o", "--output", default=None,
                      help="path JSON (default: WORLD_PLANNER.json); the PNG goes beside it")
    plan.add_argument("--no-png", action="store_true", help="do not draw the PNG")
    plan.set_defaults(handler=_plan)


def _plan(args: argparse.Namespace) -> int:
    world = load_world(args.world)
    grid = VoxelGrid.from_world(world, args.resolution, args.margin)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    result = PLANNERS[args.planner](
        grid, start, goal, start_point=world.start, goal_point=world.goal
    )
    output = Path(args.output or f"{Path(args.world).stem}_{args.planner}.json")
    document = {
        "quadnav_version": __version__,
        "world": world.to_dict(),
        "resolution_m": grid.resolution,
        "margin_m": grid.margin,
        **result.to_dict(),
    }
    png = output.with_suffix(".png")
    if not args.no_png:
        from quadnav.plots import plot_world, save_figure

        title = f"{args.planner}: {result.cost:.2f} voxels ({result.cost_m:.2f} m)"
        save_figure(plot_world(world, grid=grid, paths={args.planner: result.metric_path},
                               title=title), png)
    write_json(output, document)
    print(f"{args.planner}: cost {result.cost:.4f} voxels ({result.cost_m:.3f} m), "
          f"{result.num_steps} steps, {result.nodes_expanded} nodes expanded in "
          f"{result.time_s * 1e3:.2f} ms")
    print(f"wrote {output}" + ("" if args.no_png else f" and {png}"))
    return 0
