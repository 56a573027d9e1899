"""The settings of a generalist training run, without torch (``quadnav generalist train
--help`` and the full CLI parser read them; docs/design.md, "The generalist").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from quadnav.envs.pool import DEFAULT_SIZES
from quadnav.errors import QuadnavError

__all__ = ["WEIGHTS_FILE", "GeneralistSettings", "TrainingError"]

WEIGHTS_FILE = "generalist.pt"
"""The trained network's file in a run folder."""


class TrainingError(QuadnavError, ValueError):
    """A training setting is invalid, or a run folder holds a different run."""


@dataclass(frozen=True)
class GeneralistSettings:
    """Everything that decides a generalist training run (same settings ⇒ same weights)."""

    seed: int = 0
    """Seed of the world pool, the robots' episodes, the behaviour and the network."""
    pool_size: int = 2000
    """Distinct training worlds (cycling over families × sizes)."""
    families: tuple[str, ...] = ()
    """World families of :mod:`quadnav.worldgen` (empty: every registered family)."""
    sizes: tuple[str, ...] = DEFAULT_SIZES
    """World sizes (names or ``WxDxH`` in m)."""
    num_envs: int = 256
    """Robots stepped together."""
    rollout_steps: int = 64
    """Steps per robot collected in one round."""
    rounds: int = 800
    """Rounds of collection + fitting."""
    rounds_per_checkpoint: int = 25
    """Rounds per segment (a checkpoint after each)."""
    epochs: int = 2
    """Passes over a round's samples."""
    minibatch: int = 1024
    """Samples per gradient step."""
    learning_rate: float = 1e-3
    """Adam step size."""
    hidden: int = 256
    """Width of the network's hidden layers."""
    beta_rounds: int = 150
    """Rounds over which the teacher's share falls linearly from 1 to 0."""
    epsilon: float = 0.05
    """Share of random allowed moves in the behaviour (state diversity)."""
    blocked_q: float = -10.0
    """Target of a move into an obstacle or a voxel without a path."""
    floor_q: float = -8.0
    """Lowest target of a free move (advantages below are clipped)."""
    max_steps: int = 500
    """Episode budget in training."""
    revisit_penalty: float = 2.0
    """λ of the decision rule ``argmax q(a) − λ·visits(a)``, in training and after it."""
    init: str = ""
    """Start from these weights instead of random ones: a run folder, a weights file or
    ``default`` (the shipped agent); empty: random initial weights from ``seed``."""
    fine_tune_rounds: int = 0
    """Rounds of DQN fine-tuning after the teacher's ``rounds`` (0: none); the first
    ``value_rounds`` of them fit only the value head
    (:mod:`quadnav.agents.generalist.fine_tuning`)."""
    value_rounds: int = 10
    """Fine-tuning rounds that fit the value head to the teacher's ``−C(s)`` first."""
    fine_tune_learning_rate: float = 1e-4
    """Adam step size of the fine-tuning stage."""
    gamma: float = 1.0
    """Discount of the fine-tuning stage's TD targets (rewards are path costs)."""
    collision_cost: float = 10.0
    """Cost of a move into an obstacle in the fine-tuning reward, on top of its length."""
    teacher_weight: float = 1.0
    """Weight of the teacher's regression loss on the move values kept in the TD rounds
    (0: pure Double DQN, which forgets the teacher within a few rounds)."""
    threads: int = 1
    """torch threads (weights are identical for the same seed and thread count); one is
    2.5x faster than two on a busy 2-core machine (no OpenMP barriers to wait at)."""
    minutes: float | None = field(default=None, compare=False)
    """Wall-time budget: stop after the segment that passes it (then fewer rounds ran)."""

    def __post_init__(self) -> None:
        for name in ("pool_size", "num_envs", "rollout_steps", "rounds",
                     "rounds_per_checkpoint", "epochs", "minibatch", "hidden", "max_steps",
                     "threads", "fine_tune_rounds", "value_rounds"):
            value = getattr(self, name)
            least = 0 if name in ("rounds", "fine_tune_rounds", "value_rounds") else 1
            if isinstance(value, bool) or not (isinstance(value, int) and value >= least):
                raise TrainingError(f"{name} must be an integer >= {least}, got {value!r}")
        if self.rounds == 0 and not (self.init and self.fine_tune_rounds):
            raise TrainingError("rounds may be 0 only with --init and --fine-tune-rounds "
                                "(fine-tuning trained weights), got rounds=0")
        if not 0.0 < self.gamma <= 1.0:
            raise TrainingError(f"gamma must lie in (0, 1], got {self.gamma!r}")
        for name in ("fine_tune_learning_rate", "learning_rate"):
            if not getattr(self, name) > 0:
                raise TrainingError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not self.teacher_weight >= 0:
            raise TrainingError(f"teacher_weight must be >= 0, got {self.teacher_weight!r}")
        if not self.collision_cost >= 0:
            raise TrainingError(f"collision_cost must be >= 0, got {self.collision_cost!r}")
        if not 0.0 <= self.epsilon <= 1.0:
            raise TrainingError(f"epsilon must lie in [0, 1], got {self.epsilon!r}")
        if self.minutes is not None and not self.minutes > 0:
            raise TrainingError(f"minutes must be > 0, got {self.minutes!r}")

    @property
    def total_rounds(self) -> int:
        """The teacher's rounds and the fine-tuning rounds."""
        return self.rounds + self.fine_tune_rounds

    def document(self) -> dict[str, Any]:
        """The settings as JSON-ready values (``minutes`` excluded: it does not decide weights)."""
        doc = dataclasses.asdict(self)
        doc.pop("minutes")
        doc["families"], doc["sizes"] = list(self.families), list(self.sizes)
        return doc
