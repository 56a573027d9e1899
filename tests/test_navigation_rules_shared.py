"""One owner of the rules: the paper's learner and the envs step through the same table.

The learner's episodes are recorded transition by transition, then the same
actions are replayed in :class:`QuadnavEnv` and :class:`QuadnavVectorEnv`: every
next voxel, reward, collision, termination and truncation must be identical.
"""

from __future__ import annotations

import numpy as np
import pytest

import quadnav.agents.learner as learner_module
from quadnav.agents import LearnerSettings, QLearner
from quadnav.envs import QuadnavEnv, QuadnavVectorEnv
from quadnav.navigation import NavigationEpisode, Transition
from quadnav.worlds import paper_world


class RecordingEpisode(NavigationEpisode):
    log: list[list[Transition]] = []  # noqa: RUF012

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        RecordingEpisode.log.append([])

    def step(self, action: int) -> Transition:
        transition = super().step(action)
        RecordingEpisode.log[-1].append(transition)
        return transition


def learner_episodes(approach: str, monkeypatch: pytest.MonkeyPatch) -> tuple:
    RecordingEpisode.log = []
    monkeypatch.setattr(learner_module, "NavigationEpisode", RecordingEpisode)
    settings = LearnerSettings.paper(approach=approach, episodes=30, max_steps=120,
                                     max_epochs=30)
    QLearner(settings.make_task(paper_world()), settings, seed=2).train()
    return settings, [episode for episode in RecordingEpisode.log if episode]


@pytest.mark.parametrize("approach", ["standard", "persistent"])
def test_the_learner_and_the_single_env_give_identical_transitions(
        approach: str, monkeypatch: pytest.MonkeyPatch) -> None:
    settings, episodes = learner_episodes(approach, monkeypatch)
    assert sum(len(e) for e in episodes) > 60
    assert any(t.collided for e in episodes for t in e)
    env = QuadnavEnv(settings=settings.navigation)
    for episode in episodes:
        env.reset(seed=0)
        table = env.task.table
        for t in episode:
            obs, reward, terminated, truncated, info = env.step(t.action)
            assert tuple(obs[:3].astype(int)) == table.index(t.next_voxel)
            assert (reward, terminated, truncated) == (t.reward, t.terminated, t.truncated)
            assert (info["collided"], info["is_success"]) == (t.collided, t.reached_goal)


@pytest.mark.parametrize("approach", ["standard", "persistent"])
def test_the_learner_and_the_batched_env_give_identical_transitions(
        approach: str, monkeypatch: pytest.MonkeyPatch) -> None:
    settings, episodes = learner_episodes(approach, monkeypatch)
    envs = QuadnavVectorEnv(1, settings=settings.navigation)
    for episode in episodes:
        envs.reset(seed=0)
        for t in episode:
            obs, reward, terminated, truncated, info = envs.step(np.array([t.action]))
            assert int(np.ravel_multi_index(obs[0, :3].astype(int), envs.task.grid.shape)) \
                == t.next_voxel
            assert (reward[0], terminated[0], truncated[0]) == (
                t.reward, t.terminated, t.truncated)
            assert bool(info["collided"][0]) == t.collided


@pytest.mark.parametrize("collision", ["end", "stay"])
def test_advance_masked_is_advance_then_the_mask_rule(collision):
    """The env's one-call step equals advance() followed by action_mask_row, on a
    random walk through fresh (unfilled) and known voxels alike."""
    from quadnav.navigation import NavigationSettings, NavigationTask
    from quadnav.navigation.rules import action_mask_row

    task = NavigationTask.from_world(paper_world(), NavigationSettings(collision=collision))
    other = NavigationTask.from_world(paper_world(), NavigationSettings(collision=collision))
    columns = np.arange(27, dtype=np.int64)
    mask, expected = np.empty((1, 27), np.int8), np.empty((1, 27), np.int8)
    rng = np.random.default_rng(3)
    fused, plain = NavigationEpisode(task), NavigationEpisode(other)
    written = 0
    for action in rng.integers(0, 27, 3000):
        if fused.done:
            fused, plain = NavigationEpisode(task), NavigationEpisode(other)
        *outcome, masked = fused.advance_masked(int(action), columns, mask)
        assert tuple(outcome) == plain.advance(int(action))
        assert (fused.voxel, fused.bans, fused.steps) == (plain.voxel, plain.bans, plain.steps)
        action_mask_row(other.table.sensed_blocked, plain.voxel, plain.bans, columns,
                        expected, 0)
        if masked:
            written += 1
            assert np.array_equal(mask, expected)
    assert written > 1000  # most steps land on voxels whose rows are filled


def test_advance_masked_refuses_arrays_the_compiled_kernel_cannot_take():
    from quadnav.navigation import NavigationTask

    episode = NavigationEpisode(NavigationTask.from_world(paper_world()))
    with pytest.raises(TypeError, match="mask must be a C-ordered int8"):
        episode.advance_masked(22, np.arange(27, dtype=np.int64), np.empty((1, 27), np.int64))
    with pytest.raises(TypeError, match="columns must be a C-ordered int64"):
        episode.advance_masked(22, np.arange(27, dtype=np.int32), np.empty((1, 27), np.int8))
    assert episode.steps == 0
