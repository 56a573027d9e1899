"""The generalist: training improves it, same seed ⇒ same weights, resume ⇒ same weights,
episodes on any task, the CLI commands, the shipped agent."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from threadpoolctl import threadpool_limits

from quadnav.agents.generalist import (
    DEFAULT_WEIGHTS,
    GeneralistAgent,
    GeneralistNet,
    GeneralistSettings,
    TrainingError,
    load_generalist,
    train_generalist,
)
from quadnav.agents.generalist.agent import evaluate_policy
from quadnav.agents.generalist.training import build_pool
from quadnav.cli import main
from quadnav.envs.belief import OBS_SIZE
from quadnav.envs.pool import WorldPool, generate_worlds
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen.families import world_suite
from quadnav.worlds import paper_world

TINY = GeneralistSettings(seed=1, pool_size=12, num_envs=16, rollout_steps=8, rounds=6,
                          rounds_per_checkpoint=2, beta_rounds=3, minibatch=64,
                          sizes=("paper",), hidden=32)


class _Task:
    def __init__(self, occupied: np.ndarray, start: tuple[int, int, int],
                 goal: tuple[int, int, int]) -> None:
        self.grid = VoxelGrid(occupied, np.zeros(3), 0.25)
        self.start, self.goal = start, goal


def _weights(path: Path) -> dict[str, torch.Tensor]:
    doc = torch.load(path, weights_only=True)
    return doc["state_dict"]


def _equal(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_resume_gives_the_same_weights_as_an_unbroken_run(tmp_path: Path) -> None:
    pool = build_pool(TINY)
    whole = train_generalist(TINY, tmp_path / "whole", pool=pool)
    broken = tmp_path / "broken"
    first = train_generalist(TINY, broken, pool=pool, stop_after_rounds=2)
    assert not first.exists() and (broken / "checkpoint.pt").exists()
    resumed = train_generalist(TINY, broken, pool=pool)
    assert _equal(_weights(whole), _weights(resumed))
    rows = (broken / "progress.csv").read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows[1:]] == list(range(TINY.rounds))
    other = train_generalist(dataclasses.replace(TINY, seed=2), tmp_path / "other", pool=pool)
    assert not _equal(_weights(whole), _weights(other))


def test_a_run_folder_refuses_other_settings(tmp_path: Path) -> None:
    pool = build_pool(TINY)
    train_generalist(TINY, tmp_path, pool=pool, stop_after_rounds=2)
    with pytest.raises(TrainingError, match="other settings"):
        train_generalist(dataclasses.replace(TINY, learning_rate=0.5), tmp_path, pool=pool)
    with pytest.raises(TrainingError, match="num_envs"):
        GeneralistSettings(num_envs=0)


@pytest.mark.slow
def test_short_training_improves_success_on_a_fixed_suite(tmp_path: Path) -> None:
    suite = WorldPool.from_worlds(generate_worlds(40, seed=777, sizes=("paper",)))
    torch.manual_seed(0)
    # The network's own rule (act: no belief plan, which alone reaches most paper goals).
    untrained = evaluate_policy(GeneralistAgent(GeneralistNet(64)).act, suite, max_steps=200)
    settings = dataclasses.replace(TINY, pool_size=40, num_envs=64, rollout_steps=32,
                                   rounds=24, rounds_per_checkpoint=8, beta_rounds=8,
                                   minibatch=256, hidden=64)
    agent = load_generalist(train_generalist(settings, tmp_path))
    trained = evaluate_policy(agent.act, suite, max_steps=200)
    assert trained.strict_success >= untrained.strict_success + 0.3
    assert trained.strict_success >= 0.6


def test_run_episode_reports_the_path_and_its_counts() -> None:
    occupied = np.zeros((8, 3, 3), dtype=bool)
    torch.manual_seed(0)
    agent = GeneralistAgent(GeneralistNet(16))
    episode = agent.run_episode(_Task(occupied, (0, 1, 1), (7, 1, 1)), max_steps=30)
    path = episode.voxel_path
    assert path.dtype == np.int64 and path.shape == (episode.steps + 1, 3)
    assert path[0].tolist() == [0, 1, 1]
    assert np.abs(np.diff(path, axis=0)).max() <= 1
    assert episode.reached_goal == (path[-1].tolist() == [7, 1, 1])
    assert episode.decision_seconds > 0 and episode.collisions >= 0


def test_an_episode_runs_on_one_thread_and_gives_the_threads_back(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import numba
    from threadpoolctl import threadpool_info

    agent = load_generalist("default")
    seen = []
    decide = agent.decide

    def recording(*args, **kwargs):
        blas = [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]
        seen.append((numba.get_num_threads(), max(blas, default=1)))
        return decide(*args, **kwargs)

    monkeypatch.setattr(agent, "decide", recording)
    before = numba.get_num_threads()
    occupied = np.zeros((8, 3, 3), dtype=bool)
    episode = agent.run_episode(_Task(occupied, (0, 1, 1), (7, 1, 1)), max_steps=30)
    assert episode.steps == len(seen) > 0
    assert set(seen) == {(1, 1)}
    assert numba.get_num_threads() == before


def test_masked_decisions_never_pick_a_known_blocked_move() -> None:
    torch.manual_seed(0)
    agent = GeneralistAgent(GeneralistNet(16))
    obs = np.random.default_rng(0).uniform(-1, 1, (50, OBS_SIZE)).astype(np.float32)
    mask = np.random.default_rng(1).random((50, 26)) < 0.3
    mask[:, 0] = True
    actions = agent.act(obs, mask.astype(np.int8))
    assert mask[np.arange(50), actions].all()
    q = agent.q_values(obs)
    np.testing.assert_allclose(q, agent.net(torch.from_numpy(obs)).detach().numpy(), atol=1e-4)


def test_one_row_s_move_values_equal_numpy_s(monkeypatch: pytest.MonkeyPatch) -> None:
    import quadnav.agents.generalist.agent as agent_module

    agent = load_generalist("default")
    obs = np.random.default_rng(3).uniform(-1, 1, (200, OBS_SIZE)).astype(np.float32)
    obs[::2] = np.round(obs[::2])  # belief-like values too: -1, 0, 1
    obs[1::4] *= np.random.default_rng(5).random((50, OBS_SIZE)) < 0.3  # mostly zero
    compiled = [agent.q_values(row[None]) for row in obs]
    monkeypatch.setattr(agent_module, "_q_row", agent_module._q_rows_sparse)
    for row, values in zip(obs, compiled, strict=True):
        np.testing.assert_array_equal(values, agent.q_values(row[None]))
    # The same values as the batch's dense products, up to their rounding.
    np.testing.assert_allclose(np.vstack(compiled), agent.q_values(obs), rtol=0, atol=1e-4)


def test_a_batch_s_move_values_are_numpy_s_run_by_run_on_any_thread_count() -> None:
    import numba

    import quadnav.agents.generalist.agent as agent_module

    agent = load_generalist("default")
    obs = np.random.default_rng(4).uniform(-1, 1, (300, OBS_SIZE)).astype(np.float32)
    obs[::2] = np.round(obs[::2])
    weights = (agent._w_window, agent._w_goal, agent._w_coarse, agent._bias, agent._w_hidden,
               agent._b_hidden, agent._w_out, agent._b_out, agent._split, agent._fine)
    run = agent_module._RUN
    before = numba.get_num_threads()
    values = {}
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            values[threads] = [agent.q_values(obs[:n]) for n in (2, run, run + 1, 300)]
    finally:
        numba.set_num_threads(before)
    first, *others = values.values()
    for other in others:  # a fixed cut: the thread count changes nothing
        for a, b in zip(first, other, strict=True):
            np.testing.assert_array_equal(a, b)
    # Each run is one product of its rows, on one BLAS thread, as numpy's would be.
    with threadpool_limits(limits=1, user_api="blas"):
        for q, n in zip(first, (2, run, run + 1, 300), strict=True):
            for start in range(0, n, run):
                rows = obs[start:min(start + run, n)]
                np.testing.assert_array_equal(q[start:start + len(rows)],
                                              agent_module._q_rows(rows, *weights))
    np.testing.assert_allclose(first[-1], agent.net(torch.from_numpy(obs)).detach().numpy(),
                               atol=1e-4)


def test_move_values_refuse_observations_of_another_shape() -> None:
    from quadnav.envs.tables import EnvArgumentError

    agent = load_generalist("default")
    for shape in ((1, 900), (4, 900), (4, OBS_SIZE + 1), (OBS_SIZE,)):
        with pytest.raises(EnvArgumentError, match=rf"shape \(n, {OBS_SIZE}\), got"):
            agent.q_values(np.zeros(shape, np.float32))
    assert agent.q_values(np.zeros((0, OBS_SIZE), np.float32)).shape == (0, 26)


def test_cli_train_then_navigate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    code = main(["generalist", "train", "--output-dir", str(run), "--pool-size", "6",
                 "--num-envs", "8", "--rollout-steps", "4", "--rounds", "2",
                 "--rounds-per-checkpoint", "1", "--hidden", "16", "--sizes", "paper",
                 "--no-progress"])
    assert code == 0 and (run / "generalist.pt").exists() and any((run / "tb").iterdir())
    out = tmp_path / "nav.json"
    code = main(["navigate", "fixed", "--agent", str(run), "-o", str(out), "--no-png",
                 "--max-steps", "20"])
    printed = capsys.readouterr().out
    assert code in (0, 1) and out.exists() and "cost ÷ A* optimal" in printed
    assert main(["navigate", "fixed", "--agent", str(tmp_path / "none")]) == 2
    assert main(["navigate", "fixed", "--start", "9", "9", "9", "--agent", str(run),
                 "-o", str(out)]) == 2


@pytest.mark.slow
def test_kill_9_then_rerun_continues_to_the_same_weights(tmp_path: Path) -> None:
    args = ["--pool-size", "12", "--num-envs", "16", "--rollout-steps", "8", "--rounds",
            "40", "--rounds-per-checkpoint", "2", "--hidden", "32", "--sizes", "paper",
            "--seed", "3", "--no-progress"]
    command = [sys.executable, "-m", "quadnav.cli", "generalist", "train"]
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert main(["generalist", "train", "--output-dir", str(whole), *args]) == 0
    proc = subprocess.Popen([*command, "--output-dir", str(killed), *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "PYTHONPATH": str(Path("src").resolve())})
    deadline = time.time() + 120
    while not (killed / "checkpoint.pt").exists() and time.time() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "generalist.pt").exists()
    assert main(["generalist", "train", "--output-dir", str(killed), *args]) == 0
    assert _equal(_weights(whole / "generalist.pt"), _weights(killed / "generalist.pt"))


@pytest.mark.skipif(not DEFAULT_WEIGHTS.exists(), reason="the shipped weights are not built")
def test_the_shipped_agent_loads_and_navigates_the_paper_map() -> None:
    assert DEFAULT_WEIGHTS.stat().st_size < 5 * 2**20
    agent = load_generalist("default")
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    episode = agent.run_episode(_Task(grid.occupied, start, goal), max_steps=500)
    assert episode.reached_goal and episode.collisions == 0
    assert episode.cost <= 1.5 * astar(grid, start, goal).cost


def _boxed_in_goal() -> tuple[np.ndarray, tuple[int, int, int], tuple[int, int, int]]:
    # A 6 × 4 × 2 m world whose goal corner is walled off by two full-height walls.
    from quadnav.worlds import World

    world = World.from_dict({"bounds": {"extents": [0, 6, 0, 4, 0, 2]}, "blocks": [
        {"extents": [4, 6, 2, 2.2, 0, 2]}, {"extents": [4, 4.2, 2, 4, 0, 2]}]})
    grid = VoxelGrid.from_world(world)
    return (grid.occupied, grid.check_free_point((0.5, 0.5, 1.0), "start"),
            grid.check_free_point((5.2, 3.2, 1.0), "goal"))


def test_the_generalist_stops_once_its_belief_proves_the_goal_unreachable() -> None:
    occupied, start, goal = _boxed_in_goal()
    agent = load_generalist("default")
    episode = agent.run_episode(_Task(occupied, start, goal), max_steps=500)
    assert not episode.reached_goal and episode.proved_unreachable
    assert episode.failure == "no path" and 0 < episode.steps < 500
    assert episode.collisions == 0
    # The batched evaluation stops the robot there too (its steps are the same).
    pool = WorldPool.from_grids([occupied], [start], [goal])
    result = agent.evaluate(pool, max_steps=500)
    assert not result.reached[0] and result.steps[0] == episode.steps
    # Without the plan nothing proves it: the reactive rule walks until the budget.
    agent.settings.update(plan_weight=0.0)
    blind = agent.run_episode(_Task(occupied, start, goal), max_steps=60)
    assert blind.steps == 60 and blind.failure == "budget"


def test_navigate_flies_a_walled_off_goal_and_reports_it_unreachable(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    world = tmp_path / "boxed.json"
    world.write_text(json.dumps({"bounds": {"extents": [0, 6, 0, 4, 0, 2]}, "blocks": [
        {"extents": [4, 6, 2, 2.2, 0, 2]}, {"extents": [4, 4.2, 2, 4, 0, 2]}],
        "start": [0.5, 0.5, 1.0], "goal": [5.2, 3.2, 1.0]}))
    out = tmp_path / "boxed_generalist.json"
    assert main(["navigate", str(world), "-o", str(out)]) == 1  # failed, not bad input
    printed = capsys.readouterr().out
    assert "proved the goal unreachable" in printed and "A* finds no path either" in printed
    document = json.loads(out.read_text())
    assert document["failure"] == "no path" and document["reached_goal"] is False
    assert document["optimal_cost_voxels"] is None and document["cost_ratio"] is None
    assert out.with_suffix(".png").stat().st_size > 0


def test_a_robot_that_starts_on_its_goal_makes_no_move() -> None:
    agent = load_generalist("default")
    occupied = np.zeros((8, 8, 4), dtype=bool)
    episode = agent.run_episode(_Task(occupied, (1, 1, 1), (1, 1, 1)), max_steps=50)
    assert episode.reached_goal and episode.steps == 0 and episode.cost == 0.0
    pool = WorldPool.from_grids([occupied, occupied], [(1, 1, 1), (1, 1, 1)],
                                [(1, 1, 1), (6, 6, 2)])
    result = agent.evaluate(pool, max_steps=50)
    assert result.reached.all() and result.steps[0] == 0 and result.cost[0] == 0.0
    assert result.steps[1] > 0  # the other robot of the batch flies as before


def test_a_reachable_goal_is_never_called_unreachable() -> None:
    agent = load_generalist("default")
    worlds = [w for family in ("maze", "floors", "traps")
              for w in world_suite(4, family=family, size="paper", seed=99)]
    for world in worlds:
        grid = VoxelGrid.from_world(world)
        task = _Task(grid.occupied, grid.check_free_point(world.start, "start"),
                     grid.check_free_point(world.goal, "goal"))
        assert not agent.run_episode(task, max_steps=40).proved_unreachable


@pytest.mark.slow
def test_ray_engine_gives_the_same_weights_as_the_process(tmp_path: Path) -> None:
    args = ["--pool-size", "6", "--num-envs", "8", "--rollout-steps", "4", "--rounds", "2",
            "--rounds-per-checkpoint", "1", "--hidden", "16", "--sizes", "paper", "--no-progress"]
    for engine in ("process", "ray"):
        assert main(["generalist", "train", "--output-dir", str(tmp_path / engine),
                     "--engine", engine, *args]) == 0
    assert _equal(_weights(tmp_path / "process" / "generalist.pt"),
                  _weights(tmp_path / "ray" / "generalist.pt"))
