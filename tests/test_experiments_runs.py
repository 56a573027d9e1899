"""Training runs written to a run folder: contents, determinism, atomic publication."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from quadnav.agents import LearnerSettings, QLearner
from quadnav.errors import InvalidPointError, QuadnavError
from quadnav.experiments.records import EPISODE_COLUMNS, read_episodes_csv
from quadnav.experiments.runs import prepare_run, run_name, train_run
from quadnav.planners import path_cost
from quadnav.worlds import Block, World

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# 4×4×2 free voxels, no blocks: a few random-ish persistent episodes reach the goal.
TINY = World(bounds=(0.0, 1.0, 0.0, 1.0, 0.0, 0.5), start=(0.1, 0.1, 0.1),
             goal=(0.9, 0.9, 0.4), name="tiny")
FAST = LearnerSettings.paper(approach="persistent", episodes=6, max_epochs=10)


def _without_wall_time(path) -> list[list[str]]:
    rows = [line.split(",") for line in path.read_text().splitlines()]
    drop = rows[0].index("seconds")
    return [row[:drop] + row[drop + 1:] for row in rows]


def test_run_folder_contents(tmp_path) -> None:
    result = train_run(TINY, FAST, 0, tmp_path)
    folder = tmp_path / "persistent-tiny-seed0"
    assert result.folder == folder
    assert sorted(p.name for p in tmp_path.iterdir()) == [folder.name]  # no .partial left
    names = {p.name for p in folder.iterdir()}
    assert names == {"settings.json", "episodes.csv", "epochs.csv", "best_path.json",
                     "checkpoint.pt", "training_state.pt", "loss.png", "success.png",
                     "best_path.png"}
    for png in ("loss.png", "success.png", "best_path.png"):
        assert (folder / png).read_bytes()[:8] == PNG_MAGIC

    settings = json.loads((folder / "settings.json").read_text())
    assert settings["seed"] == 0 and settings["settings"] == FAST.to_dict()
    assert settings["versions"]["torch"] == torch.__version__
    assert settings["world"] == TINY.to_dict()

    rows = read_episodes_csv(folder / "episodes.csv")
    assert [int(r["episode"]) for r in rows] == [r.episode for r in result.records]
    assert sum(r["reached_goal"] for r in rows) == sum(result.reached) > 0
    epochs = (folder / "epochs.csv").read_text().splitlines()
    assert len(epochs) - 1 == len(result.epoch_losses) == sum(r.epochs for r in result.records)

    best = json.loads((folder / "best_path.json").read_text())
    assert best["path"][0] == list(TINY.start) and best["path"][-1] == list(TINY.goal)
    assert np.array_equal(best["voxel_path"], result.best_path)
    assert best["cost_voxels"] == pytest.approx(result.best_cost)
    successful = [r.path_length for r in result.records if r.reached_goal]
    assert result.best_cost == pytest.approx(min(successful))
    assert result.cost_ratio >= 1.0 - 1e-12  # equal to A* up to summation order
    assert result.best_path is not None and path_cost(result.best_path) == result.best_cost

    checkpoint = torch.load(folder / "checkpoint.pt", weights_only=True)
    assert checkpoint["settings"] == FAST.to_dict()
    loaded = QLearner.load_checkpoint(folder / "checkpoint.pt", FAST.make_task(TINY))
    assert loaded.settings == FAST


def test_same_seed_same_episodes_csv(tmp_path) -> None:
    # Only the wall-time column "seconds" may differ between two runs with one seed.
    first = train_run(TINY, FAST, 3, tmp_path / "a").folder
    second = train_run(TINY, FAST, 3, tmp_path / "b").folder
    other = train_run(TINY, FAST, 4, tmp_path / "c").folder
    assert _without_wall_time(first / "episodes.csv") == _without_wall_time(
        second / "episodes.csv")
    assert (first / "epochs.csv").read_text() == (second / "epochs.csv").read_text()
    assert _without_wall_time(first / "episodes.csv") != _without_wall_time(
        other / "episodes.csv")
    assert _without_wall_time(first / "episodes.csv")[0] == [
        c for c in EPISODE_COLUMNS if c != "seconds"]


def test_failed_run_leaves_no_folder(tmp_path, monkeypatch) -> None:
    def boom(self, episodes=None, callback=None):
        self.run_episode()
        raise RuntimeError("learner failed")

    monkeypatch.setattr(QLearner, "train", boom)
    with pytest.raises(RuntimeError, match="learner failed"):
        train_run(TINY, FAST, 0, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_interrupted_run_keeps_its_episodes(tmp_path, monkeypatch) -> None:
    real_train = QLearner.train

    def interrupted(self, episodes=None, callback=None):
        def stop_after_two(record):
            callback(record)
            if record.episode == 1:
                raise KeyboardInterrupt

        return real_train(self, episodes, stop_after_two)

    monkeypatch.setattr(QLearner, "train", interrupted)
    with pytest.raises(KeyboardInterrupt):
        train_run(TINY, FAST, 0, tmp_path)
    partial = tmp_path / "persistent-tiny-seed0.partial"
    assert not (tmp_path / "persistent-tiny-seed0").exists()
    assert len(read_episodes_csv(partial / "episodes.csv")) == 2


def test_rerun_replaces_the_old_folder(tmp_path) -> None:
    settings = FAST
    train_run(TINY, settings, 0, tmp_path)
    stale = tmp_path / "persistent-tiny-seed0" / "stale.txt"
    stale.write_text("from an older run")
    train_run(TINY, settings, 0, tmp_path, overwrite=True)
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["persistent-tiny-seed0"]


def test_bad_runs_are_refused_before_writing(tmp_path) -> None:
    (tmp_path / "persistent-tiny-seed0").mkdir()
    with pytest.raises(QuadnavError, match="not a quadnav run folder"):
        prepare_run(TINY, FAST, 0, tmp_path)
    with pytest.raises(QuadnavError, match="episodes"):
        prepare_run(TINY, LearnerSettings.paper(episodes=0), 0, tmp_path / "x")
    walled = World(bounds=TINY.bounds, blocks=(Block((0.0, 0.3, 0.0, 0.3, 0.0, 0.5)),),
                   start=TINY.start, goal=TINY.goal, name="walled")
    with pytest.raises(InvalidPointError):
        prepare_run(walled, FAST, 0, tmp_path / "y")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_run_name() -> None:
    assert run_name("standard", "paper", 12) == "standard-paper-seed12"
    assert run_name("standard", "../evil/..", 0) == "standard-evil-seed0"
