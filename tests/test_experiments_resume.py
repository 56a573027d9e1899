"""Resume after SIGKILL: a run killed at any moment and continued with ``resume=True``
ends with the same records, losses and weights as an unbroken run."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from quadnav.agents import LearnerSettings
from quadnav.errors import QuadnavError
from quadnav.experiments.runs import STATE_FILE, TrainingDivergedError, train_run
from quadnav.worlds import paper_world

SETTINGS = dict(approach="persistent", episodes=12, max_epochs=60, max_steps=200)
SCRIPT = """
import sys
from quadnav.agents import LearnerSettings
from quadnav.experiments.runs import train_run
from quadnav.worlds import paper_world
settings = LearnerSettings.paper(**{settings!r})
train_run(paper_world(), settings, 3, sys.argv[1], resume=True)
"""


def rows(path: Path, drop: tuple[str, ...] = ("seconds", "fit_seconds")) -> list[dict]:
    with path.open() as handle:
        return [{k: v for k, v in row.items() if k not in drop}
                for row in csv.DictReader(handle)]


def same_run(a: Path, b: Path) -> None:
    assert rows(a / "episodes.csv") == rows(b / "episodes.csv")
    assert rows(a / "epochs.csv") == rows(b / "epochs.csv")
    first = torch.load(a / "checkpoint.pt", weights_only=True)["state_dict"]
    second = torch.load(b / "checkpoint.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(first[k], second[k]) for k in first)


def completed_episodes(folder: Path) -> int:
    episodes = folder / "episodes.csv"
    return len(episodes.read_text().splitlines()) - 1 if episodes.exists() else 0


@pytest.mark.slow
def test_kill_9_at_several_points_then_resume_equals_an_unbroken_run(tmp_path: Path) -> None:
    settings = LearnerSettings.paper(**SETTINGS)
    unbroken = train_run(paper_world(), settings, 3, tmp_path / "unbroken").folder
    out = tmp_path / "killed"
    partial = out / (unbroken.name + ".partial")
    script = SCRIPT.format(settings=SETTINGS)
    for kill_after in (1, 4, 9):  # kill once the run has passed these episodes
        process = subprocess.Popen([sys.executable, "-c", script, str(out)])
        deadline = time.monotonic() + 120
        while completed_episodes(partial) < kill_after and process.poll() is None:
            assert time.monotonic() < deadline
            time.sleep(0.01)
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        assert partial.is_dir() and (partial / STATE_FILE).is_file()
    subprocess.run([sys.executable, "-c", script, str(out)], check=True)
    assert not partial.exists()
    same_run(unbroken, out / unbroken.name)
    assert not list((out / unbroken.name).glob(".*"))  # no temporary file left behind


def test_resume_in_process_after_an_interrupt(tmp_path: Path, monkeypatch) -> None:
    settings = LearnerSettings.paper(**SETTINGS)
    unbroken = train_run(paper_world(), settings, 3, tmp_path / "a").folder
    calls = {"n": 0}

    def interrupt(record) -> None:
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train_run(paper_world(), settings, 3, tmp_path / "b", on_episode=interrupt)
    with pytest.raises(QuadnavError, match="--resume continues"):
        train_run(paper_world(), settings, 3, tmp_path / "b")
    with pytest.raises(QuadnavError, match="other settings"):
        train_run(paper_world(), settings.replace(alpha=0.5), 3, tmp_path / "b", resume=True)
    result = train_run(paper_world(), settings, 3, tmp_path / "b", resume=True)
    same_run(unbroken, result.folder)
    # a complete run: kept with resume (same result), refused without, replaced on request
    again = train_run(paper_world(), settings, 3, tmp_path / "b", resume=True)
    assert [r.reached_goal for r in again.records] == [r.reached_goal for r in result.records]
    with pytest.raises(QuadnavError, match="complete run"):
        train_run(paper_world(), settings, 3, tmp_path / "b")
    train_run(paper_world(), settings, 3, tmp_path / "b", overwrite=True)
    same_run(unbroken, result.folder)


def test_a_diverging_fit_stops_and_publishes_nothing(tmp_path: Path) -> None:
    settings = LearnerSettings.paper(approach="persistent", episodes=3, learning_rate=1e308,
                                     max_epochs=20, max_steps=60)
    with pytest.raises(TrainingDivergedError, match="diverged"):
        train_run(paper_world(), settings, 0, tmp_path)
    assert not any(tmp_path.iterdir())
