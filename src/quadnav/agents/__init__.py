"""The paper's learner: Q-network, training set, fit, standard and persistent Q-learning.

>>> from quadnav.worlds import paper_world
>>> settings = LearnerSettings.paper(approach="persistent", max_epochs=5, max_steps=30)
>>> learner = QLearner(settings.make_task(paper_world()), settings, seed=0)
>>> [r.episode for r in learner.train(2)]
[0, 1]
"""

from quadnav.agents.fit import FitResult, Fitter
from quadnav.agents.learner import CHECKPOINT_VERSION, EpisodeRecord, QLearner
from quadnav.agents.qnetwork import INPUT_SIZE, QNetwork, state_action_matrix
from quadnav.agents.settings import PRESETS, LearnerSettings
from quadnav.agents.training_set import TrainingSet
from quadnav.agents.warmup import WarmupRows, warmup_rows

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
