"""The paper's learner: Q-network, training set, fit, standard and persistent Q-learning.

Names are imported on first use, so that ``quadnav.agents.LearnerSettings`` (and the
command line, which reads it to build its options) does not pay for importing torch.

>>> from quadnav.agents import LearnerSettings, QLearner
>>> from quadnav.worlds import paper_world
>>> settings = LearnerSettings.paper(approach="persistent", max_epochs=5, max_steps=30)
>>> learner = QLearner(settings.make_task(paper_world()), settings, seed=0)
>>> [r.episode for r in learner.train(2)]
[0, 1]
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from quadnav.agents.settings import PRESETS, LearnerSettings

if TYPE_CHECKING:
    from quadnav.agents.fit import FitResult, Fitter
    from quadnav.agents.learner import CHECKPOINT_VERSION, EpisodeRecord, QLearner
    from quadnav.agents.qnetwork import INPUT_SIZE, QNetwork, state_action_matrix
    from quadnav.agents.training_set import TrainingSet
    from quadnav.agents.warmup import WarmupRows, warmup_rows

_LAZY = {
    "FitResult": "fit",
    "Fitter": "fit",
    "CHECKPOINT_VERSION": "learner",
    "EpisodeRecord": "learner",
    "QLearner": "learner",
    "INPUT_SIZE": "qnetwork",
    "QNetwork": "qnetwork",
    "state_action_matrix": "qnetwork",
    "TrainingSet": "training_set",
    "WarmupRows": "warmup",
    "warmup_rows": "warmup",
}

__all__ = [
    "CHECKPOINT_VERSION",
    "INPUT_SIZE",
    "PRESETS",
    "EpisodeRecord",
    "FitResult",
    "Fitter",
    "LearnerSettings",
    "QLearner",
    "QNetwork",
    "TrainingSet",
    "WarmupRows",
    "state_action_matrix",
    "warmup_rows",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"quadnav.agents.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'quadnav.agents' has no attribute {name!r}")
