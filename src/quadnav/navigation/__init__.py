"""The paper's navigation problem on a voxel grid: settings, rules, tasks and episodes.

- :class:`NavigationSettings`: the problem's constants (the paper's by default).
- :class:`NavigationTask`: one world voxelised, with its sensor, start, goal and
  the transition table that owns the rules (:mod:`quadnav.navigation.rules`).
- :class:`NavigationEpisode` / :class:`EpisodeBatch`: one robot or many stepping
  under those rules (step budget, collision bans).

The learner, both envs and the planners' comparisons read the rules from here
(docs/design.md, "Rules").
"""

from quadnav.navigation.episode import EpisodeBatch, NavigationEpisode, TableArrays, Transition
from quadnav.navigation.settings import (
    COLLISIONS,
    PAPER_COLLISION_REWARD,
    PAPER_GOAL_REWARD,
    PAPER_MAX_STEPS,
    PAPER_RHO,
    NavigationSettings,
    SettingsError,
)
from quadnav.navigation.task import STATE_SIZE, NavigationTask, StepOutcome, TransitionTable

__all__ = [
    "COLLISIONS",
    "PAPER_COLLISION_REWARD",
    "PAPER_GOAL_REWARD",
    "PAPER_MAX_STEPS",
    "PAPER_RHO",
    "STATE_SIZE",
    "EpisodeBatch",
    "NavigationEpisode",
    "NavigationSettings",
    "NavigationTask",
    "SettingsError",
    "StepOutcome",
    "TableArrays",
    "Transition",
    "TransitionTable",
]
