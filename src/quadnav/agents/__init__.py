"""The paper's learner: Q-network, training set, fit, standard and persistent Q-learning."""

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
