"""The paper's navigation problem as a Gymnasium environment: a thin view over the
task's transition table (the rules live in :mod:`quadnav.navigation`)."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from quadnav.envs.arguments import (
    WorldArg,
    check_action,
    check_reset_options,
    env_settings,
    load_fixed_world,
)
from quadnav.envs.tables import EnvArgumentError, ObservationTable, observation_space
from quadnav.grid import VoxelGrid, action_set
from quadnav.navigation import NavigationEpisode, NavigationSettings, NavigationTask
from quadnav.navigation.rules import action_mask_row
from quadnav.worldgen import SIZES, random_block
from quadnav.worlds import World

__all__ = ["QuadnavEnv"]


class QuadnavEnv(gymnasium.Env[np.ndarray, np.int64]):
    """A quadrotor on a voxel grid that senses 14 rays and must reach a goal.

    Description
        The paper's problem (docs/design.md, "The problem"): a world of box
        obstacles voxelised at 0.25 m with a 0.2 m safety margin; the robot knows
        its voxel and the goal voxel and senses the world only through 14 range
        rays (the 6 axes and 8 corner diagonals, range 20 voxels). Moves,
        collisions and rewards are those of
        :class:`~quadnav.navigation.NavigationTask`'s transition table, stepped by
        :class:`~quadnav.navigation.NavigationEpisode` (the learner's episodes too).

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
        at the current voxel (what matters with ``collision="stay"``);
        :meth:`action_masks` gives the same as booleans (sb3-contrib's MaskablePPO).

    Rewards
        ``ρ·(Dc − Dn)/Dc`` with ρ = 100 and ``Dc``, ``Dn`` the straight-line
        distances to the goal in voxels before and after the move; the
        move that reaches the goal earns ``100`` instead (the paper's terminal
        target); a collision earns ``-100``. Rewards lie in [−ρ√3, ρ]: a move away
        from the goal right beside it (``Dc = 1``, ``Dn = √6``) earns −145.

    Starting State
        The world's start voxel; ``reset(options={"start": (x, y, z), "goal": ...,
        "world": ...})`` chooses them (metres) or the world for that episode. With
        ``world="random"`` every reset draws a fresh
        world from :func:`quadnav.worldgen.random_block` with the arguments of
        ``SIZES[size]``, seeded from ``self.np_random``.

    Episode End
        Termination: the goal voxel is reached; or, with ``collision="end"`` (the
        paper's standard approach), a move collides. With ``collision="stay"`` (the
        paper's persistent searching) the robot stays where it is and goes on.
        Truncation: after ``max_steps`` steps (paper: 500). The registered ids
        leave it to Gymnasium's ``TimeLimit`` (``spec.max_episode_steps`` = 500;
        ``gymnasium.make(id, max_episode_steps=N)`` changes it). Stepping a
        finished episode raises until ``reset()``.

    Arguments
        ``world`` ("paper", "random", a JSON file or a World), ``size`` (for random
        worlds: "paper", "medium" or "large"), ``observation`` ("paper" or
        "egocentric"), ``render_mode`` (None or "rgb_array"), ``settings`` (a
        :class:`~quadnav.navigation.NavigationSettings`) and any of its fields as
        keywords: ``collision`` ("end" or "stay"), ``include_null_action``,
        ``max_steps`` (None: no own limit), ``resolution`` (m), ``margin`` (m),
        ``ray_range`` (voxels), ``rho``, ``goal_reward``, ``collision_reward``.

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
        render_mode: str | None = None,
        settings: NavigationSettings | None = None,
        **overrides: Any,
    ) -> None:
        self.settings = env_settings(settings, overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvArgumentError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.random_world = isinstance(world, str) and world == "random"
        if self.random_world and size not in SIZES:
            raise EnvArgumentError(f"size must be one of {sorted(SIZES)}, got {size!r}")
        self.size, self.observation, self.render_mode = size, observation, render_mode
        self._actions = action_set(self.settings.include_null_action)
        self._every_action = self.settings.include_null_action
        self._width = len(self._actions)
        self._mask_row = np.empty((1, self._width), dtype=np.int8)
        self._world: World | None = None
        self._task: NavigationTask | None = None
        self._task_key: tuple[Any, ...] = ()
        if self.random_world:
            spec = SIZES[size]
            empty = World(bounds=(spec.lower[0], spec.upper[0], spec.lower[1], spec.upper[1],
                                  spec.lower[2], spec.upper[2]), start=spec.lower, goal=spec.lower)
            shape = VoxelGrid.from_world(empty, self.settings.resolution,
                                         self.settings.margin).shape
        else:
            self._world = load_fixed_world(world)
            self._set_task(self._world, None, None)
            self._task_key = (id(self._world), None, None)
            shape = self.task.grid.shape
        self._shape = shape
        self.observation_space = observation_space(observation, shape, self.settings.ray_range)
        self.action_space = spaces.Discrete(len(self._actions))
        self._episode: NavigationEpisode | None = None
        self._renderer: Any = None

    def _set_task(self, world: World, start: Any, goal: Any) -> None:
        self._task = NavigationTask.from_world(world, self.settings, start=start, goal=goal)
        self._obs = ObservationTable(self._task, self.observation)

    # ------------------------------------------------------------------ API
    @property
    def collision(self) -> str:
        """What a collision does: ``"end"`` or ``"stay"`` (the settings' rule)."""
        return self.settings.collision

    @property
    def task(self) -> NavigationTask:
        """The current episode's navigation task (world, grid, sensor, start, goal)."""
        if self._task is None:
            raise gymnasium.error.ResetNeeded("call reset() before reading the task")
        return self._task

    @property
    def voxel(self) -> tuple[int, int, int]:
        """The robot's current voxel index."""
        return self._current().index

    @property
    def path(self) -> np.ndarray:
        """The voxels visited this episode, ``(steps + 1, 3)`` int64, start first."""
        episode = self._current()
        return np.asarray([episode.table.index(v) for v in self._visits],
                          dtype=np.int64).reshape(-1, 3)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        chosen = check_reset_options(options)
        if "world" in chosen:
            world = load_fixed_world(chosen["world"])
        elif self.random_world:
            spec = SIZES[self.size]
            world = random_block(
                spec.lower, spec.upper, spec.block_width, spec.block_height, spec.num_blocks,
                margin=self.settings.margin, resolution=self.settings.resolution,
                seed=self.np_random, name=f"random-{self.size}",
            )
        else:
            assert self._world is not None
            world = self._world
        # Options hold for this episode only; without them the env's own world returns.
        key = (id(world), chosen.get("start"), chosen.get("goal"))
        if self._task is None or key != self._task_key or self.random_world:
            self._set_task(world, chosen.get("start"), chosen.get("goal"))
            self._task_key = key
            if self.observation == "paper" and self.task.grid.shape != self._shape:
                raise EnvArgumentError(
                    f"the world's grid {self.task.grid.shape} differs from the env's "
                    f"{self._shape}, which the paper observation's bounds need; make a new "
                    "env for it or use observation='egocentric'")
        self._episode = NavigationEpisode(self.task)
        self._visits = [self._episode.voxel]
        return self._obs.row(self._episode.voxel).copy(), self._info(False, False)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        episode = self._episode
        if episode is None:
            raise gymnasium.error.ResetNeeded("call reset() before step() or render()")
        if episode.done:
            raise EnvArgumentError("the episode has ended; call reset() before step()")
        a = check_action(action, self._width)
        there, reward, collided, reached, terminated, truncated, masked = (
            episode.advance_masked(a if self._every_action else int(self._actions[a]),
                                   self._actions, self._mask_row))
        self._visits.append(there)
        table = self._obs
        if not table.filled[there]:
            table.fill(there)
        return (table.obs[there].copy(), reward, terminated, truncated,
                self._info(collided, reached, self._mask_row[0].copy() if masked else None))

    def action_masks(self) -> np.ndarray:
        """``(actions,)`` bool: the moves not known to collide (MaskablePPO's hook)."""
        return self._mask().view(bool)

    def _mask(self) -> np.ndarray:
        episode = self._current()
        action_mask_row(episode.table.sensed_blocked, episode.voxel, episode.bans,
                        self._actions, self._mask_row, 0)
        return self._mask_row[0].copy()

    def _info(self, collided: bool, reached: bool,
              mask: np.ndarray | None = None) -> dict[str, Any]:
        return {"action_mask": self._mask() if mask is None else mask, "collided": collided,
                "is_success": reached}

    def _current(self) -> NavigationEpisode:
        if self._episode is None:
            raise gymnasium.error.ResetNeeded("call reset() before step() or render()")
        return self._episode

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
