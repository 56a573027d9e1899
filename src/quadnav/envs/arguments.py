"""Arguments shared by the single and the batched env: worlds, settings, actions."""

from __future__ import annotations

import dataclasses
import numbers
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from quadnav.envs.tables import EnvArgumentError
from quadnav.navigation import NavigationSettings
from quadnav.worlds import World, paper_world

__all__ = [
    "RESET_OPTIONS",
    "UNLIMITED_STEPS",
    "WorldArg",
    "check_action",
    "check_reset_options",
    "env_settings",
    "load_fixed_world",
]

WorldArg = str | os.PathLike[str] | World
"""``"paper"`` (or ``"fixed"``), ``"random"``, a world JSON file, or a :class:`World`."""
UNLIMITED_STEPS = 2**62
"""The env's own step budget when Gymnasium's ``TimeLimit`` keeps it (``max_steps=None``)."""
RESET_OPTIONS = ("world", "start", "goal")
"""Keys ``reset(options=...)`` accepts: a world (as ``world=``), start and goal points (m)."""


def load_fixed_world(world: WorldArg) -> World:
    """The world named by ``world`` (anything but ``"random"``)."""
    if isinstance(world, World):
        return world
    if isinstance(world, str) and world in ("paper", "fixed"):
        return paper_world()
    if isinstance(world, str | os.PathLike):
        return World.from_file(world)
    raise EnvArgumentError(
        f"world must be 'paper', 'random', a JSON file or a World, got {world!r}"
    )


def env_settings(settings: NavigationSettings | None, overrides: Mapping[str, Any]
                 ) -> NavigationSettings:
    """``settings`` (default: the paper's) with ``overrides`` of its fields.

    ``max_steps=None`` leaves the step budget to Gymnasium's ``TimeLimit`` (what the
    registered ids do: ``gymnasium.make(id, max_episode_steps=N)`` sets it).
    """
    base = NavigationSettings() if settings is None else settings
    if not isinstance(base, NavigationSettings):
        raise EnvArgumentError(f"settings must be NavigationSettings, got {base!r}")
    known = {f.name for f in dataclasses.fields(NavigationSettings)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise EnvArgumentError(f"unknown env argument(s) {unknown}; navigation settings are "
                               f"{sorted(known)}")
    changes = dict(overrides)
    if "max_steps" in changes and changes["max_steps"] is None:
        changes["max_steps"] = UNLIMITED_STEPS
    try:
        return dataclasses.replace(base, **changes)
    except (TypeError, ValueError) as error:
        raise EnvArgumentError(str(error)) from None


def check_action(action: Any, width: int) -> int:
    """``action`` as an int in ``0..width-1``; floats, strings and bools are refused."""
    if type(action) is int and 0 <= action < width:  # the common case, fast
        return action
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action[()]
    if isinstance(action, bool | np.bool_) or not isinstance(action, numbers.Integral):
        raise EnvArgumentError(f"action must be an integer in 0..{width - 1}, got {action!r}")
    value = int(action)
    if not 0 <= value < width:
        raise EnvArgumentError(f"action must be in 0..{width - 1}, got {value}")
    return value


def check_reset_options(options: Mapping[str, Any] | None) -> dict[str, Any]:
    """The options of ``reset`` as a dict, refusing unknown keys."""
    if not options:
        return {}
    if not isinstance(options, Mapping):
        raise EnvArgumentError(f"reset options must be a dict, got {options!r}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise EnvArgumentError(f"unknown reset option(s) {unknown}; expected some of "
                               f"{list(RESET_OPTIONS)}")
    out = dict(options)
    for key in ("start", "goal"):
        if key in out and out[key] is not None:
            try:
                point = np.asarray(out[key], dtype=float)
            except (TypeError, ValueError):
                point = np.empty(0)
            if point.shape != (3,) or not np.all(np.isfinite(point)):
                raise EnvArgumentError(f"reset option {key!r} must be 3 finite numbers (m), "
                                       f"got {out[key]!r}")
            out[key] = tuple(float(c) for c in point)
    return out

