"""The registered Gymnasium ids of quadnav (versioned, namespace ``quadnav``).

Registration only records entry-point strings, so it imports neither the env
classes nor matplotlib; :func:`register_envs` is idempotent. Every id has
``max_episode_steps`` = 500 (the paper's budget, kept by Gymnasium's ``TimeLimit``
and passed to the batched env by ``gymnasium.make_vec``). ``import quadnav.envs``
registers them; ``gymnasium.make("quadnav.envs:quadnav/PaperMap-v0")`` imports it
first by itself.

>>> import gymnasium
>>> register_envs()
>>> "quadnav/PaperMap-v0" in gymnasium.registry
True
"""

from __future__ import annotations

from typing import Any

from quadnav.navigation.settings import PAPER_MAX_STEPS

__all__ = ["ENV_IDS", "MULTIWORLD_IDS", "register_envs"]

_ENTRY_POINT = "quadnav.envs.navigation_env:QuadnavEnv"
_VECTOR_ENTRY_POINT = "quadnav.envs.batched:QuadnavVectorEnv"

ENV_IDS: dict[str, dict[str, Any]] = {
    "quadnav/PaperMap-v0": {"world": "paper", "observation": "paper", "collision": "end"},
    "quadnav/PaperMapPersistent-v0": {
        "world": "paper", "observation": "paper", "collision": "stay",
    },
    "quadnav/RandomBlocks-v0": {
        "world": "random", "size": "paper", "observation": "egocentric", "collision": "end",
    },
    "quadnav/RandomBlocksMedium-v0": {
        "world": "random", "size": "medium", "observation": "egocentric", "collision": "end",
    },
    "quadnav/RandomBlocksLarge-v0": {
        "world": "random", "size": "large", "observation": "egocentric", "collision": "end",
    },
}
"""Each registered id and the :class:`~quadnav.envs.QuadnavEnv` arguments it fixes."""


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` with Gymnasium (again is a no-op)."""
    import gymnasium

    for env_id, kwargs in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=_ENTRY_POINT,
            max_episode_steps=PAPER_MAX_STEPS,
            # The batched env needs one fixed world shared by all its copies.
            vector_entry_point=None if kwargs["world"] == "random" else _VECTOR_ENTRY_POINT,
            # The env leaves its budget to TimeLimit (max_episode_steps=N changes it).
            kwargs={**kwargs, "max_steps": None},
        )
    _register_multiworld(gymnasium)


MULTIWORLD_IDS: dict[str, dict[str, Any]] = {
    "quadnav/MultiWorld-v0": {"collision": "end"},
    "quadnav/MultiWorldPersistent-v0": {"collision": "stay"},
}
"""The generalist's env over a pool of worlds (:mod:`quadnav.envs.multiworld`): single
and batched entry points, belief-map observation, 500 steps."""


def _register_multiworld(gymnasium: Any) -> None:
    for env_id, kwargs in MULTIWORLD_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="quadnav.envs.multiworld:MultiWorldEnv",
                vector_entry_point="quadnav.envs.multiworld:MultiWorldVectorEnv",
                max_episode_steps=500,
                kwargs=dict(kwargs),
            )
