"""Settings of the paper's Q-learner (SPEC §5), with the ``paper`` preset.

Every constant of the learner is a field, so the CLI can be generated from this
dataclass and every run can write it beside its results. The defaults are the
paper's values; :meth:`LearnerSettings.paper` returns them, optionally with a
few fields overridden.

>>> s = LearnerSettings.paper(approach="persistent")
>>> s.approach, s.alpha, s.gamma, s.max_epochs
('persistent', 0.3, 0.9, 2000)
>>> LearnerSettings.preset("no-null", approach="persistent").include_null_action
False
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Literal

from quadnav.errors import QuadnavError
from quadnav.navigation import NavigationTask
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


def _help(text: str) -> dict[str, str]:
    return {"help": text}


@dataclass(frozen=True)
class LearnerSettings:
    """Every constant of the paper's learner; the defaults are the paper's (SPEC §5)."""

    approach: Approach = field(default="standard", metadata=_help(
        "collision policy: 'standard' ends the episode, 'persistent' stays and bans the action"))
    episodes: int = field(default=100, metadata=_help("number of Q-learning episodes (paper: 100)"))
    max_steps: int = field(default=500, metadata=_help(
        "decisions per episode at most (paper: 500)"))
    epsilon_start: float = field(default=0.8, metadata=_help(
        "exploration probability of episode 0 (paper: 0.8)"))
    epsilon_decay: float = field(default=0.95, metadata=_help(
        "factor applied to epsilon after each episode (paper: 0.95)"))
    alpha: float = field(default=0.3, metadata=_help("Q-learning step size alpha (paper: 0.3)"))
    gamma: float = field(default=0.9, metadata=_help("discount factor gamma (paper: 0.9)"))
    rho: float = field(default=100.0, metadata=_help("reward scale rho (paper: 100)"))
    collision_reward: float = field(default=-100.0, metadata=_help(
        "reward r of a move into an obstacle (paper: -100)"))
    collision_next_value: float = field(default=-100.0, metadata=_help(
        "value taken for max_b Q(y, b) after a collision (paper: -100)"))
    goal_value: float = field(default=100.0, metadata=_help(
        "terminal target of a move that reaches the goal (paper: 100)"))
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
    include_null_action: bool = field(default=True, metadata=_help(
        "allow the null move (0, 0, 0) (paper: yes)"))
    ray_range: int = field(default=20, metadata=_help("ray length R in voxels (paper: 20)"))
    resolution: float = field(default=0.25, metadata=_help("voxel size in m (paper: 0.25)"))
    margin: float = field(default=0.2, metadata=_help("obstacle inflation in m (paper: 0.2)"))
    warmup: Warmup = field(default="off", metadata=_help(
        "A* warm-up: 'off' (paper's results), 'pretrain' (paper's text), 'original' "
        "(the original code: warm-up rows kept in the training set, SPEC §7)"))
    backend: Backend = field(default="fused", metadata=_help(
        "fit implementation: 'fused' (numba, float32, same arithmetic as torch) or 'torch'"))
    epsilon_min: float = field(default=0.0, metadata=_help(
        "floor of epsilon; not in the paper (paper: 0, no floor)"))
    fit_chunk_epochs: int = field(default=32, metadata=_help(
        "epochs whose shuffles are drawn at once (a speed knob; changes the random stream)"))

    def __post_init__(self) -> None:
        if self.approach not in APPROACHES:
            raise QuadnavError(f"approach must be one of {APPROACHES}, got {self.approach!r}")
        if self.warmup not in WARMUPS:
            raise QuadnavError(f"warmup must be one of {WARMUPS}, got {self.warmup!r}")
        if self.backend not in BACKENDS:
            raise QuadnavError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        for name in ("episodes", "max_epochs", "patience"):
            if int(getattr(self, name)) < 0:
                raise QuadnavError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("max_steps", "hidden_units", "batch_size", "ray_range", "fit_chunk_epochs"):
            if int(getattr(self, name)) < 1:
                raise QuadnavError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("epsilon_start", "epsilon_decay", "epsilon_min", "gamma"):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise QuadnavError(f"{name} must lie in [0, 1], got {value}")
        if not 0.0 < self.alpha <= 1.0:
            raise QuadnavError(f"alpha must lie in (0, 1], got {self.alpha}")
        for name in ("learning_rate", "resolution"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise QuadnavError(f"{name} must be a positive number, got {value}")
        for name in ("rho", "collision_reward", "collision_next_value", "goal_value",
                     "loss_tolerance", "margin"):
            if not math.isfinite(float(getattr(self, name))):
                raise QuadnavError(f"{name} must be finite, got {getattr(self, name)}")

    @classmethod
    def paper(cls, **overrides: Any) -> LearnerSettings:
        """The paper's constants (SPEC §5), with ``overrides`` replacing named fields."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise QuadnavError(f"unknown learner setting(s) {unknown}; known: {sorted(known)}")
        return cls(**overrides)

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> LearnerSettings:
        """A named preset (see :data:`PRESETS`), with ``overrides`` on top.

        ``"paper"`` is exactly the paper (:meth:`paper`). The others change one
        documented field, for measured reasons (``benchmarks/bench_learner.py``):

        ``"original-code"``
            ``warmup="original"``: what the original scripts really ran for the
            standard approach (SPEC §7). Standard, success over the last 20 of
            100 episodes, seeds 0–3: 100/100/95/90 % with it, 0/0/0/0 % with the
            paper preset. Without the warm-up rows 84–88 % of the standard
            episodes end in a collision within a few steps, the −100 targets
            spread to every action through the network, the greedy policy then
            loops or stalls until the step limit, and the robot never comes
            nearer than 8–11 voxels to the goal (15.7 away at the start).
        ``"no-null"``
            ``include_null_action=False`` (SPEC §3 lets presets drop it). With
            the null move, the persistent approach's failed late episodes are
            stalls (hundreds of null moves once ε has decayed): last-20 success
            75/95/75/95 % (seeds 0–3); without it 95/70/100/100 %: the stalls
            go, loops between voxels remain. It does not help the standard
            approach (0 %).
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
        return cls.paper(**data)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict of every field (JSON-ready)."""
        return asdict(self)

    def epsilon(self, episode: int) -> float:
        """Exploration probability of episode ``episode`` (0-based)."""
        return max(self.epsilon_min, self.epsilon_start * self.epsilon_decay**episode)

    def make_task(self, world: World) -> NavigationTask:
        """The navigation task of ``world`` with this resolution, margin, ray range and ρ."""
        return NavigationTask.from_world(world, self.resolution, self.margin, self.ray_range,
                                         self.rho)
