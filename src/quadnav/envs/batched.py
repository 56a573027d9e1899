"""Many copies of :class:`~quadnav.envs.QuadnavEnv` on one fixed world, stepped together.

Every row of the task's transition table is filled once; a batched step is one
call of :func:`quadnav.navigation.rules.advance` (the rule every env and the
learner step through) and a gather of observations, so it runs at millions of env
steps per second on one core.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadnav.envs.arguments import (
    WorldArg,
    check_reset_options,
    env_settings,
    load_fixed_world,
)
from quadnav.envs.tables import EnvArgumentError, ObservationTable, observation_space
from quadnav.grid import action_set
from quadnav.navigation import EpisodeBatch, NavigationSettings, NavigationTask
from quadnav.navigation.rules import action_mask

__all__ = ["QuadnavVectorEnv"]


class QuadnavVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` independent robots on one fixed world, with next-step autoreset.

    Each sub-env behaves exactly as :class:`~quadnav.envs.QuadnavEnv` with the same
    arguments (same observations, rewards, termination, truncation and
    ``info["action_mask"]``, here ``(num_envs, actions)``; every info key ``k``
    comes with Gymnasium's ``_k`` mask). A sub-env that terminated or truncated
    is reset by the following ``step``, which ignores its action and returns its
    start observation with reward 0 (``AutoresetMode.NEXT_STEP``, as Gymnasium's
    own vector envs). ``max_episode_steps`` (what ``gymnasium.make_vec`` passes
    from the registered spec) is the step budget; without it, ``max_steps``.
    ``reset(options={"start": ..., "goal": ..., "world": ...})`` sets them for
    every sub-env. ``gymnasium.make_vec(id, n, vectorization_mode="sync",
    wrappers=[...])`` runs wrapped single envs instead.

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
        max_episode_steps: int | None = None,
        settings: NavigationSettings | None = None,
        **overrides: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not (isinstance(num_envs, int) and num_envs >= 1):
            raise EnvArgumentError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if isinstance(world, str) and world == "random":
            raise EnvArgumentError(
                "the batched env needs one fixed world ('paper', a file or a World), got 'random'"
            )
        if max_episode_steps is not None:
            overrides = {**overrides, "max_steps": max_episode_steps}
        self.settings = env_settings(settings, overrides)
        self.observation = observation
        self.num_envs = num_envs
        self._actions = action_set(self.settings.include_null_action)
        self._every_action = self.settings.include_null_action
        self._world = load_fixed_world(world)
        self._set_task(None, None)
        shape = self.task.grid.shape
        self._shape = shape
        self.single_observation_space = observation_space(observation, shape,
                                                          self.settings.ray_range)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.single_action_space = spaces.Discrete(len(self._actions))
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._all = np.ones(num_envs, dtype=bool)
        self._was_reset = False  # step() before reset() raises, as in QuadnavEnv

    def _set_task(self, start: Any, goal: Any) -> None:
        task = NavigationTask.from_world(self._world, self.settings, start=start, goal=goal)
        self._obs = ObservationTable(task, self.observation)
        self._obs.fill_all()
        self.task = task
        """The shared navigation task."""
        self.batch = EpisodeBatch(task.table, self.num_envs, self.settings.max_steps,
                                  task.table.start)

    @property
    def collision(self) -> str:
        """What a collision does: ``"end"`` or ``"stay"`` (the settings' rule)."""
        return self.settings.collision

    @property
    def voxels(self) -> np.ndarray:
        """Each robot's voxel index, ``(num_envs, 3)`` int64."""
        return np.stack(np.unravel_index(self.batch.voxel, self.task.grid.shape), axis=1)

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if isinstance(seed, list):
            seed = seed[0] if seed else None
        super().reset(seed=seed)
        chosen = check_reset_options(options)
        if chosen:
            if "world" in chosen:
                self._world = load_fixed_world(chosen["world"])
            self._set_task(chosen.get("start"), chosen.get("goal"))
            if self.observation == "paper" and self.task.grid.shape != self._shape:
                raise EnvArgumentError(
                    f"the world's grid {self.task.grid.shape} differs from the env's "
                    f"{self._shape}, which the paper observation's bounds need")
        self.batch.restart()  # clears the pending autoresets too
        self._was_reset = True
        none = np.zeros(self.num_envs, dtype=bool)
        return self._observe(), self._info(none, none)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._was_reset:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        a = np.asarray(actions)
        if a.shape != (self.num_envs,) or a.dtype.kind not in "iu":
            raise EnvArgumentError(
                f"actions must be {self.num_envs} integers, got shape {a.shape} of {a.dtype}"
            )
        batch = self.batch
        mask = batch.step_autoreset(a, self._actions)  # robots done last step only restart
        if mask is None:
            raise EnvArgumentError(f"actions must lie in 0..{len(self._actions) - 1}")
        return (self._observe(), batch.reward, batch.terminated, batch.truncated,
                self._info(batch.collided, batch.reached, mask))

    def action_masks(self) -> np.ndarray:
        """``(num_envs, actions)`` bool: the moves not known to collide."""
        return self._mask().view(bool)

    def _mask(self) -> np.ndarray:
        mask = np.empty((self.num_envs, len(self._actions)), dtype=np.int8)
        action_mask(self.task.table.sensed_blocked, self.batch.voxel, self.batch.bans,
                    self._actions, mask)
        return mask

    def _observe(self) -> np.ndarray:
        # np.take copies rows several times faster than fancy indexing.
        return np.take(self._obs.obs, self.batch.voxel, axis=0)

    def _info(self, collided: np.ndarray, reached: np.ndarray,
              mask: np.ndarray | None = None) -> dict[str, Any]:
        mask = self._mask() if mask is None else mask
        every = self._all
        return {"action_mask": mask, "_action_mask": every, "collided": collided,
                "_collided": every, "is_success": reached, "_is_success": every}
