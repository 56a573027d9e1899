"""The paper's navigation problem on a voxel grid: states, moves, rewards (SPEC §3–5).

One :class:`NavigationTask` holds what every agent and environment shares: the
grid, the precomputed 14-ray sensor, the start and goal voxels and the reward
rule. The robot knows its position and the goal, and senses the world only
through the rays; it never reads the map.

A state is 20 numbers: position index (3), the 14 ray readings, goal index (3).
A move into an occupied or out-of-grid voxel collides and leaves the robot in
place. The reward of a move is ``ρ·(Dc − Dn)/Dc`` with ``Dc`` and ``Dn`` the
straight-line distances in voxels to the goal before and after it (SPEC §5).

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

from dataclasses import dataclass

import numpy as np

from quadnav.grid import ACTIONS, PAPER_MARGIN_M, PAPER_RESOLUTION_M, IndexLike, VoxelGrid
from quadnav.sensing import PAPER_RAY_RANGE, RaySensor
from quadnav.worlds import World

__all__ = ["PAPER_RHO", "STATE_SIZE", "NavigationTask", "StepOutcome"]

PAPER_RHO = 100.0
"""Reward scale ρ of the paper."""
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


@dataclass(frozen=True, eq=False)
class NavigationTask:
    """A world voxelised for navigation, with its sensor, start, goal and reward scale."""

    grid: VoxelGrid
    sensor: RaySensor
    start: Index
    goal: Index
    rho: float = PAPER_RHO
    world: World | None = None

    @classmethod
    def from_world(
        cls,
        world: World,
        resolution: float = PAPER_RESOLUTION_M,
        margin: float = PAPER_MARGIN_M,
        ray_range: int = PAPER_RAY_RANGE,
        rho: float = PAPER_RHO,
    ) -> NavigationTask:
        """Voxelise ``world`` and precompute its ray table; checks start and goal are free."""
        grid = VoxelGrid.from_world(world, resolution, margin)
        start = grid.check_free_point(world.start, "start")
        goal = grid.check_free_point(world.goal, "goal")
        return cls(grid, RaySensor(grid, ray_range), start, goal, rho, world)

    # ------------------------------------------------------------ single step
    def observe(self, index: IndexLike) -> np.ndarray:
        """The 20-number state at a voxel (float32): position, rays, goal."""
        state = np.empty(STATE_SIZE, dtype=np.float32)
        state[:3] = index
        state[3:17] = self.sensor.read(index)
        state[17:] = self.goal
        return state

    def step(self, index: IndexLike, action: int) -> StepOutcome:
        """Apply action ``action`` (an index into :data:`~quadnav.grid.ACTIONS`) at ``index``."""
        here = np.asarray(index, dtype=np.int64)
        target = here + ACTIONS[action]
        if not self.grid.is_free(target):
            return StepOutcome((int(here[0]), int(here[1]), int(here[2])), True, False, 0.0)
        nxt = (int(target[0]), int(target[1]), int(target[2]))
        return StepOutcome(nxt, False, nxt == self.goal, self.progress_reward(here, target))

    def progress_reward(self, here: IndexLike, there: IndexLike) -> float:
        """``ρ·(Dc − Dn)/Dc``: positive when the move brings the robot nearer the goal."""
        goal = np.asarray(self.goal, dtype=float)
        d_current = float(np.linalg.norm(np.asarray(here, dtype=float) - goal))
        d_next = float(np.linalg.norm(np.asarray(there, dtype=float) - goal))
        if d_current == 0.0:
            return 0.0
        return self.rho * (d_current - d_next) / d_current

    # ---------------------------------------------------------------- batched
    def step_batch(
        self, indices: np.ndarray, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`step` over ``(n, 3)`` voxel indices and ``(n,)`` actions.

        Returns ``(next_indices, collided, reached_goal, reward)``.
        """
        here = np.asarray(indices, dtype=np.int64)
        target = here + ACTIONS[np.asarray(actions, dtype=np.int64)]
        inside = np.all((target >= 0) & (target < np.array(self.grid.shape)), axis=1)
        clipped = np.clip(target, 0, np.array(self.grid.shape) - 1)
        free = inside & ~self.grid.occupied[clipped[:, 0], clipped[:, 1], clipped[:, 2]]
        nxt = np.where(free[:, None], target, here)
        goal = np.asarray(self.goal, dtype=float)
        d_current = np.linalg.norm(here - goal, axis=1)
        d_next = np.linalg.norm(nxt - goal, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            reward = np.where(d_current > 0, self.rho * (d_current - d_next) / d_current, 0.0)
        reward = np.where(free, reward, 0.0)
        reached = free & np.all(nxt == np.asarray(self.goal), axis=1)
        return nxt, ~free, reached, reward
