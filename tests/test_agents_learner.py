"""The learner: determinism, persistent bans, standard episodes, easy-map success, checkpoints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from quadnav.agents import EpisodeRecord, LearnerSettings, QLearner, warmup_rows
from quadnav.errors import QuadnavError
from quadnav.navigation import NavigationSettings, NavigationTask
from quadnav.worlds import World, paper_world

QUICK = LearnerSettings.paper(max_steps=80, max_epochs=15)
# An open 6 × 4 × 2 room: the goal is 5 moves away.
ROOM = World(bounds=(0.0, 1.5, 0.0, 1.0, 0.0, 0.5), start=(0.1, 0.1, 0.1), goal=(1.4, 0.9, 0.4))


def learner(settings: LearnerSettings = QUICK, world: World | None = None,
            seed: int = 0) -> QLearner:
    return QLearner(settings.make_task(world or paper_world()), settings, seed=seed)


@pytest.mark.parametrize("approach", ["standard", "persistent"])
def test_same_seed_gives_identical_records(approach: str) -> None:
    settings = LearnerSettings.paper(approach=approach, max_steps=60, max_epochs=20)
    a, b = learner(settings, seed=5), learner(settings, seed=5)
    ra, rb = a.train(4), b.train(4)
    assert all(x.same_outcome(y) for x, y in zip(ra, rb, strict=True))
    assert a.epoch_losses == b.epoch_losses
    for pa, pb in zip(a.network.parameters(), b.network.parameters(), strict=True):
        assert torch.equal(pa, pb)
    c = learner(settings, seed=6)
    assert not all(x.same_outcome(y) for x, y in zip(ra, c.train(4), strict=True))


def test_generator_seed_is_accepted_and_reproducible() -> None:
    a = learner(seed=np.random.default_rng(11)).run_episode()
    b = learner(seed=np.random.default_rng(11)).run_episode()
    assert a.same_outcome(b)


def test_persistent_never_retries_a_known_collision(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[tuple[int, int, int], int, bool, tuple[int, int, int]]] = []
    original = NavigationTask.step

    def logged(self: NavigationTask, index, action):  # type: ignore[no-untyped-def]
        outcome = original(self, index, action)
        calls.append((tuple(int(i) for i in index), int(action), outcome.collided,
                      outcome.next_index))
        return outcome

    settings = LearnerSettings.paper(approach="persistent", max_steps=300, max_epochs=5)
    agent = learner(settings, seed=2)
    monkeypatch.setattr(NavigationTask, "step", logged)
    records = agent.train(3)
    assert sum(r.collisions for r in records) > 10  # the check below is not vacuous
    banned: set[int] = set()
    here = None
    for voxel, action, collided, nxt in calls:
        if voxel != here:
            here, banned = voxel, set()
        assert action not in banned, f"retried colliding action {action} at {voxel}"
        if collided:
            banned.add(action)
        elif nxt != voxel:
            here, banned = nxt, set()


def test_standard_episode_ends_at_its_collision() -> None:
    agent = learner(seed=1)
    for record in agent.train(6):
        assert record.collisions <= 1
        if record.collisions:
            assert not record.reached_goal


@pytest.mark.parametrize("approach", ["standard", "persistent"])
def test_records_describe_the_path_flown(approach: str) -> None:
    agent = learner(LearnerSettings.paper(approach=approach, max_steps=80, max_epochs=15), seed=4)
    for record in agent.train(3):
        path = record.voxel_path
        assert path.shape[1] == 3 and tuple(path[0]) == agent.task.start
        steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
        assert record.path_length == pytest.approx(float(steps.sum()))
        assert np.all(steps > 0) and np.all(np.abs(np.diff(path, axis=0)) <= 1)
        assert record.steps >= len(path) - 1 + record.collisions
        assert set(record.to_row()) >= {"episode", "epsilon", "steps", "collisions",
                                        "reached_goal", "path_length", "training_set_size",
                                        "epochs", "final_loss", "seconds"}
        assert "voxel_path" not in record.to_row()
    assert [r.epsilon for r in agent.records] == pytest.approx([0.8, 0.8 * 0.95, 0.8 * 0.95**2])
    assert len(agent.epoch_losses) == sum(r.epochs for r in agent.records)


def test_persistent_run_on_an_easy_map_reaches_the_goal() -> None:
    settings = LearnerSettings.paper(approach="persistent", max_epochs=200, margin=0.0)
    agent = learner(settings, ROOM, seed=0)
    records = agent.train(8)
    assert all(r.reached_goal for r in records[1:])
    assert agent.best_path is not None
    assert tuple(agent.best_path[-1]) == agent.task.goal
    assert agent.best_length == min(r.path_length for r in records if r.reached_goal)
    greedy = agent.greedy_path()
    assert tuple(greedy[0]) == agent.task.start
    assert np.all(np.abs(np.diff(greedy, axis=0)).max(axis=1) == 1)  # real moves only
    assert len({tuple(v) for v in greedy}) == len(greedy)  # stops before it loops


def test_standard_run_with_the_original_warmup_learns_the_path() -> None:
    # Without warm-up the standard approach does not find this goal within a few
    # episodes (collisions end them; see the benchmark); with the original code's
    # warm-up rows its greedy policy flies to the goal.
    settings = LearnerSettings.paper(max_epochs=200, margin=0.0, warmup="original")
    agent = learner(settings, ROOM, seed=0)
    records = agent.train(12)
    assert any(r.reached_goal for r in records)
    assert tuple(agent.greedy_path()[-1]) == agent.task.goal


def test_checkpoint_round_trip(tmp_path: Path) -> None:
    agent = learner(LearnerSettings.paper(approach="persistent", max_steps=40, max_epochs=10))
    agent.train(2)
    path = tmp_path / "run" / "checkpoint.pt"
    agent.save_checkpoint(path)
    data = torch.load(path, weights_only=True)
    assert {"state_dict", "settings", "version"} <= set(data)
    loaded = QLearner.load_checkpoint(path, agent.task)
    assert loaded.settings == agent.settings
    np.testing.assert_array_equal(loaded.q_values(agent.task.start),
                                  agent.q_values(agent.task.start))
    np.testing.assert_array_equal(loaded.greedy_path(), agent.greedy_path())
    with pytest.raises(QuadnavError, match="checkpoint not found"):
        QLearner.load_checkpoint(tmp_path / "missing.pt", agent.task)
    (tmp_path / "junk.pt").write_text("not a checkpoint")
    with pytest.raises(QuadnavError, match="not a quadnav checkpoint"):
        QLearner.load_checkpoint(tmp_path / "junk.pt", agent.task)


def test_warmup_rows_label_the_astar_path() -> None:
    task = NavigationTask.from_world(paper_world())
    rows = warmup_rows(task)
    n_path = len(rows.path_inputs)
    assert len(rows.targets) == 27 * n_path
    assert int(np.sum(rows.targets == 10.0)) == n_path
    for vector, label in zip(rows.inputs, rows.targets, strict=True):
        voxel = tuple(int(v) for v in vector[:3])
        action = int(np.flatnonzero(np.all(np.asarray(vector[20:]) == _actions(), axis=1))[0])
        assert (label == -100.0) == task.step(voxel, action).collided


def _actions() -> np.ndarray:
    from quadnav.grid import ACTIONS

    return ACTIONS


def test_warmup_modes() -> None:
    original = learner(LearnerSettings.paper(warmup="original", max_steps=5, max_epochs=2))
    original.run_episode()
    n_path = len(warmup_rows(original.task).path_inputs)
    assert len(original.training_set) >= 27 * n_path
    pretrain = learner(LearnerSettings.paper(warmup="pretrain", max_steps=5, max_epochs=3))
    record = pretrain.run_episode()
    assert len(pretrain.pretrain_losses) > 0
    assert record.training_set_size <= 5  # pre-training rows are not kept


def test_settings_and_task_are_checked() -> None:
    assert LearnerSettings.paper() == LearnerSettings()
    assert LearnerSettings.from_dict(LearnerSettings.paper().to_dict()) == LearnerSettings()
    assert LearnerSettings.preset("paper") == LearnerSettings.paper()
    assert LearnerSettings.preset("original-code").warmup == "original"
    assert LearnerSettings.preset("no-null", episodes=3) == LearnerSettings.paper(
        include_null_action=False, episodes=3)
    with pytest.raises(QuadnavError, match="preset"):
        LearnerSettings.preset("fast")
    with pytest.raises(QuadnavError, match="approach"):
        LearnerSettings.paper(approach="sideways")
    with pytest.raises(QuadnavError, match="episodes"):
        LearnerSettings.paper(episodes=-1)
    with pytest.raises(QuadnavError, match="unknown learner setting"):
        LearnerSettings.paper(gama=0.5)
    with pytest.raises(QuadnavError, match="does not match"):
        QLearner(NavigationTask.from_world(paper_world(), NavigationSettings(rho=50.0)),
                 LearnerSettings.paper())
    with pytest.raises(QuadnavError, match="episodes"):
        learner().train(-2)


def test_record_equality_ignores_wall_time_only() -> None:
    rec = learner().run_episode()
    fields = rec.to_row() | {"voxel_path": rec.voxel_path}
    slower = EpisodeRecord(**(fields | {"seconds": rec.seconds + 1.0}))
    assert rec.same_outcome(slower)
    assert not rec.same_outcome(EpisodeRecord(**(fields | {"steps": rec.steps + 1})))
