"""Stable-Baselines3 ``VecEnv`` adapter for quadnav's batched multi-world env.

SB3 (and sb3-contrib's MaskablePPO) train on a ``stable_baselines3`` ``VecEnv``,
not on a Gymnasium vector env. :class:`SB3VecEnv` wraps a
:class:`~quadnav.envs.multiworld.MultiWorldVectorEnv` (same-step autoreset, as
SB3 expects): the last observation of a finished episode goes in
``infos[i]["terminal_observation"]`` and a truncation sets
``infos[i]["TimeLimit.truncated"]``; ``env_method("action_masks")`` gives the
per-robot move masks MaskablePPO asks for.

>>> from quadnav.envs.multiworld import MultiWorldVectorEnv
>>> from quadnav.envs.pool import WorldPool
>>> from quadnav.worlds import paper_world
>>> venv = SB3VecEnv(MultiWorldVectorEnv(2, WorldPool.from_worlds([paper_world()])))
>>> venv.seed(0)
[0, 1]
>>> venv.reset().shape
(2, 953)
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from quadnav.envs.multiworld import MultiWorldVectorEnv

__all__ = ["SB3VecEnv"]


class SB3VecEnv(VecEnv):
    """A :class:`MultiWorldVectorEnv` seen as an SB3 ``VecEnv``."""

    def __init__(self, envs: MultiWorldVectorEnv) -> None:
        self.envs = envs
        super().__init__(envs.num_envs, envs.single_observation_space, envs.single_action_space)
        self._actions: np.ndarray | None = None
        self._seed: int | None = None

    def reset(self) -> np.ndarray:
        obs, _ = self.envs.reset(seed=self._seed)
        # SB3 seeds once: later resets continue each robot's random stream.
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs).astype(np.int64)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_async() must come before step_wait()")
        obs, reward, terminated, truncated, info = self.envs.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [
            {"is_success": bool(info["is_success"][i]), "collided": bool(info["collided"][i])}
            for i in range(self.num_envs)
        ]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, reward.astype(np.float32), dones, infos

    def seed(self, seed: int | None = None) -> list[int | None]:
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def close(self) -> None:
        self.envs.close()

    def action_masks(self) -> np.ndarray:
        """``(num_envs, 26)`` bool masks."""
        return self.envs.action_masks()

    # ----------------------------------------------------- SB3's attribute API
    def _indices(self, indices: int | Iterable[int] | None) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: int | Iterable[int] | None = None) -> list[Any]:
        if attr_name == "render_mode":
            return [None for _ in self._indices(indices)]
        value = getattr(self.envs, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any,
                 indices: int | Iterable[int] | None = None) -> None:
        setattr(self.envs, attr_name, value)

    def has_attr(self, attr_name: str) -> bool:
        return attr_name == "action_masks" or hasattr(self.envs, attr_name)

    def env_method(self, method_name: str, *method_args: Any,
                   indices: int | Iterable[int] | None = None, **method_kwargs: Any) -> list[Any]:
        rows = self._indices(indices)
        if method_name == "action_masks":
            masks = self.envs.action_masks()
            return [masks[i] for i in rows]
        result = getattr(self.envs, method_name)(*method_args, **method_kwargs)
        return [result for _ in rows]

    def env_is_wrapped(self, wrapper_class: type,
                       indices: int | Iterable[int] | None = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
