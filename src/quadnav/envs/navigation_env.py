"""The paper's navigation problem as a Gymnasium environment."""

from __future__ import annotations

import os
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from quadnav.envs.tables import (
    EnvArgumentError,
    TransitionTable,
    check_env_arguments,
    observation_space,
)
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid, action_set
from quadnav.navigation import PAPER_RHO, NavigationTask
from quadnav.sensing import PAPER_RAY_RANGE
from quadnav.worldgen import SIZES, random_block
from quadnav.worlds import World, paper_world

__all__ = ["COLLISION_REWARD", "GOAL_REWARD", "QuadnavEnv", "WorldArg", "load_fixed_world"]

WorldArg = str | os.PathLike[str] | World
"""``"paper"`` (or ``"fixed"``), ``"random"``, a world JSON file, or a :class:`World`."""
GOAL_REWARD = 100.0
"""Reward of the move that reaches the goal: the paper's terminal target (SPEC §5)."""
COLLISION_REWARD = -100.0
"""Reward of a move into an obstacle (SPEC §5)."""


def load_fixed_world(world: WorldArg) -> World:
    """The world named by ``world`` (anything but ``"random"``)."""
    if isinstance(world, World):
        return world
    if world in ("paper", "fixed"):
        return paper_world()
    if isinstance(world, str | os.PathLike):
        return World.from_file(world)
    raise EnvArgumentError(
        f"world must be 'paper', 'random', a JSON file or a World, got {world!r}"
    )


class QuadnavEnv(gymnasium.Env[np.ndarray, np.int64]):
    """A quadrotor on a voxel grid that senses 14 rays and must reach a goal.

    Description
        The paper's problem (SPEC §3–5): a world of box obstacles voxelised at 0.25 m
        with a 0.2 m safety margin; the robot knows its voxel and the goal voxel and
        senses the world only through 14 range rays (the 6 axes and 8 corner
        diagonals, range 20 voxels). Moves, collisions and rewards are those of
        :class:`~quadnav.navigation.NavigationTask`.

    Action Space
        ``Discrete(27)``: an index into :data:`quadnav.grid.ACTIONS`, the offsets in
        {-1, 0, 1}³ in lexicographic order (13 is the null move). With
        ``include_null_action=False``, ``Discrete(26)``: the same list without it.

    Observation Space
        ``Box(20,)`` float32 with exact bounds. ``"paper"``: position index (3), the 14
        ray readings (steps to the first obstacle or the grid's edge, 1..20, or 0 when
        none lies within range) and the goal index (3). ``"egocentric"``: position
        / (n − 1) in [0, 1], ray clearances r / (R + 1) (1 for nothing in range) and
        (goal − position) / (n − 1) in [-1, 1], for agents that should generalise
        across worlds. ``info["action_mask"]`` (int8, 1 = allowed) is 0 for moves
        known to collide: along a ray that reads 1, and those that already collided
        at the current voxel (what matters with ``collision="stay"``).

    Rewards
        ``ρ·(Dc − Dn)/Dc`` with ρ = 100 and ``Dc``, ``Dn`` the straight-line
        distances to the goal in voxels before and after the move (SPEC §5); the
        move that reaches the goal earns ``100`` instead (the paper's terminal
        target); a collision earns ``-100``. Rewards lie in [−ρ√3, ρ]: a move away
        from the goal right beside it (``Dc = 1``, ``Dn = √6``) earns −145.

    Starting State
        The world's start voxel. With ``world="random"`` every reset draws a fresh
        world from :func:`quadnav.worldgen.random_block` with the arguments of
        ``SIZES[size]``, seeded from ``self.np_random``.

    Episode End
        Termination: the goal voxel is reached; or, with ``collision="end"`` (the
        paper's standard approach), a move collides. With ``collision="stay"`` (the
        paper's persistent searching) the robot stays where it is and goes on.
        Truncation: after ``max_steps`` steps (paper: 500).

    Arguments
        ``world`` ("paper", "random", a JSON file or a World), ``size`` (for random
        worlds: "paper", "medium" or "large"), ``observation`` ("paper" or
        "egocentric"), ``collision`` ("end" or "stay"), ``include_null_action``,
        ``max_steps``, ``resolution`` (m), ``margin`` (m), ``ray_range`` (voxels),
        ``rho``, ``render_mode`` (None or "rgb_array").

    Registered Configurations
        ``quadnav/PaperMap-v0`` (paper world and observation, collision ends),
        ``quadnav/PaperMapPersistent-v0`` (the same with ``collision="stay"``),
        ``quadnav/RandomBlocks-v0``, ``quadnav/RandomBlocksMedium-v0``,
        ``quadnav/RandomBlocksLarge-v0`` (a fresh random world per episode,
        egocentric observation).

    >>> env = QuadnavEnv()
    >>> obs, info = env.reset(seed=0)
    >>> obs[:3].tolist(), int(info["action_mask"][26])  # the ray along (+1, +1, +1) reads 1
    ([2.0, 2.0, 2.0], 0)
    >>> obs, reward, terminated, truncated, info = env.step(22)  # move (+1, 0, 0)
    >>> obs[:3].tolist(), round(reward, 2), terminated
    ([3.0, 2.0, 2.0], 5.6, False)
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 8}  # noqa: RUF012

    def __init__(
        self,
        world: WorldArg = "paper",
        *,
        size: str = "paper",
        observation: str = "paper",
        collision: str = "end",
        include_null_action: bool = True,
        max_steps: int = 500,
        resolution: float = PAPER_RESOLUTION_M,
        margin: float = PAPER_MARGIN_M,
        ray_range: int = PAPER_RAY_RANGE,
        rho: float = PAPER_RHO,
        render_mode: str | None = None,
    ) -> None:
        check_env_arguments(observation, collision, max_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvArgumentError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.random_world = isinstance(world, str) and world == "random"
        if self.random_world and size not in SIZES:
            raise EnvArgumentError(f"size must be one of {sorted(SIZES)}, got {size!r}")
        self.size, self.observation, self.collision = size, observation, collision
        self.max_steps, self.render_mode = max_steps, render_mode
        self._task_args = (resolution, margin, ray_range, rho)
        self._actions = action_set(include_null_action)
        self._table: TransitionTable | None = None
        if self.random_world:
            spec = SIZES[size]
            empty = World(bounds=(spec.lower[0], spec.upper[0], spec.lower[1], spec.upper[1],
                                  spec.lower[2], spec.upper[2]), start=spec.lower, goal=spec.lower)
            shape = VoxelGrid.from_world(empty, resolution, margin).shape
        else:
            self._table = self._make_table(load_fixed_world(world))
            shape = self._table.shape
        self.observation_space = observation_space(observation, shape, ray_range)
        self.action_space = spaces.Discrete(len(self._actions))
        self._flat = 0
        self._steps = 0
        self._path: list[int] = []
        self._mask = np.ones(len(self._actions), dtype=np.int8)
        self._renderer: Any = None

    def _make_table(self, world: World) -> TransitionTable:
        task = NavigationTask.from_world(world, *self._task_args)
        return TransitionTable(task, self._actions, self.observation)

    # ------------------------------------------------------------------ API
    @property
    def task(self) -> NavigationTask:
        """The current episode's navigation task (world, grid, sensor, start, goal)."""
        if self._table is None:
            raise gymnasium.error.ResetNeeded("call reset() before reading the task")
        return self._table.task

    @property
    def voxel(self) -> tuple[int, int, int]:
        """The robot's current voxel index."""
        return self._tables().index(self._flat)

    @property
    def path(self) -> np.ndarray:
        """The voxels visited this episode, ``(steps + 1, 3)`` int64, start first."""
        table = self._tables()
        return np.array([table.index(v) for v in self._path], dtype=np.int64).reshape(-1, 3)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise EnvArgumentError(f"reset takes no options, got {sorted(options)}")
        if self.random_world:
            spec = SIZES[self.size]
            world = random_block(
                spec.lower, spec.upper, spec.block_width, spec.block_height, spec.num_blocks,
                margin=self._task_args[1], resolution=self._task_args[0], seed=self.np_random,
                name=f"random-{self.size}",
            )
            self._table = self._make_table(world)
        table = self._tables()
        self._flat = table.start
        table.fill(self._flat)
        self._steps = 0
        self._path = [self._flat]
        self._mask[:] = table.sensed_mask[self._flat]
        return table.obs[self._flat].copy(), self._info(False, False)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        table = self._tables()
        a = int(action)
        if not 0 <= a < len(self._actions):
            raise EnvArgumentError(f"action must be in 0..{len(self._actions) - 1}, got {action!r}")
        v = self._flat
        collided = bool(table.collided[v, a])
        reached = bool(table.reached[v, a])
        self._steps += 1
        if collided:
            reward = COLLISION_REWARD
            terminated = self.collision == "end"
            self._mask[a] = 0
        else:
            nv = int(table.next[v, a])
            reward = GOAL_REWARD if reached else float(table.reward[v, a])
            terminated = reached
            if nv != v:
                if not table.filled[nv]:
                    table.fill(nv)
                self._flat = nv
                self._mask[:] = table.sensed_mask[nv]
        self._path.append(self._flat)
        truncated = self._steps >= self.max_steps and not terminated
        return table.obs[self._flat].copy(), reward, terminated, truncated, self._info(
            collided, reached
        )

    def _info(self, collided: bool, reached: bool) -> dict[str, Any]:
        return {"action_mask": self._mask.copy(), "collided": collided, "is_success": reached}

    def _tables(self) -> TransitionTable:
        if self._table is None:
            raise gymnasium.error.ResetNeeded("call reset() before step() or render()")
        return self._table

    def render(self) -> np.ndarray | None:
        """An RGB frame (H, W, 3) uint8 of the world, the path so far and the rays."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from quadnav.envs.rendering import FrameRenderer

            self._renderer = FrameRenderer()
        frame: np.ndarray = self._renderer.frame(self.task, self.path)
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
