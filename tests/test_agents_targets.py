"""Q-learning targets by hand on a 6-voxel corridor (docs/design.md, "The learner")."""

from __future__ import annotations

import numpy as np
import pytest

from quadnav.agents import LearnerSettings, QLearner
from quadnav.grid import ACTIONS, NULL_ACTION
from quadnav.worlds import World

# 6 × 1 × 1 voxels of 0.25 m, no obstacles: start voxel (0,0,0), goal voxel (5,0,0).
CORRIDOR = World(bounds=(0.0, 1.5, 0.0, 0.25, 0.0, 0.25), start=(0.1, 0.1, 0.1),
                 goal=(1.4, 0.1, 0.1))
PLUS_X = 22       # (+1, 0, 0)
MINUS_X = 4       # (−1, 0, 0): out of the grid from voxel 0


def make(**overrides: object) -> QLearner:
    settings = LearnerSettings.paper(margin=0.0, max_epochs=0, **overrides)
    return QLearner(settings.make_task(CORRIDOR), settings, seed=3)


def test_action_indices_are_the_offsets_used_here() -> None:
    assert ACTIONS[PLUS_X].tolist() == [1, 0, 0]
    assert ACTIONS[MINUS_X].tolist() == [-1, 0, 0]


def test_normal_step_target_by_hand() -> None:
    learner = make()
    q = learner.q_values((0, 0, 0))
    q_next = learner.q_values((1, 0, 0))
    target, outcome = learner.target((0, 0, 0), PLUS_X)
    # Dc = 5, Dn = 4 voxels: r = 100 (5 − 4) / 5 = 20.
    assert outcome.reward == pytest.approx(20.0)
    assert not outcome.collided and not outcome.reached_goal
    expected = float(q[PLUS_X]) + 0.3 * (20.0 + 0.9 * float(q_next.max()) - float(q[PLUS_X]))
    assert target == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_collision_target_is_0_7_q_minus_57() -> None:
    learner = make()
    q = float(learner.q_values((0, 0, 0))[MINUS_X])
    target, outcome = learner.target((0, 0, 0), MINUS_X)
    assert outcome.collided
    assert target == pytest.approx(0.7 * q - 57.0, abs=1e-9)


def test_goal_target_is_100() -> None:
    target, outcome = make().target((4, 0, 0), PLUS_X)
    assert outcome.reached_goal
    assert target == 100.0


def test_next_value_is_max_over_the_action_set_only() -> None:
    learner = make(include_null_action=False)
    q = float(learner.q_values((0, 0, 0))[PLUS_X])
    q_next = np.delete(learner.q_values((1, 0, 0)), NULL_ACTION).max()
    target, _ = learner.target((0, 0, 0), PLUS_X)
    assert target == pytest.approx(q + 0.3 * (20.0 + 0.9 * float(q_next) - q), rel=1e-12)


@pytest.mark.parametrize("approach", ["standard", "persistent"])
def test_episode_stores_these_targets(approach: str) -> None:
    # No fit (max_epochs=0): the weights stay those the episode used.
    learner = make(approach=approach, epsilon_start=0.5, max_steps=40)
    record = learner.run_episode()
    rows = learner.training_set
    assert len(rows) == record.training_set_size > 0
    for vector, stored in zip(rows.inputs, rows.targets, strict=True):
        voxel = tuple(int(v) for v in vector[:3])
        action = int(np.flatnonzero(np.all(ACTIONS == vector[20:], axis=1))[0])
        expected, _ = learner.target(voxel, action)
        assert float(stored) == pytest.approx(expected, rel=1e-6, abs=1e-5)
