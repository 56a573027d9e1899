"""What every benchmarked method is given and what it returns, and the interface it has.

A method is anything with a ``name``, a ``settings()`` string (recorded in each
row: the preset, the sensor...) and ``run(problem, seed) -> Episode``. Every
method gets the same :class:`Problem`: the world, its grid at the benchmark's
resolution and margin, the start and goal voxels, the full-map optimum and the
step budget; it returns what the robot did as an :class:`Episode`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from quadnav.errors import InvalidPointError, NoPathError
from quadnav.grid import VoxelGrid, with_free_endpoints
from quadnav.planners import PlanResult, astar
from quadnav.worlds import World

if TYPE_CHECKING:
    from quadnav.navigation import NavigationTask

__all__ = ["BUDGET_FACTOR", "PAPER_STEP_BUDGET", "Episode", "Method", "Problem", "step_budget"]

Index = tuple[int, int, int]
PAPER_STEP_BUDGET = 500
"""The paper's step limit per episode."""
BUDGET_FACTOR = 10
"""The budget is at least this many times the optimal step count: D* Lite with the
paper's rays needs up to 9.4× the optimal steps on worlds with stacked floors, and a
tighter budget would measure the budget rather than the method."""


def step_budget(optimal_steps: int | None, override: int | None = None) -> int:
    """The step budget of a world: ``override``, else ``max(500, 10 × optimal steps)``.

    >>> step_budget(16), step_budget(80), step_budget(80, override=30)
    (500, 800, 30)
    """
    if override is not None:
        return int(override)
    return max(PAPER_STEP_BUDGET, BUDGET_FACTOR * (optimal_steps or 0))


@dataclass(frozen=True, eq=False)
class Problem:
    """One world as every method sees it.

    Attributes
    ----------
    world
        The world (m), with its start and goal.
    grid
        Its inflated occupancy at the benchmark's resolution and margin.
    start, goal
        Voxel indices of the world's start and goal.
    optimal
        The A* optimum with full knowledge of the map (None when no path exists).
    max_steps
        Decisions allowed (moves and collisions).
    """

    world: World
    grid: VoxelGrid
    start: Index
    goal: Index
    optimal: PlanResult | None
    max_steps: int

    @classmethod
    def from_world(cls, world: World, resolution: float, margin: float,
                   max_steps: int | None = None) -> Problem:
        """Voxelise ``world``, check its endpoints and plan the optimum."""
        if world.start is None or world.goal is None:
            raise InvalidPointError(f"world {world.name!r} has no start or goal; "
                                    "give them with --start/--goal")
        grid = VoxelGrid.from_world(world, resolution, margin)
        world = with_free_endpoints(world, grid, warn=False)  # as parse_worlds moved them
        start = grid.check_free_point(world.start, "start")
        goal = grid.check_free_point(world.goal, "goal")
        try:
            optimal: PlanResult | None = astar(grid, start, goal, start_point=world.start,
                                               goal_point=world.goal)
        except NoPathError:
            optimal = None
        budget = step_budget(None if optimal is None else optimal.num_steps, max_steps)
        return cls(world, grid, start, goal, optimal, budget)

    @cached_property
    def task(self) -> NavigationTask:
        """The paper's navigation task on this world and grid (its 14-ray table)."""
        from quadnav.agents import LearnerSettings

        settings = LearnerSettings.paper(resolution=self.grid.resolution,
                                         margin=self.grid.margin)
        return settings.make_task(self.world)

    def metric_path(self, voxel_path: np.ndarray, reached: bool) -> np.ndarray:
        """Voxel centres (m), with the world's exact start, and goal when reached."""
        points = self.grid.index_to_point(np.asarray(voxel_path).reshape(-1, 3))
        if len(points):
            points[0] = self.world.start
            if reached:
                points[-1] = self.world.goal
        return points


@dataclass(frozen=True, eq=False)
class Episode:
    """What a method did on one problem.

    Attributes
    ----------
    voxel_path
        ``(n, 3)`` voxels travelled, start first (collisions add none).
    steps
        Decisions taken: moves and collisions (a full-map planner: its path's moves).
    collisions
        Moves into an obstacle (the robot stayed where it was).
    reached_goal
        Whether the robot reached the goal within the budget.
    decision_seconds
        Time spent choosing moves, s (a planner's searches; an agent's forward passes).
    failure
        Why the goal was not reached: ``budget``, ``no path``, ``collision``,
        ``loop``, ``boxed in``; empty on success.
    train_seconds
        Time spent learning on this world before the rollout, s.
    """

    voxel_path: np.ndarray
    steps: int
    collisions: int
    reached_goal: bool
    decision_seconds: float
    failure: str = ""
    train_seconds: float = 0.0

    @classmethod
    def from_agent(cls, episode: Any) -> Episode:
        """An :class:`Episode` from any object with the episode attributes."""
        reached = bool(episode.reached_goal)
        return cls(np.asarray(episode.voxel_path, dtype=np.int64).reshape(-1, 3),
                   int(episode.steps), int(episode.collisions), reached,
                   float(episode.decision_seconds), "" if reached else
                   str(getattr(episode, "failure", "") or "budget"),
                   float(getattr(episode, "train_seconds", 0.0)))


class Method(Protocol):
    """The interface of a benchmarked method."""

    @property
    def name(self) -> str:
        """The method's column value: ``NAME`` or ``NAME:OPTION``."""
        ...

    def settings(self) -> str:
        """What the row records about this method's configuration."""
        ...

    def run(self, problem: Problem, seed: int) -> Episode:
        """Navigate ``problem`` once; ``seed`` seeds whatever is random."""
        ...
