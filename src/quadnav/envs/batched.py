"""Many copies of :class:`~quadnav.envs.QuadnavEnv` on one fixed world, stepped with numpy.

Every move of every voxel is computed once by
:meth:`NavigationTask.step_batch` into flat tables (:class:`TransitionTable`);
a batched step is then a handful of gathers over the batch, so it runs at
millions of env steps per second on one core.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadnav.envs.navigation_env import (
    COLLISION_REWARD,
    GOAL_REWARD,
    WorldArg,
    load_fixed_world,
)
from quadnav.envs.tables import (
    EnvArgumentError,
    TransitionTable,
    check_env_arguments,
    observation_space,
)
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, action_set
from quadnav.navigation import PAPER_RHO, NavigationTask
from quadnav.sensing import PAPER_RAY_RANGE

__all__ = ["QuadnavVectorEnv"]


class QuadnavVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` independent robots on one fixed world, with next-step autoreset.

    Each sub-env behaves exactly as :class:`~quadnav.envs.QuadnavEnv` with the same
    arguments (same observations, rewards, termination, truncation and
    ``info["action_mask"]``, here ``(num_envs, actions)``). A sub-env that
    terminated or truncated is reset by the following ``step``, which ignores its
    action and returns its start observation with reward 0
    (``AutoresetMode.NEXT_STEP``, as Gymnasium's own vector envs).

    Random worlds are not supported: all copies share one world's tables.

    >>> envs = QuadnavVectorEnv(num_envs=4)
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, info["action_mask"].shape
    ((4, 20), (4, 27))
    >>> obs, reward, terminated, truncated, info = envs.step(np.full(4, 22))
    >>> obs[:, 0].tolist(), terminated.any()
    ([3.0, 3.0, 3.0, 3.0], np.False_)
    """

    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        world: WorldArg = "paper",
        *,
        observation: str = "paper",
        collision: str = "end",
        include_null_action: bool = True,
        max_steps: int = 500,
        resolution: float = PAPER_RESOLUTION_M,
        margin: float = PAPER_MARGIN_M,
        ray_range: int = PAPER_RAY_RANGE,
        rho: float = PAPER_RHO,
    ) -> None:
        if not (isinstance(num_envs, int) and num_envs >= 1):
            raise EnvArgumentError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if isinstance(world, str) and world == "random":
            raise EnvArgumentError(
                "the batched env needs one fixed world ('paper', a file or a World), got 'random'"
            )
        check_env_arguments(observation, collision, max_steps)
        task = NavigationTask.from_world(
            load_fixed_world(world), resolution, margin, ray_range, rho
        )
        actions = action_set(include_null_action)
        self.table = TransitionTable(task, actions, observation)
        self.table.fill_all()
        self.num_envs = num_envs
        self.collision, self.max_steps = collision, max_steps
        self.single_observation_space = observation_space(observation, task.grid.shape, ray_range)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.single_action_space = spaces.Discrete(len(actions))
        self.action_space = batch_space(self.single_action_space, num_envs)
        width = len(actions)
        self._width = width
        # Flat views: entry v * width + a is voxel v, action a.
        self._next = self.table.next.ravel()
        self._reward = np.where(
            self.table.reached, GOAL_REWARD,
            np.where(self.table.collided, COLLISION_REWARD, self.table.reward),
        ).ravel()
        self._collided = self.table.collided.ravel()
        self._reached = self.table.reached.ravel()
        self._v = np.full(num_envs, self.table.start, dtype=np.int64)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._prev_done = np.zeros(num_envs, dtype=bool)
        self._sensed = self.table.sensed_mask.astype(bool)
        # False where an action collided at the robot's current voxel.
        self._allowed = np.ones((num_envs, width), dtype=bool)

    @property
    def task(self) -> NavigationTask:
        """The shared navigation task."""
        return self.table.task

    @property
    def voxels(self) -> np.ndarray:
        """Each robot's voxel index, ``(num_envs, 3)`` int64."""
        return np.stack(np.unravel_index(self._v, self.table.shape), axis=1)

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if isinstance(seed, list):
            seed = seed[0] if seed else None
        super().reset(seed=seed)
        if options:
            raise EnvArgumentError(f"reset takes no options, got {sorted(options)}")
        self._v[:] = self.table.start
        self._steps[:] = 0
        self._prev_done[:] = False
        self._allowed[:] = True
        collided = np.zeros(self.num_envs, dtype=bool)
        return self._observe(), self._info(collided, collided.copy())

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions)
        if a.shape != (self.num_envs,) or a.dtype.kind not in "iu":
            raise EnvArgumentError(
                f"actions must be {self.num_envs} integers, got shape {a.shape} of {a.dtype}"
            )
        if a.min() < 0 or a.max() >= self._width:
            raise EnvArgumentError(f"actions must lie in 0..{self._width - 1}")
        key = self._v * self._width + a
        nv = np.take(self._next, key)
        reward = np.take(self._reward, key)
        collided = np.take(self._collided, key)
        reached = np.take(self._reached, key)
        self._steps += 1
        terminated = reached | collided if self.collision == "end" else reached.copy()
        truncated = (self._steps >= self.max_steps) & ~terminated
        # A move clears the voxel's collision memory; a collision adds to it.
        np.logical_or(self._allowed, (nv != self._v)[:, None], out=self._allowed)
        hit = np.flatnonzero(collided)
        self._allowed[hit, a[hit]] = False
        self._v = nv
        done = self._prev_done
        if done.any():
            self._v[done] = self.table.start
            self._steps[done] = 0
            self._allowed[done] = True
            reward[done] = 0.0
            terminated[done] = truncated[done] = collided[done] = reached[done] = False
        self._prev_done = terminated | truncated
        return self._observe(), reward, terminated, truncated, self._info(collided, reached)

    def _observe(self) -> np.ndarray:
        # np.take copies rows several times faster than fancy indexing.
        return np.take(self.table.obs, self._v, axis=0)

    def _info(self, collided: np.ndarray, reached: np.ndarray) -> dict[str, Any]:
        mask = np.take(self._sensed, self._v, axis=0)
        mask &= self._allowed
        return {"action_mask": mask.view(np.int8), "collided": collided, "is_success": reached}
