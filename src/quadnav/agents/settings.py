"""Settings of the paper's Q-learner, with the ``paper`` preset (docs/design.md, "The learner").

The navigation problem's constants (voxels, rays, rewards, step budget, null
move, what a collision does) are one embedded
:class:`~quadnav.navigation.NavigationSettings`; this dataclass adds only the
learner's own: exploration, the Q-target constants α, γ and the value after a
collision, the network and its fit. The approach is the navigation's collision
rule: ``"standard"`` ends the episode at a collision, ``"persistent"`` stays.
:meth:`LearnerSettings.paper` takes any field of either, by name.

>>> s = LearnerSettings.paper(approach="persistent")
>>> s.approach, s.alpha, s.gamma, s.max_epochs, s.navigation.collision
('persistent', 0.3, 0.9, 2000, 'stay')
>>> LearnerSettings.preset("no-null", approach="persistent").navigation.include_null_action
False
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Literal

from quadnav.errors import QuadnavError
from quadnav.navigation import PAPER_COLLISION_REWARD, NavigationSettings, NavigationTask
from quadnav.navigation.settings import setting_help as _help
from quadnav.worlds import World

__all__ = ["APPROACHES", "BACKENDS", "PRESETS", "WARMUPS", "LearnerSettings"]

APPROACHES = ("standard", "persistent")
WARMUPS = ("off", "pretrain", "original")
BACKENDS = ("fused", "torch")
PRESETS = ("paper", "original-code", "no-null")
"""Names accepted by :meth:`LearnerSettings.preset`; only ``"paper"`` is the paper."""

Approach = Literal["standard", "persistent"]
Warmup = Literal["off", "pretrain", "original"]
Backend = Literal["fused", "torch"]

_COLLISION_OF = {"standard": "end", "persistent": "stay"}
_APPROACH_OF = {rule: approach for approach, rule in _COLLISION_OF.items()}
_NAVIGATION_FIELDS = frozenset(f.name for f in fields(NavigationSettings))


@dataclass(frozen=True)
class LearnerSettings:
    """Every constant of the paper's learner; the defaults are the paper's."""

    navigation: NavigationSettings = field(default_factory=NavigationSettings, metadata=_help(
        "the navigation problem (voxels, rays, rewards, step budget, collision rule)"))
    episodes: int = field(default=100, metadata=_help("number of Q-learning episodes (paper: 100)"))
    epsilon_start: float = field(default=0.8, metadata=_help(
        "exploration probability of episode 0 (paper: 0.8)"))
    epsilon_decay: float = field(default=0.95, metadata=_help(
        "factor applied to epsilon after each episode (paper: 0.95)"))
    alpha: float = field(default=0.3, metadata=_help("Q-learning step size alpha (paper: 0.3)"))
    gamma: float = field(default=0.9, metadata=_help("discount factor gamma (paper: 0.9)"))
    collision_next_value: float = field(default=PAPER_COLLISION_REWARD, metadata=_help(
        "value taken for max_b Q(y, b) after a collision (paper: -100)"))
    hidden_units: int = field(default=50, metadata=_help(
        "units in each of the two hidden layers (paper: 50)"))
    learning_rate: float = field(default=1e-3, metadata=_help("Adam learning rate (paper: 1e-3)"))
    batch_size: int = field(default=20, metadata=_help("mini-batch size of the fit (paper: 20)"))
    max_epochs: int = field(default=2000, metadata=_help(
        "epochs of the fit after each episode at most (paper: 2000)"))
    loss_tolerance: float = field(default=1e-4, metadata=_help(
        "stop the fit when an epoch's MSE falls below this (paper: 1e-4)"))
    patience: int = field(default=30, metadata=_help(
        "stop the fit when the best epoch loss has not improved for this many epochs (paper: 30)"))
    warmup: Warmup = field(default="off", metadata=_help(
        "A* warm-up: 'off' (paper's results), 'pretrain' (paper's text), 'original' "
        "(the original code: warm-up rows kept in the training set, docs/design.md)"))
    backend: Backend = field(default="fused", metadata=_help(
        "fit implementation: 'fused' (numba, float32, same arithmetic as torch) or 'torch'"))
    epsilon_min: float = field(default=0.0, metadata=_help(
        "floor of epsilon; not in the paper (paper: 0, no floor)"))
    fit_chunk_epochs: int = field(default=32, metadata=_help(
        "epochs whose shuffles are drawn at once (a speed knob; changes the random stream)"))

    def __post_init__(self) -> None:
        if not isinstance(self.navigation, NavigationSettings):
            raise QuadnavError(f"navigation must be NavigationSettings, got {self.navigation!r}")
        if self.warmup not in WARMUPS:
            raise QuadnavError(f"warmup must be one of {WARMUPS}, got {self.warmup!r}")
        if self.backend not in BACKENDS:
            raise QuadnavError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        for name in ("episodes", "max_epochs", "patience"):
            if int(getattr(self, name)) < 0:
                raise QuadnavError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("hidden_units", "batch_size", "fit_chunk_epochs"):
            if int(getattr(self, name)) < 1:
                raise QuadnavError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("epsilon_start", "epsilon_decay", "epsilon_min", "gamma"):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise QuadnavError(f"{name} must lie in [0, 1], got {value}")
        if not 0.0 < self.alpha <= 1.0:
            raise QuadnavError(f"alpha must lie in (0, 1], got {self.alpha}")
        value = float(self.learning_rate)
        if not (math.isfinite(value) and value > 0):
            raise QuadnavError(f"learning_rate must be a positive number, got {value}")
        for name in ("collision_next_value", "loss_tolerance"):
            if not math.isfinite(float(getattr(self, name))):
                raise QuadnavError(f"{name} must be finite, got {getattr(self, name)}")

    @property
    def approach(self) -> Approach:
        """``"standard"`` (a collision ends the episode) or ``"persistent"`` (the robot
        stays and the move is banned until it next moves): the navigation's rule."""
        return _APPROACH_OF[self.navigation.collision]  # type: ignore[return-value]

    @classmethod
    def paper(cls, **overrides: Any) -> LearnerSettings:
        """The paper's constants, with ``overrides`` replacing named fields: the
        learner's own, ``approach``, or any field of :class:`NavigationSettings`."""
        return cls().replace(**overrides)

    def replace(self, **changes: Any) -> LearnerSettings:
        """These settings with named fields changed (learner, navigation or ``approach``)."""
        own = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - own - _NAVIGATION_FIELDS - {"approach"})
        if unknown:
            raise QuadnavError(f"unknown learner setting(s) {unknown}; known: "
                               f"{sorted(own | _NAVIGATION_FIELDS | {'approach'})}")
        navigation = {k: changes.pop(k) for k in list(changes) if k in _NAVIGATION_FIELDS}
        if "approach" in changes:
            approach = changes.pop("approach")
            if approach not in APPROACHES:
                raise QuadnavError(f"approach must be one of {APPROACHES}, got {approach!r}")
            navigation["collision"] = _COLLISION_OF[approach]
        base = changes.pop("navigation", self.navigation)
        try:
            if navigation:
                base = dataclasses.replace(base, **navigation)
            return dataclasses.replace(self, navigation=base, **changes)
        except (TypeError, ValueError) as error:
            raise QuadnavError(str(error)) from None

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> LearnerSettings:
        """A named preset (see :data:`PRESETS`), with ``overrides`` on top.

        ``"paper"`` is exactly the paper (:meth:`paper`). The others change one
        documented field, for the measured reasons in docs/design.md ("Presets"):

        ``"original-code"``
            ``warmup="original"``: what the original scripts really ran for the
            standard approach (A* warm-up rows kept in the training set and refit
            every episode).
        ``"no-null"``
            ``include_null_action=False``: the persistent approach's failed late
            episodes are stalls on the null move; without it they go.
        """
        if name not in PRESETS:
            raise QuadnavError(f"unknown learner preset {name!r}; expected one of {PRESETS}")
        changes: dict[str, dict[str, Any]] = {
            "paper": {}, "original-code": {"warmup": "original"},
            "no-null": {"include_null_action": False}}
        return cls.paper(**(changes[name] | overrides))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LearnerSettings:
        """Settings from :meth:`to_dict` output (unknown keys are an error)."""
        data = dict(data)
        approach = data.pop("approach", None)
        navigation = data.pop("navigation", {})
        if not isinstance(navigation, dict):
            raise QuadnavError(f"navigation settings must be a mapping, got {navigation!r}")
        settings = cls.paper(**data, **navigation)
        if approach is not None and approach != settings.approach:
            raise QuadnavError(f"approach {approach!r} disagrees with the collision rule "
                               f"{settings.navigation.collision!r}")
        return settings

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict of every field (JSON-ready), with ``approach`` for readers."""
        return {"approach": self.approach, **dataclasses.asdict(self)}

    def epsilon(self, episode: int) -> float:
        """Exploration probability of episode ``episode`` (0-based)."""
        return max(self.epsilon_min, self.epsilon_start * self.epsilon_decay**episode)

    def make_task(self, world: World, *, start: Sequence[float] | None = None,
                  goal: Sequence[float] | None = None) -> NavigationTask:
        """The navigation task of ``world`` under these settings (start/goal in m
        replace the world's own)."""
        return NavigationTask.from_world(world, self.navigation, start=start, goal=goal)
