"""`quadnav bench`: rows on tiny hand-made worlds, a walled-off goal, resume, engines, errors."""

from __future__ import annotations

import csv
import importlib.util
import math
from dataclasses import dataclass

import numpy as np
import pytest

from quadnav.bench import (
    BenchError,
    BenchWorld,
    Problem,
    make_method,
    parse_worlds,
    read_rows,
    run_bench,
    write_report,
)
from quadnav.bench.agents import AgentMethod
from quadnav.bench.methods import PaperLearnerMethod, greedy_rollout
from quadnav.bench.runner import TIMING_COLUMNS
from quadnav.cli import main
from quadnav.errors import QuadnavWarning
from quadnav.grid import VoxelGrid
from quadnav.worlds import Block, World

PLANNERS = ("astar", "dijkstra", "dstar-lite", "dstar-lite-sphere")
TINY_LEARNER = (("episodes", 4), ("max_epochs", 20), ("max_steps", 60))


def corridor(name: str = "corridor", gap: bool = True) -> World:
    """A 3 x 1 x 1 m box with a wall across it at x = 1.5; ``gap`` leaves a 0.75 m
    opening at the top, else the wall seals the goal off."""
    top = 0.25 if gap else 1.0
    return World(bounds=(0.0, 3.0, 0.0, 1.0, 0.0, 1.0),
                 blocks=(Block((1.4, 1.6, 0.0, 1.0, 0.0, top)),),
                 start=(0.375, 0.375, 0.375), goal=(2.625, 0.625, 0.375), name=name)


def pillars(name: str = "pillars") -> World:
    return World(bounds=(0.0, 2.0, 0.0, 2.0, 0.0, 1.0),
                 blocks=(Block((0.75, 1.25, 0.75, 1.25, 0.0, 1.0)),),
                 start=(0.125, 0.125, 0.375), goal=(1.875, 1.875, 0.625), name=name)


def tiny_learner(approach: str) -> PaperLearnerMethod:
    return PaperLearnerMethod(f"paper-{approach}", approach, "paper", TINY_LEARNER)


@dataclass(frozen=True)
class _FakeEpisode:
    voxel_path: np.ndarray
    steps: int
    collisions: int
    reached_goal: bool
    decision_seconds: float


class StraightAgent:
    """A stand-in for the generalist: walks one straight line towards the goal, blind."""

    def run_episode(self, task, max_steps):
        here = np.array(task.start)
        goal = np.array(task.goal)
        path, collisions, steps = [here.copy()], 0, 0
        while steps < max_steps and not np.array_equal(here, goal):
            steps += 1
            target = here + np.sign(goal - here)
            if not task.grid.is_free(target):
                collisions += 1
                continue
            here = target
            path.append(here.copy())
        return _FakeEpisode(np.array(path), steps, collisions,
                            bool(np.array_equal(here, goal)), 0.0)


def bench_worlds(*worlds: World) -> list[BenchWorld]:
    return [BenchWorld(w.name, w.name, w) for w in worlds]


# ------------------------------------------------------------------------- rows
def test_full_map_planners_have_cost_ratio_one(tmp_path):
    worlds = bench_worlds(corridor(), pillars())
    result = run_bench(worlds, [make_method(m) for m in ("astar", "dijkstra")], tmp_path)
    assert len(result.rows) == 4
    for row in result.rows:
        assert (row.success, row.success_strict, row.collisions) == (1, 1, 0)
        assert row.cost_ratio == 1.0 and row.cost == row.optimal_cost
        assert row.steps == row.optimal_steps and row.max_steps == 500
        assert row.failure == ""
    # The corridor: up and over the wall, the optimum on this grid.
    by_world = {r.world: r for r in result.rows if r.method == "astar"}
    assert by_world["corridor"].optimal_steps == 9


def test_walled_off_goal_fails_every_method_without_a_crash(tmp_path):
    methods = [*(make_method(m) for m in PLANNERS), tiny_learner("standard"),
               tiny_learner("persistent"), AgentMethod("straight", StraightAgent()),
               make_method("generalist")]
    result = run_bench(bench_worlds(corridor("sealed", gap=False)), methods, tmp_path,
                       max_steps=80)
    assert [r.method for r in result.rows] == [m.name for m in methods]
    for row in result.rows:
        assert (row.success, row.success_strict) == (0, 0), row.method
        assert math.isinf(row.optimal_cost) and row.optimal_steps == -1
        assert math.isnan(row.cost_ratio) and row.failure, row.method
        assert row.steps <= 80
    failures = {r.method: r.failure for r in result.rows}
    assert failures["astar"] == failures["dstar-lite"] == "no path"
    assert failures["straight"] == "budget"
    # The generalist stops once its belief plan proves the wall closed.
    assert failures["generalist"] == "no path"
    assert 0 < next(r.steps for r in result.rows if r.method == "generalist") < 80
    written = {(r["method"], r["success"], r["cost_ratio"])
               for r in csv.DictReader((tmp_path / "results.csv").open())}
    assert written == {(m.name, "0", "") for m in methods}
    files = write_report(tmp_path, result.rows)  # figures of an all-failed benchmark
    assert all(f.stat().st_size > 0 for f in files)
    assert "| sealed | astar | full map | 1 | 1 | 0 % | 0 % | — |" in (
        tmp_path / "summary.md").read_text()


def test_dstar_lite_collides_and_counts_steps(tmp_path):
    row = run_bench(bench_worlds(corridor()), [make_method("dstar-lite")], tmp_path).rows[0]
    assert row.success == 1 and row.cost_ratio >= 1.0
    assert row.steps >= row.optimal_steps and row.collisions >= 0
    assert row.success_strict == int(row.collisions == 0)


def test_step_budget_stops_a_method(tmp_path):
    row = run_bench(bench_worlds(pillars()), [make_method("astar")], tmp_path,
                    max_steps=3).rows[0]
    assert (row.success, row.steps, row.max_steps, row.failure) == (0, 3, 3, "budget")


def test_greedy_rollout_follows_the_learners_greedy_path():
    from quadnav.agents import LearnerSettings, QLearner

    for approach in ("standard", "persistent"):
        settings = LearnerSettings.paper(approach=approach, **dict(TINY_LEARNER))
        learner = QLearner(settings.make_task(pillars()), settings, seed=1)
        learner.train()
        episode = greedy_rollout(learner, 40)
        np.testing.assert_array_equal(episode.voxel_path, learner.greedy_path(40))
        assert episode.reached_goal == (tuple(episode.voxel_path[-1]) == learner.task.goal)
        assert episode.steps == min(len(episode.voxel_path) - 1 + episode.collisions, 40)
        if approach == "standard":  # its greedy rollout ends at the first collision
            assert episode.collisions <= 1
            assert (episode.failure == "collision") == (episode.collisions == 1)


def test_same_seed_same_rows(tmp_path):
    methods = [tiny_learner("persistent"), make_method("dstar-lite")]
    worlds = bench_worlds(pillars())
    first = run_bench(worlds, methods, tmp_path / "a", seeds=2).rows
    second = run_bench(worlds, methods, tmp_path / "b", seeds=2).rows
    assert [r.outcome() for r in first] == [r.outcome() for r in second]
    assert [r.seed for r in first] == [0, 1, 0, 1]
    assert first[0].train_s > 0 and "episodes=4" in first[0].settings


# ------------------------------------------------------------------------- resume
class CountingMethod:
    def __init__(self, inner):
        self.inner, self.calls = inner, []

    @property
    def name(self):
        return self.inner.name

    def settings(self):
        return self.inner.settings()

    def run(self, problem, seed):
        self.calls.append((problem.world.name, seed))
        return self.inner.run(problem, seed)


def test_resume_keeps_finished_rows(tmp_path):
    worlds = bench_worlds(corridor(), pillars())
    astar = CountingMethod(make_method("astar"))
    first = run_bench(worlds, [astar], tmp_path)
    assert (first.computed, first.kept, len(astar.calls)) == (2, 0, 2)
    again = CountingMethod(make_method("astar"))
    dstar = CountingMethod(make_method("dstar-lite"))
    second = run_bench(worlds, [again, dstar], tmp_path)
    assert (second.computed, second.kept) == (2, 2)
    assert again.calls == [] and len(dstar.calls) == 2
    # Finished rows come back as written, wall-clock columns included.
    assert [r for r in second.rows if r.method == "astar"] == list(first.rows)
    assert [r.method for r in read_rows(tmp_path / "results.csv")] == [
        "astar", "dstar-lite", "astar", "dstar-lite"]
    # Other settings in the same folder would mix rows that do not compare.
    with pytest.raises(BenchError, match="other settings"):
        run_bench(worlds, [make_method("astar")], tmp_path, max_steps=50)


@pytest.mark.slow
def test_process_pool_and_ray_agree(tmp_path):
    pytest.importorskip("ray")
    worlds = parse_worlds("random:paper:2")
    methods = [make_method("astar"), make_method("dstar-lite"), tiny_learner("persistent")]
    pool = run_bench(worlds, methods, tmp_path / "pool", jobs=2)
    ray = run_bench(worlds, methods, tmp_path / "ray", jobs=2, engine="ray")
    serial = run_bench(worlds, methods, tmp_path / "serial")
    assert [r.outcome() for r in pool.rows] == [r.outcome() for r in ray.rows]
    assert [r.outcome() for r in pool.rows] == [r.outcome() for r in serial.rows]
    assert len(pool.rows) == 6
    assert all(r.success for r in pool.rows if r.method != "paper-persistent")
    assert set(TIMING_COLUMNS) <= set(pool.rows[0].__dataclass_fields__)


# ------------------------------------------------------------------------- worlds
def test_worlds_rotorpy_generates_run_as_they_are(tmp_path):
    # RotorPy's own generators, written by its World.to_file: grid_forest's bounds
    # (8.4 x 6.8 m here) are not a multiple of the voxel, and the drawn endpoints
    # once fell in the last layer's overhang, outside the world (an error for the run).
    from rotorpy.world import World as RotorPyWorld

    folder = tmp_path / "rp"
    folder.mkdir()
    RotorPyWorld.grid_forest(n_rows=5, n_cols=6, width=0.4, height=4,
                             spacing=1.6).to_file(str(folder / "gridforest.json"))
    # random_forest draws from numpy's legacy global generator: seeded here, restored after.
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(5)  # noqa: NPY002
    try:
        RotorPyWorld.random_forest(world_dims=(6, 5, 3), tree_width=0.3, tree_height=3,
                                   num_trees=8).to_file(str(folder / "forest.json"))
    finally:
        np.random.set_state(state)  # noqa: NPY002
    out = tmp_path / "out"
    assert main(["bench", "--worlds", str(folder), "--methods", "astar,dstar-lite",
                 "--output-dir", str(out), "--no-progress", "-q"]) == 0
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and all(r["success"] == "1" for r in rows)
    for world in parse_worlds(str(folder)):
        assert (np.array(world.world.start) <= world.world.upper).all()
        assert (np.array(world.world.goal) <= world.world.upper).all()


def test_a_pool_of_world_files_without_endpoints_has_the_benchs(tmp_path):
    import json

    from quadnav.envs.multiworld import MultiWorldEnv
    from quadnav.envs.pool import WorldPool

    folder = tmp_path / "worlds"
    folder.mkdir()
    document = pillars().to_dict()
    del document["start"], document["goal"]
    (folder / "pillars_a.json").write_text(json.dumps(document))
    (folder / "pillars_b.json").write_text(json.dumps(document))  # another name, other ends
    benched = parse_worlds(str(folder))
    pool = WorldPool.from_worlds([World.from_file(folder / f"{w.name}.json") for w in benched])
    for k, bench_world in enumerate(benched):
        grid, world = VoxelGrid.from_world(bench_world.world), bench_world.world
        assert pool.arrays.start[k].tolist() == grid.point_to_index(world.start).tolist()
        assert pool.arrays.goal[k].tolist() == grid.point_to_index(world.goal).tolist()
    assert pool.arrays.start[0].tolist() != pool.arrays.start[1].tolist()
    env = MultiWorldEnv(pool)  # and the env runs on it
    env.reset(seed=0, options={"world": 1})
    env.step(int(np.flatnonzero(env.action_masks())[0]))


def test_directory_worlds_family_and_drawn_endpoints(tmp_path):
    folder = tmp_path / "worlds"
    folder.mkdir()
    corridor().to_file(folder / "corridor_01.json")
    corridor().to_file(folder / "corridor-2.json")
    corridor().to_file(folder / "corridor-2b.json")  # not a trailing number: its own family
    document = pillars().to_dict()
    del document["start"], document["goal"]
    document["family"] = "columns"
    import json

    (folder / "rotorpy_style.json").write_text(json.dumps(document))
    worlds = parse_worlds(str(folder))
    assert [(w.name, w.family) for w in worlds] == [
        ("corridor-2", "corridor"), ("corridor-2b", "corridor-2b"),
        ("corridor_01", "corridor"), ("rotorpy_style", "columns")]
    drawn = worlds[3].world
    assert drawn.start != drawn.goal
    problem = Problem.from_world(drawn, 0.25, 0.2)  # free, connected voxels
    assert problem.optimal is not None and problem.optimal.num_steps >= 4
    assert parse_worlds(str(folder))[3].world == drawn  # seeded by the file name
    given = parse_worlds(str(folder), start=(0.125, 0.125, 0.125), goal=(1.875, 0.875, 0.875))
    assert given[1].world.start == (0.125, 0.125, 0.125)
    assert given[0].world.goal == (1.875, 0.875, 0.875)


def test_worlds_in_subfolders_are_named_by_their_path_and_of_their_folder_s_family(tmp_path):
    import json

    folder = tmp_path / "hidden"
    for family in ("city", "forest"):
        (folder / family).mkdir(parents=True)
        for i in range(2):
            corridor().to_file(folder / family / f"{i:02d}.json")
    document = pillars().to_dict()
    del document["start"], document["goal"]
    document["family"] = "columns"
    (folder / "forest" / "tagged.json").write_text(json.dumps(document))
    corridor().to_file(folder / "maze-3.json")
    pillars().to_file(folder / "city-00.json")  # beside city/00: its own files in a run
    (folder / ".cache").mkdir()
    corridor().to_file(folder / ".cache" / "old.json")
    # A bench's output folder inside: its path documents are not worlds to run.
    out = tmp_path / "hidden" / "runs" / "b"
    assert main(["bench", "--worlds", str(folder / "city"), "--output-dir", str(out)]) == 0
    assert list(out.glob("paths/*/*.json"))
    worlds = parse_worlds(str(folder))
    assert [(w.name, w.family) for w in worlds] == [
        ("city/00", "city"), ("city/01", "city"), ("city-00", "city"),
        ("forest/00", "forest"), ("forest/01", "forest"), ("forest/tagged", "columns"),
        ("maze-3", "maze")]
    # The drawn endpoints are seeded by the name, the same on every run.
    assert parse_worlds(str(folder))[5].world == worlds[5].world
    all_out = tmp_path / "all"
    assert main(["bench", "--worlds", str(folder), "--methods", "astar",
                 "--output-dir", str(all_out)]) == 0
    rows = list(csv.DictReader((all_out / "results.csv").open()))
    assert sorted({r["family"] for r in rows}) == ["city", "columns", "forest", "maze"]
    assert World.from_file(all_out / "worlds" / "city" / "00.json").blocks == corridor().blocks
    assert World.from_file(all_out / "worlds" / "city-00.json").blocks == pillars().blocks
    first = json.loads((all_out / "paths" / "city" / "00" / "astar_s0.json").read_text())
    other = json.loads((all_out / "paths" / "city-00" / "astar_s0.json").read_text())
    assert first["path"] != other["path"]


def test_world_files_directories_and_suites_mix_in_one_list(tmp_path):
    folder = tmp_path / "worlds"
    folder.mkdir()
    corridor().to_file(folder / "corridor_01.json")
    pillars().to_file(tmp_path / "one.json")
    worlds = parse_worlds(f"{tmp_path / 'one.json'},random:paper:1,{folder}")
    assert [(w.name, w.family) for w in worlds] == [
        ("one", "one"), ("random-paper-0-0", "random"), ("corridor_01", "corridor")]
    assert worlds[0].world == pillars("one")
    assert [w.name for w in parse_worlds(str(tmp_path / "one.json"))] == ["one"]
    with pytest.raises(BenchError, match="more than once"):
        parse_worlds(f"{folder},{folder / 'corridor_01.json'}")


def test_quadnav_s_own_outputs_beside_the_worlds_are_skipped_with_a_warning(tmp_path):
    # quadnav plan and navigate write their path documents beside the world file.
    from quadnav.errors import QuadnavWarning
    from quadnav.planners import astar
    from quadnav.planners.documents import write_path_document

    world = corridor()
    world.to_file(tmp_path / "corridor.json")
    grid = VoxelGrid.from_world(world)
    result = astar(grid, grid.check_free_point(world.start, "start"),
                   grid.check_free_point(world.goal, "goal"))
    write_path_document(tmp_path / "corridor_astar.json", world, grid, result)
    with pytest.warns(QuadnavWarning, match="corridor_astar.json.*not a world"):
        worlds = parse_worlds(str(tmp_path))
    assert [w.name for w in worlds] == ["corridor"]
    (tmp_path / "corridor.json").unlink()
    with pytest.warns(QuadnavWarning), pytest.raises(BenchError,
                                                     match="only quadnav's own outputs: 1"):
        parse_worlds(str(tmp_path))


def test_suites_are_deterministic_and_named():
    a = parse_worlds("random:paper:2,random:medium:1:4")
    b = parse_worlds("random:paper:2,random:medium:1:4")
    assert [w.name for w in a] == ["random-paper-0-0", "random-paper-0-1", "random-medium-4-0"]
    assert [w.world for w in a] == [w.world for w in b]
    assert {w.family for w in a} == {"random"}
    assert [w.name for w in parse_worlds("random:paper:1,")] == ["random-paper-0-0"]


@pytest.mark.parametrize(("spec", "message"), [
    ("nope:paper:3", "unknown family 'nope'"),
    ("random:huge:3", "huge"),
    ("random:paper:0", "N must be an integer >= 1, got 0"),
    ("random:paper:two", "N must be an integer >= 1, got 'two'"),
    ("random:paper", "expected FAMILY:SIZE:N"),
    ("random:paper:2:-3", "SEED must be an integer >= 0"),
    ("no/such/dir", "neither a directory, a world file nor a suite"),
    ("no/such/world.json", "'no/such/world.json': no such world file"),
    ("random:paper:1,random:paper:1", "more than once"),
])
def test_bad_suites_are_one_line_exit_2(tmp_path, capsys, spec, message):
    code = main(["bench", "--worlds", spec, "--output-dir", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("quadnav bench: error: ") and message in err
    assert not (tmp_path / "out").exists()


def test_empty_directory_and_bad_methods_are_errors(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    out = str(tmp_path / "out")
    for argv, message in [
        (["--worlds", str(tmp_path / "empty")], "holds no *.json"),
        (["--worlds", "random:paper:1", "--methods", "astar,teleport"], "unknown method"),
        (["--worlds", "random:paper:1", "--methods", "astar,astar"], "distinct"),
        (["--worlds", "random:paper:1", "--methods", "sb3"], "needs a model zip"),
        (["--worlds", "random:paper:1", "--methods", "sb3:missing.zip"], "not found"),
        (["--worlds", "random:paper:1", "--methods", "paper-standard:fancy"], "preset"),
        (["--worlds", "random:paper:1", "--methods", "dstar-lite:0"], "sensor range"),
    ]:
        assert main(["bench", *argv, "--output-dir", out]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err


def test_generalist_unavailable_is_one_line(tmp_path, capsys):
    missing = importlib.util.find_spec("quadnav.agents.generalist") is None
    assert main(["bench", "--worlds", "random:paper:1", "--methods", "generalist",
                 "--agent", str(tmp_path / "nothing.pt"), "--output-dir",
                 str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert ("quadnav.agents.generalist" if missing else "not found") in err
    assert not (tmp_path / "out").exists()  # refused before any row


def test_plugged_agent_through_the_adapter(tmp_path):
    from quadnav.bench import register_method
    from quadnav.bench.methods import METHODS

    register_method("straight", lambda option, agent: AgentMethod("straight", StraightAgent(),
                                                                   description="test"))
    try:
        rows = run_bench(bench_worlds(pillars()), [make_method("straight")], tmp_path).rows
    finally:
        del METHODS["straight"]
    # The straight diagonal runs into the central pillar and stays there until the budget.
    assert rows[0].success == 0 and rows[0].collisions == rows[0].steps - 1  # one move
    assert rows[0].settings == "test" and rows[0].steps == 500


# ------------------------------------------------------------------------- CLI and agents
def test_cli_writes_results_summary_and_figures(tmp_path, capsys):
    folder = tmp_path / "worlds"
    folder.mkdir()
    corridor().to_file(folder / "corridor.json")
    pillars().to_file(folder / "pillars.json")
    out = tmp_path / "out"
    argv = ["bench", "--worlds", str(folder), "--methods", "astar,dstar-lite",
            "--output-dir", str(out), "--no-progress"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert ("| corridor | astar | full map | 1 | 1 | 100 % | 100 % | 1.000 | 1.000 | 1.000 "
            in printed)
    assert "4 rows computed, 0 kept" in printed
    summary = (out / "summary.md").read_text()
    assert "| method | corridor | pillars |" in summary
    assert "| astar | 100 % (100 %) · 1.00 | 100 % (100 %) · 1.00 |" in summary
    for name in ("results.csv", "summary.md", "summary.csv", "cost_ratio.png", "success.png",
                 "gallery.png", "bench.json", "worlds/corridor.json",
                 "paths/pillars/dstar-lite_s0.json"):
        assert (out / name).is_file(), name
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    for column in ("world", "family", "method", "seed", "success", "success_strict",
                   "collisions", "steps", "cost", "optimal_cost", "cost_ratio", "decision_ms",
                   "wall_s"):
        assert column in header
    assert main(argv) == 0
    assert "0 rows computed, 4 kept" in capsys.readouterr().out


def test_sb3_policy_rolls_out_in_the_env(tmp_path):
    stable_baselines3 = pytest.importorskip("stable_baselines3")
    from quadnav.envs import QuadnavEnv

    env = QuadnavEnv(pillars(), observation="egocentric", collision="stay")
    model = stable_baselines3.DQN("MlpPolicy", env, seed=0, learning_starts=0, device="cpu")
    model.save(tmp_path / "dqn.zip")
    method = make_method("sb3", agent=str(tmp_path / "dqn.zip"))
    rows = run_bench(bench_worlds(pillars(), corridor("sealed", gap=False)), [method],
                     tmp_path / "out", max_steps=50).rows
    assert [r.method for r in rows] == ["sb3", "sb3"]
    assert rows[1].success == 0 and rows[0].steps <= 50
    assert rows[0].settings == "agent=dqn.zip"
    named = make_method(f"sb3:{tmp_path / 'dqn.zip'}")
    assert named.name == f"sb3:{tmp_path / 'dqn.zip'}" and named.settings() == "agent=dqn.zip"
    again = run_bench(bench_worlds(pillars()), [method], tmp_path / "again", max_steps=50).rows
    assert again[0].outcome() == rows[0].outcome()
    with pytest.raises(BenchError, match="not a Stable-Baselines3 model"):
        (tmp_path / "junk.zip").write_bytes(b"not a zip")
        make_method("sb3", agent=str(tmp_path / "junk.zip"))


@pytest.mark.parametrize("algorithm", ["dqn", "maskable-ppo"])
def test_sb3_policy_of_the_belief_env_rolls_out_in_it(tmp_path, monkeypatch, algorithm):
    # A policy trained on quadnav/MultiWorld-v0 (benchmarks/bench_baselines.py) sees the
    # belief observation in the bench too: its row is the greedy episode flown by hand.
    from quadnav.envs.multiworld import MultiWorldEnv
    from quadnav.envs.pool import WorldPool

    if algorithm == "dqn":
        cls = pytest.importorskip("stable_baselines3").DQN
    else:
        cls = pytest.importorskip("sb3_contrib").MaskablePPO
    train_env = MultiWorldEnv(WorldPool.from_worlds([pillars()]))
    model = cls("MlpPolicy", train_env, seed=0, device="cpu")
    model.save(tmp_path / "belief.zip")
    import torch

    from quadnav.bench import agents

    threads, seen = torch.get_num_threads(), []
    rollout = agents.greedy_sb3_belief_episode

    def counted(*args):
        seen.append(torch.get_num_threads())
        return rollout(*args)

    monkeypatch.setattr(agents, "greedy_sb3_belief_episode", counted)
    rows = run_bench(bench_worlds(pillars(), corridor("sealed", gap=False)),
                     [make_method("sb3", agent=str(tmp_path / "belief.zip"))], tmp_path / "out",
                     max_steps=40).rows
    assert seen == [1, 1] and torch.get_num_threads() == threads  # one row, one thread
    assert rows[1].success == 0 and rows[1].steps == 40  # the sealed goal: the whole budget
    problem = Problem.from_world(pillars(), 0.25, 0.2, max_steps=40)
    env = MultiWorldEnv(WorldPool.from_grids([problem.grid.occupied], [problem.start],
                                             [problem.goal]), collision="stay", max_steps=40)
    obs, _ = env.reset(seed=0, options={"world": 0})
    steps = collisions = 0
    while True:
        masks = {"action_masks": env.action_masks()} if algorithm != "dqn" else {}
        action, _ = model.predict(obs, deterministic=True, **masks)
        obs, _, terminated, truncated, info = env.step(int(action))
        steps, collisions = steps + 1, collisions + int(info["collided"])
        if terminated or truncated:
            break
    assert (rows[0].steps, rows[0].collisions, rows[0].success) == (
        steps, collisions, int(info["is_success"]))


def test_fly_adds_flight_verdicts(tmp_path):
    rows = run_bench(bench_worlds(pillars(), corridor("sealed", gap=False)),
                     [make_method("astar")], tmp_path, fly=True).rows
    flown, sealed = rows
    assert flown.flight_success in (0, 1) and flown.flight_time_s > 0
    assert flown.flight_collided == 0 and flown.flight_min_clearance_m > 0
    assert sealed.flight_success is None
    header = (tmp_path / "results.csv").read_text().splitlines()[0]
    assert "flight_success" in header and "flight_min_clearance_m" in header
    assert read_rows(tmp_path / "results.csv") == list(rows)


def test_a_flight_without_a_trajectory_is_not_clean_and_the_bench_goes_on(tmp_path,
                                                                            monkeypatch):
    import quadnav.flight

    def no_trajectory(*args, **kwargs):
        raise quadnav.flight.TrajectoryError("RotorPy's min-snap problem has no solution")

    monkeypatch.setattr(quadnav.flight, "fly_path", no_trajectory)
    rows = run_bench(bench_worlds(pillars(), corridor("sealed", gap=False)),
                     [make_method("astar")], tmp_path, fly=True).rows
    flown, sealed = rows
    assert flown.success == 1 and flown.flight_success == 0
    assert flown.flight_collided is None and sealed.flight_success is None


@pytest.mark.parametrize("algorithm", ["PPO", "MaskablePPO"])
def test_sb3_ppo_and_maskable_ppo_load(tmp_path, algorithm):
    pytest.importorskip("stable_baselines3")
    if algorithm == "MaskablePPO":
        module = pytest.importorskip("sb3_contrib")
    else:
        import stable_baselines3 as module
    from quadnav.envs import QuadnavEnv

    env = QuadnavEnv(pillars())  # the paper observation
    model = getattr(module, algorithm)("MlpPolicy", env, n_steps=16, batch_size=16, seed=0,
                                       device="cpu")
    model.save(tmp_path / "policy.zip")
    method = make_method("sb3", agent=str(tmp_path / "policy.zip"))
    first = run_bench(bench_worlds(pillars()), [method], tmp_path / "a", max_steps=40).rows[0]
    again = run_bench(bench_worlds(pillars()), [method], tmp_path / "b", max_steps=40).rows[0]
    assert first.outcome() == again.outcome() and 1 <= first.steps <= 40
    assert type(method._load()).__name__ == algorithm  # told apart by the policy class


def test_generalist_adapter_against_its_contract(tmp_path, monkeypatch):
    import sys
    import types

    loaded = []
    fake = types.ModuleType("quadnav.agents.generalist")

    def load_generalist(path="default"):
        loaded.append(path)
        return StraightAgent()

    fake.load_generalist = load_generalist
    monkeypatch.setitem(sys.modules, "quadnav.agents.generalist", fake)
    method = make_method("generalist")
    assert method.settings() == "agent=default" and loaded == ["default"]
    rows = run_bench(bench_worlds(corridor(), corridor("sealed", gap=False)), [method],
                     tmp_path, max_steps=30).rows
    assert [(r.method, r.success, r.failure) for r in rows] == [
        ("generalist", 0, "budget"), ("generalist", 0, "budget")]
    # Two moves, (1, 1, 1) -> (3, 2, 1), then the wall (voxels x = 4..7) for the other 28.
    assert (rows[0].steps, rows[0].collisions) == (30, 28)


def test_endpoint_in_an_obstacle_is_refused_before_any_row(tmp_path, capsys):
    folder = tmp_path / "worlds"
    folder.mkdir()
    pillars().with_endpoints((1.0, 1.0, 0.5), (1.875, 1.875, 0.625)).to_file(folder / "bad.json")
    assert main(["bench", "--worlds", str(folder), "--output-dir", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "world 'bad'" in err and "start" in err
    assert not (tmp_path / "out").exists()
    # Every such world is named in the one line, so that one run tells them all.
    pillars().with_endpoints((0.125, 0.125, 0.375), (1.0, 1.0, 0.5)).to_file(folder / "bad2.json")
    corridor().to_file(folder / "good.json")
    assert main(["bench", "--worlds", str(folder), "--output-dir", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "world 'bad'" in err
    assert err.rstrip().endswith("(and 1 more: worlds 'bad2')")


def test_an_endpoint_within_the_margin_is_moved_with_one_warning_and_benchmarked(tmp_path,
                                                                                 capsys):
    # A goal 0.1 m from a pillar's face: free space, in a voxel the margin inflates.
    folder = tmp_path / "worlds"
    folder.mkdir()
    world = pillars("near").with_endpoints((0.375, 0.375, 0.625), (1.35, 1.1, 0.625))
    assert world.distance_to_blocks(world.goal) == pytest.approx(0.1)
    world.to_file(folder / "near.json")
    out = tmp_path / "out"
    assert main(["bench", "--worlds", str(folder), "--methods", "astar,dstar-lite",
                 "--output-dir", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.count("world 'near': goal [1.35, 1.1, 0.625] m lies within the 0.2 m margin") == 1
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["method"], r["success"]) for r in rows] == [("astar", "1"), ("dstar-lite", "1")]
    with pytest.warns(QuadnavWarning, match="world 'near': goal"):
        moved = parse_worlds(str(folder))[0].world
    grid = VoxelGrid.from_world(moved)
    assert moved.goal != world.goal and not grid.occupied[tuple(grid.point_to_index(moved.goal))]
    assert np.linalg.norm(np.subtract(moved.goal, world.goal)) <= 0.2 + 2 * 0.25


def test_a_registered_full_map_planner_is_a_method(tmp_path):
    from quadnav.bench.methods import METHODS
    from quadnav.planners import astar
    from quadnav.planners.registry import PLANNERS, Planner, register_planner

    def euclidean(request):
        return astar(request.grid, request.start, request.goal, heuristic="euclidean")

    register_planner(Planner("astar-euclidean", euclidean, "A*, the paper's heuristic"))
    try:
        rows = run_bench(bench_worlds(corridor(), pillars()), [make_method("astar-euclidean")],
                         tmp_path).rows
    finally:
        del PLANNERS["astar-euclidean"]
        METHODS.pop("astar-euclidean", None)
    assert [(r.method, r.success, r.cost_ratio) for r in rows] == [
        ("astar-euclidean", 1, 1.0), ("astar-euclidean", 1, 1.0)]


def test_report_orders_methods_as_asked(tmp_path):
    rows = run_bench(bench_worlds(pillars()), [make_method("dstar-lite"), make_method("astar")],
                     tmp_path).rows
    write_report(tmp_path, rows, methods=["astar"])
    table = (tmp_path / "summary.md").read_text().splitlines()
    assert table[2].startswith("| pillars | astar |")
    assert table[3].startswith("| pillars | dstar-lite |")


def test_row_invariants_over_many_worlds(tmp_path):
    worlds = parse_worlds("random:paper:15,walls:paper:15,floors:paper:15")
    methods = [make_method(m) for m in ("astar", "dijkstra", "dstar-lite", "dstar-lite-sphere")]
    rows = run_bench(worlds, methods, tmp_path).rows
    assert len(rows) == 45 * 4
    for row in rows:
        assert row.success_strict <= row.success and row.steps <= row.max_steps
        assert row.max_steps == max(500, 10 * row.optimal_steps)
        if row.method in ("astar", "dijkstra"):
            assert (row.success, row.cost_ratio, row.collisions) == (1, 1.0, 0)
        elif row.success:
            assert row.cost_ratio >= 1.0 and row.steps >= row.optimal_steps
            assert row.steps == len(np.asarray(_path(tmp_path, row))) - 1 + row.collisions


def _path(out, row):
    import json

    from quadnav.bench.runner import path_file

    return json.loads(path_file(out, row.key).read_text())["path"]


def test_a_long_list_of_suites_is_not_taken_for_a_file_name() -> None:
    from quadnav.bench.suites import parse_worlds

    spec = ",".join(f"maze:paper:1:{seed}" for seed in range(40))  # > 255 characters
    assert len(spec) > 255 and len(parse_worlds(spec)) == 40


def test_gallery_of_a_rock_world_draws_the_surface_near_the_path_not_the_blocks():
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from quadnav.bench.figures import gallery_figure
    from quadnav.plots import surface_near

    # Solid rock 3 x 2 x 2 m with a straight 1 m tunnel along x through its middle (two
    # free voxels across: the voxels touching a block count as occupied).
    rock = World(bounds=(0.0, 3.0, 0.0, 2.0, 0.0, 2.0),
                 blocks=(Block((0.0, 3.0, 0.0, 0.5, 0.0, 2.0)),
                         Block((0.0, 3.0, 1.5, 2.0, 0.0, 2.0)),
                         Block((0.0, 3.0, 0.5, 1.5, 0.0, 0.5)),
                         Block((0.0, 3.0, 0.5, 1.5, 1.5, 2.0))), name="rock")
    path = np.array([[0.625, 0.875, 0.875], [1.125, 1.125, 1.125]])
    surface = surface_near(rock, [path], 0.5)
    assert len(surface)
    assert surface[:, 0].max() == 1.125 + 0.5  # two voxels past the last path point
    assert surface[:, 0].min() == 0.125  # the world's edge, two voxels before the first
    # The tunnel's walls only: one voxel outside it, never in it.
    assert set(np.round(surface[:, 1:], 3).ravel()) <= {0.625, 0.875, 1.125, 1.375}
    off_centre = np.abs(surface[:, 1:] - 1.0).max(axis=1)
    assert np.all(off_centre == 0.375)
    figure = gallery_figure([("rock", rock), ("open", corridor("open"))],
                            {"rock": {"astar": path}, "open": {"astar": path}}, ["astar"])
    rock_ax, open_ax = figure.axes
    assert not any(isinstance(c, Poly3DCollection) for c in rock_ax.collections)
    assert "rock surface" in rock_ax.get_title()
    assert any(isinstance(c, Poly3DCollection) for c in open_ax.collections)
    assert open_ax.get_title() == "open"
    # plan's and navigate's figure (plot_world) of the same rock shows its path the same
    # way; without a path to show it draws the blocks.
    from quadnav.plots import ROCK_NOTE, plot_world

    (ax,) = plot_world(rock, paths={"astar": path}, title="astar").axes
    assert not any(isinstance(c, Poly3DCollection) for c in ax.collections)
    assert ax.get_title() == f"astar\n({ROCK_NOTE})"
    (ax,) = plot_world(rock).axes
    assert any(isinstance(c, Poly3DCollection) for c in ax.collections)
    assert ax.get_title() == "world 'rock'"


def test_gallery_shows_the_first_world_of_every_family_beyond_eight():
    from quadnav.bench.report import _gallery_worlds

    rows = [type("Row", (), {"world": f"{f}-{n}", "family": f})()
            for f in "abcdefghij" for n in range(3)]
    shown = _gallery_worlds(rows)  # type: ignore[arg-type]
    assert shown == [f"{f}-0" for f in "abcdefghij"]
    few = _gallery_worlds(rows[:6])  # type: ignore[arg-type]
    assert few == ["a-0", "b-0", "a-1", "a-2", "b-1", "b-2"]


def test_success_figure_gives_up_to_sixteen_methods_distinct_colours():
    from matplotlib.colors import to_rgb

    from quadnav.bench.figures import success_figure

    methods = [f"m{i}" for i in range(16)]
    rows = [type("Row", (), {"method": m, "family": "f", "success": 1, "success_strict": 1})()
            for m in methods]
    fig = success_figure(rows)  # type: ignore[arg-type]
    handles, labels = fig.axes[0].get_legend_handles_labels()
    assert labels == methods
    colours = {to_rgb(h.patches[0].get_facecolor()) for h in handles}
    assert len(colours) == 16


def test_success_figure_marks_a_method_that_reached_nothing():
    from quadnav.bench.figures import success_figure

    rows = [type("Row", (), {"method": m, "family": "f", "success": s, "success_strict": s})()
            for m, s in (("a", 1), ("b", 0))]
    fig = success_figure(rows)  # type: ignore[arg-type]
    texts = [(t.get_text(), t.get_position()[0]) for t in fig.axes[0].texts]
    assert texts == [("0 %", 1)]


def test_figures_name_a_method_with_a_path_option_by_its_file():
    from quadnav.bench.figures import _label

    assert _label("sb3:runs/baselines-4min/dqn.zip") == "sb3:dqn.zip"
    assert _label("generalist:C:\\runs\\g.pt") == "generalist:g.pt"
    assert _label("paper-standard:paper") == "paper-standard:paper"
    assert _label("astar") == "astar"


def test_figures_keep_full_names_where_two_files_share_a_name():
    from quadnav.bench.figures import _labels

    assert _labels(["sb3:a/dqn.zip", "sb3:b/ppo.zip"]) == ["sb3:dqn.zip", "sb3:ppo.zip"]
    assert _labels(["sb3:a/dqn.zip", "sb3:b/dqn.zip"]) == ["sb3:a/dqn.zip", "sb3:b/dqn.zip"]
