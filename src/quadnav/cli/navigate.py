"""``quadnav navigate``: fly the generalist agent through a world it has never seen."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadnav.cli.options import (
    add_endpoint_options,
    add_grid_options,
    add_limit_options,
    positive_int,
)
from quadnav.cli.world import path_problem

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    navigate = subparsers.add_parser(
        "navigate", help="navigate a world with the generalist agent",
        description="Run the generalist agent (14 rays, belief map; never the true map) from "
                    "the start to the goal. Prints success, collisions, cost and cost ÷ the "
                    "A* optimum; writes the path JSON (for 'quadnav fly --path') and a PNG. "
                    "A goal walled off from the start is flown too (the agent may prove it "
                    "unreachable). Exit 0 when the goal is reached, 1 when not, 2 on bad "
                    "input.")
    navigate.add_argument("world", help="world JSON file or 'fixed'")
    navigate.add_argument("--agent", default="default",
                          help="a run folder, a weights file, or 'default' (the shipped agent)")
    navigate.add_argument("--max-steps", type=positive_int, default=None,
                          help="step budget (default: 500, or 10× the optimal step count "
                               "when larger)")
    add_grid_options(navigate)
    navigate.add_argument("-o", "--output", default=None,
                          help="path JSON (default: WORLD_generalist.json); the PNG beside it")
    navigate.add_argument("--no-png", action="store_true", help="do not draw the PNG")
    add_endpoint_options(navigate)
    add_limit_options(navigate)
    navigate.set_defaults(handler=_navigate)


def _navigate(args: argparse.Namespace) -> int:
    import numpy as np

    from quadnav.agents.generalist import load_generalist
    from quadnav.errors import NoPathError
    from quadnav.io import staged_files
    from quadnav.limits import GENERALIST_BYTES_PER_VOXEL
    from quadnav.planners import PlanResult, astar

    problem = path_problem(args, f"{Path(args.world).stem}_generalist.json",
                           bytes_per_voxel=GENERALIST_BYTES_PER_VOXEL,
                           what="the grid and the agent's belief and plan")
    output, world, grid = problem.output, problem.world, problem.grid
    start, goal = problem.start, problem.goal
    agent = load_generalist(args.agent)
    try:
        optimum: PlanResult | None = astar(grid, start, goal)
    except NoPathError:  # the goal is walled off: the agent is flown all the same
        optimum = None
    budget = args.max_steps or max(500, 10 * (optimum.num_steps if optimum else 0))
    task = _Task(grid, start, goal)
    episode = agent.run_episode(task, budget)
    # A bump leaves the robot in place: the flown path has no repeated voxels.
    voxels = episode.voxel_path
    keep = np.concatenate([[True], np.any(np.diff(voxels, axis=0) != 0, axis=1)])
    result = PlanResult.from_voxels(grid, voxels[keep], "generalist", start_point=world.start,
                                    goal_point=world.goal if episode.reached_goal else None,
                                    time_s=episode.decision_seconds)
    ratio = (None if optimum is None or not episode.reached_goal
             else result.cost / optimum.cost if optimum.cost > 0 else 1.0)
    png = None if args.no_png else output.with_suffix(".png")
    with staged_files(output, png) as (staged_json, staged_png):
        assert staged_json is not None
        _write(staged_json, staged_png, world, grid, result, optimum, episode, ratio,
               str(args.agent))
    if optimum is None:
        versus = "A* finds no path either (the goal is walled off)"
    elif ratio is None:
        versus = f"A* optimal {optimum.cost:.4f} voxels"
    else:
        versus = f"cost ÷ A* optimal {ratio:.4f} (A* {optimum.cost:.4f} voxels)"
    print(f"generalist: {_verdict(episode)} in {episode.steps} steps (budget {budget}), "
          f"{episode.collisions} collisions, cost {result.cost:.4f} voxels "
          f"({result.cost_m:.3f} m), {versus}, "
          + (f"{1e3 * episode.decision_seconds / episode.steps:.3f} ms a decision"
             if episode.steps else "no decision needed"))
    print(f"wrote {output}" + ("" if png is None else f" and {png}"))
    return 0 if episode.reached_goal else 1


def _verdict(episode: Any) -> str:
    return ("reached the goal" if episode.reached_goal else
            "proved the goal unreachable" if episode.proved_unreachable else
            "did not reach the goal")


def _write(output: Path, png: Path | None, world: Any, grid: Any, result: Any, optimum: Any,
           episode: Any, ratio: float | None, agent: str) -> None:
    """The path document and (unless ``png`` is None) its picture; ``optimum`` is None
    where A* finds no path, ``ratio`` None unless the goal was reached."""
    from quadnav.planners.documents import write_path_document

    if png is not None:
        from quadnav.plots import plot_world, save_figure

        versus = (f" = {ratio:.3f} × A*" if ratio is not None else
                  ", no path on the full map" if optimum is None else "")
        title = (f"generalist: {_verdict(episode)}, {result.cost:.2f} voxels{versus}, "
                 f"{episode.collisions} collisions")
        fig = plot_world(world, grid=grid, paths={"generalist": result.metric_path}, title=title)
        ax = fig.axes[0]
        if optimum is not None:
            ax.plot(*optimum.metric_path.T, "--", color="tab:green", lw=1.5,
                    label="A* optimal (full map)")
        ax.legend(loc="upper left", fontsize=8)
        save_figure(fig, png)
    write_path_document(output, world, grid, result, agent=agent,
                        reached_goal=episode.reached_goal, collisions=episode.collisions,
                        steps=episode.steps, failure=episode.failure,
                        optimal_cost_voxels=None if optimum is None else optimum.cost,
                        cost_ratio=ratio)


class _Task:
    """The grid, start and goal an agent needs (a NavigationTask without its tables)."""

    def __init__(self, grid: object, start: tuple[int, int, int],
                 goal: tuple[int, int, int]) -> None:
        self.grid, self.start, self.goal = grid, start, goal
