"""Gymnasium environments of the paper's problem; importing this registers their ids.

>>> import gymnasium
>>> import quadnav.envs
>>> env = gymnasium.make("quadnav/PaperMap-v0")
>>> env.action_space, env.observation_space.shape
(Discrete(27), (20,))

The classes load on first use, so ``import quadnav`` stays light (no matplotlib,
no torch): :class:`QuadnavEnv` (one env), :class:`QuadnavVectorEnv` (a batch of
envs on one fixed world, stepped with numpy).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from quadnav.envs.registration import ENV_IDS, register_envs

if TYPE_CHECKING:
    from quadnav.envs.batched import QuadnavVectorEnv
    from quadnav.envs.navigation_env import QuadnavEnv
    from quadnav.envs.tables import EnvArgumentError

__all__ = ["ENV_IDS", "EnvArgumentError", "QuadnavEnv", "QuadnavVectorEnv", "register_envs"]

_LAZY = {
    "QuadnavEnv": "quadnav.envs.navigation_env",
    "QuadnavVectorEnv": "quadnav.envs.batched",
    "EnvArgumentError": "quadnav.envs.tables",
}

register_envs()


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'quadnav.envs' has no attribute {name!r}")
