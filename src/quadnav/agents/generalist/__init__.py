"""The generalist: one learned policy for worlds it has never seen (docs/design.md).

A Q-network over a belief-map observation (:mod:`quadnav.envs.belief`), trained
with targets from the full-map optimum of thousands of worlds on the states it
visits itself (:mod:`quadnav.agents.generalist.training`). The package ships
trained weights: ``load_generalist("default")``.

>>> agent = load_generalist("default")
>>> from quadnav.navigation import NavigationTask
>>> from quadnav.worlds import paper_world
>>> agent.run_episode(NavigationTask.from_world(paper_world()), max_steps=500).reached_goal
True
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadnav.agents.generalist.settings import WEIGHTS_FILE, GeneralistSettings, TrainingError

if TYPE_CHECKING:
    from quadnav.agents.generalist.agent import (
        EvaluationResult,
        GeneralistAgent,
        GeneralistEpisode,
    )
    from quadnav.agents.generalist.network import GeneralistNet
    from quadnav.agents.generalist.training import train_generalist

# torch loads with these, not with the package: the CLI's parser reads the settings only.
_LAZY = {
    "EvaluationResult": "agent",
    "GeneralistAgent": "agent",
    "GeneralistEpisode": "agent",
    "GeneralistNet": "network",
    "train_generalist": "training",
}

__all__ = [
    "DEFAULT_WEIGHTS",
    "EvaluationResult",
    "GeneralistAgent",
    "GeneralistEpisode",
    "GeneralistNet",
    "GeneralistSettings",
    "TrainingError",
    "load_generalist",
    "train_generalist",
]

DEFAULT_WEIGHTS = Path(__file__).with_name("default_weights.pt")
"""The shipped agent's weights: ``quadnav generalist train --output-dir runs/generalist-seed0
--seed 0`` (10 min 36 s on 2 cores, the same tensors bit for bit), with the decision
settings chosen afterwards; ``DEFAULT_WEIGHTS.md`` beside it says so in full."""


def load_generalist(path: str | os.PathLike[str] = "default") -> GeneralistAgent:
    """The generalist stored at ``path``: ``"default"`` (the shipped weights), a weights
    file, or a training run folder (its ``generalist.pt``, else its last checkpoint)."""
    if str(path) == "default":
        target = DEFAULT_WEIGHTS
    else:
        target = Path(path)
        if target.is_dir():
            target = target / WEIGHTS_FILE
    if not target.exists():
        raise TrainingError(f"no generalist weights at {target}")
    from quadnav.agents.generalist.agent import GeneralistAgent, check_decision_settings
    from quadnav.agents.generalist.training import load_weights

    net, settings = load_weights(target)
    check_decision_settings(settings, str(target))
    agent = GeneralistAgent(net, settings)
    agent.warm_up()
    return agent


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"quadnav.agents.generalist.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'quadnav.agents.generalist' has no attribute {name!r}")
