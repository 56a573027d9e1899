"""The shipped SB3 baseline settings learn on the paper map, where SB3's defaults do not."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import torch

from quadnav.agents.baselines import (
    BaselineError,
    PPOSettings,
    default_settings,
    greedy_episode,
    train_sb3_baseline,
)

PAPER_MAP = "quadnav/PaperMap-v0"
STEPS = 30_000
"""Seeds 0-2 reach the goal greedily from 20k-25k steps on (benchmarks/bench_sb3_papermap.py);
SB3's defaults (``PPOSettings.sb3_defaults()``) do not with seed 0 at 30k or 40k steps
(``bench_sb3_papermap.py --defaults``), which is what this test tells apart."""


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    torch.set_num_threads(1)


@pytest.mark.slow
def test_shipped_ppo_reaches_the_goal_on_the_paper_map() -> None:
    model = train_sb3_baseline(PAPER_MAP, "ppo", STEPS, seed=0)
    episode = greedy_episode(model, PAPER_MAP, default_settings("ppo"))
    assert episode.reached and episode.collisions == 0
    assert episode.steps < 30  # the A* optimum is 18 moves; 500 would be a hover


def test_one_seed_gives_one_model() -> None:
    settings = PPOSettings(n_steps=32, batch_size=64, n_epochs=1)
    first, second = (train_sb3_baseline(PAPER_MAP, "ppo", 512, seed=3, settings=settings)
                     for _ in range(2))
    for a, b in zip(first.policy.parameters(), second.policy.parameters(), strict=True):
        assert torch.equal(a, b)


def test_unknown_algorithm_and_bad_steps_are_named() -> None:
    with pytest.raises(BaselineError, match="'sac'"):
        train_sb3_baseline(PAPER_MAP, "sac", 100, seed=0)
    with pytest.raises(BaselineError, match="positive integer, got 0"):
        train_sb3_baseline(PAPER_MAP, "ppo", 0, seed=0)


def test_missing_sb3_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    with pytest.raises(BaselineError, match=r"quadnav\[sb3\]"):
        train_sb3_baseline(PAPER_MAP, "ppo", 100, seed=0)


def test_maskable_ppo_trains_on_the_persistent_map_and_acts_on_its_masks() -> None:
    settings = default_settings("maskable-ppo")
    model = train_sb3_baseline("quadnav/PaperMapPersistent-v0", "maskable-ppo", 1_024, seed=0)
    episode = greedy_episode(model, "quadnav/PaperMapPersistent-v0", settings)
    assert 1 <= episode.steps <= 500


def test_the_per_world_sb3_bench_method_trains_on_the_world_and_repeats_with_its_seed():
    from quadnav.bench.methods import make_method
    from quadnav.bench.problem import Problem
    from quadnav.bench.suites import BenchError
    from quadnav.worlds import paper_world

    problem = Problem.from_world(paper_world(), 0.25, 0.2)
    method = make_method("sb3-ppo:2048")
    assert method.name == "sb3-ppo:2048" and method.settings() == "algo=ppo timesteps=2048"
    first, again = method.run(problem, 0), method.run(problem, 0)
    assert first.train_seconds > 0
    assert np.array_equal(first.voxel_path, again.voxel_path)
    assert (first.steps, first.collisions, first.reached_goal) == (
        again.steps, again.collisions, again.reached_goal)
    assert first.voxel_path[0].tolist() == list(problem.start)
    with pytest.raises(BenchError, match="positive integer"):
        make_method("sb3-dqn:many")
