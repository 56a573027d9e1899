"""The A* warm-up rows of the paper (docs/design.md, "The learner" and "Presets").

For every voxel of the A* path except the goal, each action gets a label: 10
for the action the path takes, −100 for a move into an obstacle (or out of the
grid), 0 for any other move. The paper pre-trains on these rows ("pretrain");
the original code instead kept them in its training set and refit them every
episode, adding the path action 26 more times labelled 100 ("original").

>>> from quadnav.navigation import NavigationTask
>>> from quadnav.worlds import paper_world
>>> rows = warmup_rows(NavigationTask.from_world(paper_world()))
>>> rows.inputs.shape[1], sorted(set(rows.targets.tolist()))
(23, [-100.0, 0.0, 10.0])
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from quadnav.agents.qnetwork import INPUT_SIZE, state_action_matrix
from quadnav.grid import ACTIONS, action_set
from quadnav.navigation import NavigationTask
from quadnav.planners import astar

__all__ = [
    "ORIGINAL_EXTRA_COPIES",
    "ORIGINAL_EXTRA_LABEL",
    "PATH_LABEL",
    "WarmupRows",
    "warmup_rows",
]

PATH_LABEL = 10.0
OBSTACLE_LABEL = -100.0
OTHER_LABEL = 0.0
ORIGINAL_EXTRA_COPIES = 26
"""The original code appended the path action this many extra times per path state."""
ORIGINAL_EXTRA_LABEL = 100.0


@dataclass(frozen=True)
class WarmupRows:
    """Labelled state-action rows from the A* path."""

    inputs: np.ndarray
    """``(n, 23)`` float32 state-action vectors, one per (path voxel, allowed action)."""
    targets: np.ndarray
    """``(n,)`` float32 labels: 10, −100 or 0."""
    path_inputs: np.ndarray
    """``(m, 23)`` the vectors of the actions the path takes (one per path voxel)."""


def warmup_rows(task: NavigationTask, include_null_action: bool = True) -> WarmupRows:
    """Rows labelled 10 / −100 / 0 along the A* path from ``task.start`` to ``task.goal``.

    The path is A*'s with the paper's Euclidean heuristic (its Section 2.2): among
    equally short paths, the one the paper's planner would pick.
    """
    path = astar(task.grid, task.start, task.goal, heuristic="euclidean").voxel_path
    actions = action_set(include_null_action)
    inputs, targets, chosen = [], [], []
    for here, there in itertools.pairwise(path):
        offset = np.asarray(there) - np.asarray(here)
        taken = int(np.flatnonzero(np.all(ACTIONS == offset, axis=1))[0])
        matrix = state_action_matrix(task.observe(here))
        for a in actions:
            if a == taken:
                label = PATH_LABEL
            elif task.step(here, int(a)).collided:
                label = OBSTACLE_LABEL
            else:
                label = OTHER_LABEL
            inputs.append(matrix[a])
            targets.append(label)
        chosen.append(matrix[taken])
    return WarmupRows(
        np.asarray(inputs, dtype=np.float32).reshape(-1, INPUT_SIZE),
        np.asarray(targets, dtype=np.float32),
        np.asarray(chosen, dtype=np.float32).reshape(-1, INPUT_SIZE),
    )
