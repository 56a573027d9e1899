"""The navigation problem on one world: grid, sensor, start, goal and its transition table.

:class:`NavigationTask` owns the rules (docs/design.md, "Rules"). Its
:class:`TransitionTable` holds, for every voxel (flat, C-order index) and each of
the 27 actions of :data:`~quadnav.grid.ACTIONS`, the next voxel, the full reward,
the collision, goal and terminal flags and whether the robot's own rays show the
move blocked, all computed by :func:`quadnav.navigation.rules.fill_rows`. Rows
are filled on first use, so a fresh random world per episode pays only for the
voxels the robot visits; :meth:`TransitionTable.fill_all` fills every free voxel.

The robot knows its position and the goal and senses the world only through the
14 rays; it never reads the map. A state is 20 numbers: position index (3), the
14 ray readings, goal index (3).

>>> from quadnav.worlds import paper_world
>>> task = NavigationTask.from_world(paper_world())
>>> task.start, task.goal
((2, 2, 2), (16, 8, 6))
>>> task.step(task.start, 26).collided  # (+1, +1, +1) runs into the first pillar
True
>>> outcome = task.step(task.start, 22)  # the move (+1, 0, 0)
>>> outcome.next_index, round(outcome.reward, 2)
((3, 2, 2), 5.6)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from quadnav.errors import QuadnavError
from quadnav.grid import ACTIONS, IndexLike, VoxelGrid, action_set, with_free_endpoints
from quadnav.navigation.rules import RAY_OF_ACTION, fill_rows
from quadnav.navigation.settings import NavigationSettings
from quadnav.sensing import RaySensor
from quadnav.worlds import World

__all__ = ["STATE_SIZE", "NavigationTask", "StepOutcome", "TransitionTable"]

STATE_SIZE = 20
"""Position (3) + rays (14) + goal (3)."""

Index = tuple[int, int, int]


@dataclass(frozen=True)
class StepOutcome:
    """What one move does: where the robot ends up and what it is told."""

    next_index: Index
    collided: bool
    reached_goal: bool
    reward: float
    """The full reward: ``goal_reward``, ``collision_reward`` or the progress reward."""
    terminal: bool


class TransitionTable:
    """Per-voxel lookup of a task's moves, filled lazily (see the module docstring).

    Attributes
    ----------
    next, reward, collided, reached, terminal, sensed_blocked
        ``(voxels, 27)`` arrays: next flat voxel (the same voxel after a
        collision), full reward, whether the move collides, reaches the goal,
        ends the episode, and whether a ray along it reads 1 (the neighbour is
        known to be occupied or outside the grid; face diagonals and the null
        move are never sensed).
    filled
        ``(voxels,)`` which rows are valid.
    start, goal
        Flat indices of the task's start and goal voxels.
    """

    def __init__(self, task: NavigationTask) -> None:
        self.task = task
        self.shape = task.grid.shape
        n, width = task.grid.size, len(ACTIONS)
        self.next = np.empty((n, width), dtype=np.int64)
        self.reward = np.empty((n, width), dtype=np.float64)
        self.collided = np.empty((n, width), dtype=bool)
        self.reached = np.empty((n, width), dtype=bool)
        self.terminal = np.empty((n, width), dtype=bool)
        self.sensed_blocked = np.empty((n, width), dtype=bool)
        self.filled = np.zeros(n, dtype=bool)
        self.start = self.flat(task.start)
        self.goal = self.flat(task.goal)

    def flat(self, index: IndexLike) -> int:
        """Flat index of voxel ``(i, j, k)``."""
        i, j, k = (int(c) for c in index)
        return (i * self.shape[1] + j) * self.shape[2] + k

    def index(self, flat: int) -> Index:
        """Voxel ``(i, j, k)`` of a flat index."""
        ij, k = divmod(int(flat), self.shape[2])
        i, j = divmod(ij, self.shape[1])
        return (i, j, k)

    def fill(self, flats: int | np.ndarray) -> None:
        """Compute the rows of the given flat voxel indices (filled ones are skipped)."""
        if isinstance(flats, int | np.integer) and self.filled[flats]:
            return  # the episodes' common case, without numpy's set operations
        todo = np.atleast_1d(np.asarray(flats, dtype=np.int64))
        todo = np.unique(todo[~self.filled[todo]])
        if todo.size == 0:
            return
        task, s = self.task, self.task.settings
        rays = task.sensor.read(np.stack(np.unravel_index(todo, self.shape), axis=1))
        fill_rows(task.grid.occupied, np.asarray(task.goal, dtype=np.int64), float(s.rho),
                  float(s.goal_reward), float(s.collision_reward), s.collision_ends, ACTIONS,
                  RAY_OF_ACTION, todo, np.ascontiguousarray(rays, dtype=np.int64), self.next,
                  self.reward, self.collided, self.reached, self.terminal, self.sensed_blocked)
        self.filled[todo] = True

    def fill_all(self) -> None:
        """Fill the row of every free voxel (the only places the robot can be)."""
        self.fill(np.flatnonzero(~self.task.grid.occupied.ravel()))


@dataclass(frozen=True, eq=False)
class NavigationTask:
    """A world voxelised for navigation, with its sensor, start, goal and rules."""

    grid: VoxelGrid
    sensor: RaySensor
    start: Index
    goal: Index
    settings: NavigationSettings = field(default_factory=NavigationSettings)
    world: World | None = None

    @classmethod
    def from_world(cls, world: World, settings: NavigationSettings | None = None, *,
                   start: Sequence[float] | None = None,
                   goal: Sequence[float] | None = None) -> NavigationTask:
        """Voxelise ``world`` and precompute its ray table; checks start and goal are free.

        ``start`` and ``goal`` (metric points, m) replace the world's own.
        """
        settings = NavigationSettings() if settings is None else settings
        if not isinstance(settings, NavigationSettings):
            raise QuadnavError(f"settings must be NavigationSettings, got {settings!r}")
        if start is not None or goal is not None:
            world = world.with_endpoints(start, goal)
        start_point, goal_point = world.endpoints()  # one-line error if either is missing
        grid = VoxelGrid.from_world(world, settings.resolution, settings.margin)
        world = with_free_endpoints(world, grid)  # one within the margin moves to a free voxel
        start_point, goal_point = world.endpoints()
        start_voxel = grid.check_free_point(start_point, "start")
        goal_voxel = grid.check_free_point(goal_point, "goal")
        return cls(grid, RaySensor(grid, settings.ray_range), start_voxel, goal_voxel,
                   settings, world)

    @property
    def rho(self) -> float:
        """Reward scale ρ."""
        return self.settings.rho

    @property
    def actions(self) -> np.ndarray:
        """Columns of :data:`~quadnav.grid.ACTIONS` that the settings allow (27 or 26)."""
        return action_set(self.settings.include_null_action)

    @cached_property
    def table(self) -> TransitionTable:
        """The transition table (rows filled on first use)."""
        return TransitionTable(self)

    def observe(self, index: IndexLike) -> np.ndarray:
        """The 20-number state at a voxel (float32): position, rays, goal."""
        state = np.empty(STATE_SIZE, dtype=np.float32)
        state[:3] = index
        state[3:17] = self.sensor.read(index)
        state[17:] = self.goal
        return state

    def step(self, index: IndexLike, action: int) -> StepOutcome:
        """What action ``action`` (a column of :data:`~quadnav.grid.ACTIONS`) does at
        ``index``: a lookup in :attr:`table`. Episode state (step budget, bans) is
        :class:`~quadnav.navigation.NavigationEpisode`'s."""
        table = self.table
        v = table.flat(index)
        if not table.filled[v]:
            table.fill(v)
        return StepOutcome(table.index(int(table.next[v, action])),
                           bool(table.collided[v, action]), bool(table.reached[v, action]),
                           float(table.reward[v, action]), bool(table.terminal[v, action]))
