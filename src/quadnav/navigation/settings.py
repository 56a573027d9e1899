"""The rules' constants: one settings dataclass for every agent, env and command.

:class:`NavigationSettings` holds everything that defines the navigation problem
(docs/design.md, "The problem" and "Rewards"): the voxel size and safety margin,
the ray sensor's range, the reward scale ρ and the terminal rewards, the step
budget, whether the null move exists and what a collision does. The learner's
settings, both envs and the CLI embed it rather than copying its fields.

>>> s = NavigationSettings()
>>> s.resolution, s.margin, s.ray_range, s.rho, s.max_steps, s.collision
(0.25, 0.2, 20, 100.0, 500, 'end')
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Literal

from quadnav.errors import QuadnavError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M
from quadnav.sensing import PAPER_RAY_RANGE

__all__ = [
    "COLLISIONS",
    "PAPER_COLLISION_REWARD",
    "PAPER_GOAL_REWARD",
    "PAPER_MAX_STEPS",
    "PAPER_RHO",
    "NavigationSettings",
    "SettingsError",
    "setting_help",
]

PAPER_RHO = 100.0
"""Reward scale ρ of the paper."""
PAPER_GOAL_REWARD = 100.0
"""Reward of the move that reaches the goal (the paper's terminal target)."""
PAPER_COLLISION_REWARD = -100.0
"""Reward of a move into an obstacle or out of the grid."""
PAPER_MAX_STEPS = 500
"""Decisions per episode at most."""
COLLISIONS: tuple[str, ...] = ("end", "stay")
"""What a collision does: end the episode (standard approach) or keep the robot in
place and ban the move until it next moves (persistent searching)."""

Collision = Literal["end", "stay"]


class SettingsError(QuadnavError, ValueError):
    """A settings field has a value outside its documented range."""


def setting_help(text: str) -> dict[str, str]:
    """A settings field's metadata: the help text the CLI shows for its option."""
    return {"help": text}


@dataclass(frozen=True)
class NavigationSettings:
    """The navigation problem's constants; the defaults are the paper's."""

    resolution: float = field(default=PAPER_RESOLUTION_M, metadata=setting_help(
        "voxel size in m (paper: 0.25)"))
    margin: float = field(default=PAPER_MARGIN_M, metadata=setting_help(
        "obstacle inflation in m (paper: 0.2)"))
    ray_range: int = field(default=PAPER_RAY_RANGE, metadata=setting_help(
        "length R of each of the 14 rays in voxels (paper: 20)"))
    rho: float = field(default=PAPER_RHO, metadata=setting_help("reward scale rho (paper: 100)"))
    goal_reward: float = field(default=PAPER_GOAL_REWARD, metadata=setting_help(
        "reward of the move that reaches the goal (paper: 100)"))
    collision_reward: float = field(default=PAPER_COLLISION_REWARD, metadata=setting_help(
        "reward of a move into an obstacle (paper: -100)"))
    max_steps: int = field(default=PAPER_MAX_STEPS, metadata=setting_help(
        "decisions per episode at most (paper: 500)"))
    include_null_action: bool = field(default=True, metadata=setting_help(
        "allow the null move (0, 0, 0) (paper: yes)"))
    collision: Collision = field(default="end", metadata=setting_help(
        "what a collision does: 'end' the episode or 'stay' in place and ban the move"))

    def __post_init__(self) -> None:
        value = self.resolution
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise SettingsError(f"resolution must be a positive number (m), got {value!r}")
        if not (isinstance(self.margin, int | float) and math.isfinite(self.margin)
                and self.margin >= 0):
            raise SettingsError(f"margin must be a number >= 0 (m), got {self.margin!r}")
        if isinstance(self.ray_range, bool) or not (
                isinstance(self.ray_range, int) and 1 <= self.ray_range <= 255):
            raise SettingsError(f"ray_range must be an integer in 1..255, got {self.ray_range!r}")
        for name in ("rho", "goal_reward", "collision_reward"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (
                    isinstance(value, int | float) and math.isfinite(value)):
                raise SettingsError(f"{name} must be a finite number, got {value!r}")
        if isinstance(self.max_steps, bool) or not (
                isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise SettingsError(f"max_steps must be an integer >= 1, got {self.max_steps!r}")
        if not isinstance(self.include_null_action, bool):
            raise SettingsError(
                f"include_null_action must be true or false, got {self.include_null_action!r}")
        if self.collision not in COLLISIONS:
            raise SettingsError(
                f"collision must be one of {list(COLLISIONS)}, got {self.collision!r}")

    @property
    def collision_ends(self) -> bool:
        """Whether a collision ends the episode."""
        return self.collision == "end"

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict of every field (JSON-ready)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> NavigationSettings:
        """Settings from :meth:`to_dict` output (unknown keys are an error)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise SettingsError(f"unknown navigation setting(s) {unknown}; known: {sorted(known)}")
        return cls(**data)
