"""The benchmark scripts' own logic: the unseen families' worlds and the failure analysis."""

from __future__ import annotations

import importlib.util
import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

from quadnav.bench.suites import draw_endpoints
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worlds import World

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"_bench_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _optimal_points(world: World) -> np.ndarray:
    """The voxel centres (m) of A*'s path from the world's start to its goal."""
    grid = VoxelGrid.from_world(world)
    path = astar(grid, grid.check_free_point(world.start, "start"),
                 grid.check_free_point(world.goal, "goal")).voxel_path
    return grid.index_to_point(path)


def _joined(world: World, extra: list[list[float]] = ()) -> bool:
    """Whether A* joins the world's start and goal once the blocks ``extra`` are added."""
    from quadnav.errors import NoPathError

    try:
        _optimal_points(World.from_dict({**world.to_dict(), "blocks": [
            {"extents": b.extents} for b in world.blocks] + [{"extents": e} for e in extra]}))
    except NoPathError:
        return False
    return True


@pytest.fixture
def three_draws(tmp_path: Path) -> Path:
    """A folder with three worlds of every unseen family (seed 4242)."""
    _script("unseen_families").write(tmp_path, 3, 4242)
    return tmp_path


def test_unseen_families_write_loadable_worlds_with_connected_endpoints(tmp_path):
    families = _script("unseen_families")
    assert families.write(tmp_path, 1, 4242) == len(families.FAMILIES)
    for family in families.FAMILIES:
        world = World.from_file(tmp_path / f"{family}-0.json")
        assert world.family == family and bool(world.blocks) == (family != "empty")
        if world.start is not None:  # endpoints in the file: free and joined
            start, goal = world.start, world.goal
        else:
            start, goal = draw_endpoints(world, 0)
        grid = VoxelGrid.from_world(world)
        astar(grid, grid.check_free_point(start, "start"), grid.check_free_point(goal, "goal"))
    again = tmp_path / "again"
    families.write(again, 1, 4242)
    assert all((again / p.name).read_bytes() == p.read_bytes() for p in tmp_path.glob("*.json"))


def test_bugtrap_is_open_only_away_from_the_goal(tmp_path):
    families = _script("unseen_families")
    for seed in range(4):  # seeds 7 and 20 once sealed the box or put a block on the goal
        families.write(tmp_path / str(seed), 3, [7, 20, 21, 32][seed])
    for world_file in sorted(tmp_path.glob("*/bugtrap-*.json")):
        world = World.from_file(world_file)
        grid = VoxelGrid.from_world(world)
        start = grid.check_free_point(world.start, "start")
        goal = grid.check_free_point(world.goal, "goal")
        path = astar(grid, start, goal).voxel_path
        # The way out leaves the box through its open side, away from the goal: the
        # optimal path first moves away from the goal along x.
        assert path[:, 0].min() < start[0] < goal[0]


def test_the_cage_and_the_chimney_have_their_one_way_out(three_draws):
    for n in range(3):
        cage = World.from_file(three_draws / f"cage-{n}.json")
        grid = VoxelGrid.from_world(cage)
        start, goal = (grid.check_free_point(cage.start, "start"),
                       grid.check_free_point(cage.goal, "goal"))
        path = astar(grid, start, goal).voxel_path
        # Into the box through its far face only: the path passes beyond the goal in x.
        assert path[:, 0].max() > goal[0] > start[0]
        chimney = World.from_file(three_draws / f"chimney-{n}.json")
        grid = VoxelGrid.from_world(chimney)
        start, goal = (grid.check_free_point(chimney.start, "start"),
                       grid.check_free_point(chimney.goal, "goal"))
        top = max(b.extents[5] for b in chimney.blocks)  # the shaft's walls
        path = astar(grid, start, goal).voxel_path
        highest = grid.index_to_point(path[path[:, 2].argmax()])
        assert highest[2] > top  # out over the top of the shaft


def test_the_fence_passes_only_through_its_gates_and_the_table_only_from_its_open_side(
        three_draws):
    for n in range(3):
        fence = World.from_file(three_draws / f"fence-{n}.json")
        gates = []
        for x in sorted({b.extents[0] for b in fence.blocks}):  # one fence per bar x
            ys = sorted(b.extents[2] for b in fence.blocks if b.extents[0] == x)
            k = int(np.argmax(np.diff(ys)))  # the gate: the one wide gap between bars
            gates.append([x, x + 0.15, ys[k] + 0.15, ys[k + 1], 0.0, 4.0])
        assert _joined(fence) and not _joined(fence, gates)  # the bars' gaps are too narrow
        table = World.from_file(three_draws / f"table-{n}.json")
        top = next(b for b in table.blocks if b.extents[4] == 0.9)  # the table's top
        x0, x1, y0, y1 = top.extents[:4]
        # Closing all four sides leaves the goal no way in: it is under the table.
        sides = [[x0 - 0.3, x0, y0, y1, 0.0, 0.9], [x1, x1 + 0.3, y0, y1, 0.0, 0.9],
                 [x0, x1, y0 - 0.3, y0, 0.0, 0.9], [x0, x1, y1, y1 + 0.3, 0.0, 0.9]]
        assert _joined(table) and not _joined(table, sides)


def test_the_cup_and_the_comb_are_left_the_long_way_and_the_office_only_by_its_doors(
        three_draws):
    for n in range(3):
        cup = World.from_file(three_draws / f"cup-{n}.json")
        rim = min(b.extents[0] for b in cup.blocks)  # the cup's open side, away from the goal
        assert _optimal_points(cup)[:, 0].min() < rim < cup.start[0]
        comb = World.from_file(three_draws / f"comb-{n}.json")
        wall = max(comb.blocks, key=lambda b: b.extents[3] - b.extents[2])  # across x
        # Round the far end of the wall in y: the start and the goal are at its closed end.
        assert _optimal_points(comb)[:, 1].max() > wall.extents[3]
        office = World.from_file(three_draws / f"office-{n}.json")
        doors = []
        for y0 in (4.25, 5.6):  # the corridor's two walls: a 1 m gap in each per room
            xs = sorted((b.extents[0], b.extents[1]) for b in office.blocks
                        if b.extents[2] == y0)
            doors += [[a[1], b[0], y0, y0 + 0.15, 0.0, 3.0] for a, b in itertools.pairwise(xs)]
        assert len(doors) == 8 and all(abs(d[1] - d[0] - 1.0) < 1e-6 for d in doors)
        assert _joined(office) and not _joined(office, doors)


def test_the_diagonal_corridor_runs_at_45_degrees_and_curtains_pass_only_their_holes(
        three_draws):
    for n in range(3):
        corridor = World.from_file(three_draws / f"diagonal-{n}.json")
        steps = np.diff(_optimal_points(corridor), axis=0)
        # Along edge diagonals of the xy plane, the one kind of move no ray looks along.
        assert np.mean((np.abs(steps[:, 0]) > 0) & (np.abs(steps[:, 1]) > 0)) > 0.9
        assert np.abs(np.diff(np.sign(steps[:, :2]), axis=0)).max() == 0  # one diagonal
        curtains = World.from_file(three_draws / f"curtains-{n}.json")
        holes = [[b.extents[0], b.extents[1], b.extents[3], next(
            c.extents[2] for c in curtains.blocks
            if c.extents[0] == b.extents[0] and c.extents[2] > b.extents[3]), 0.0, 3.0]
            for b in curtains.blocks if b.extents[2] == 0.0]  # y from each sheet's first part
        assert len(holes) >= 4 and _joined(curtains) and not _joined(curtains, holes)


def test_boxes_of_cells_cover_exactly_the_solid_cells():
    families = _script("unseen_families")
    rng = np.random.default_rng(0)
    solid = rng.random((6, 5, 4)) < 0.4
    covered = np.zeros_like(solid)
    for x0, x1, y0, _, z0, _ in families.boxes_of_cells(solid, cell=1.0):
        covered[int(x0):int(x1), int(y0), int(z0)] = True
    np.testing.assert_array_equal(covered, solid)


def test_the_failure_script_finds_the_wall_in_the_way_and_its_opening():
    failures = _script("generalist_failures")
    occupied = np.zeros((10, 6, 4), dtype=bool)
    occupied[5] = True
    occupied[5, 2, 1] = False  # one free voxel: the opening
    first_seen = np.full(occupied.shape, -1)
    first_seen[5, :3] = 40  # the robot saw half of the wall from step 40
    line = failures._sheet_between(occupied, first_seen, np.array([1, 1, 1]),
                                   np.array([8, 1, 1]), 100)
    assert line == ("; before the sheet at x = 5: opening 1 of 24 voxels, 50 % of the sheet "
                    "seen at 0.2 voxels a step, 1 voxels of the opening")
    assert failures._sheet_between(occupied, first_seen, np.array([6, 1, 1]),
                                   np.array([8, 1, 1]), 100) == ""


@pytest.mark.parametrize(("argv", "message"), [(["--count", "0"], "--count must be at least 1"),
                                             (["--seed", "-3"], "--seed must be an integer >= 0")])
def test_unseen_families_refuses_bad_input(tmp_path, argv, message, capsys, monkeypatch):
    families = _script("unseen_families")
    monkeypatch.setattr(sys, "argv", ["unseen_families.py", str(tmp_path), *argv])
    with pytest.raises(SystemExit) as stop:
        families.main()
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_the_failure_script_reports_a_goal_proved_unreachable(tmp_path, capsys):
    from quadnav.agents.generalist import load_generalist
    from quadnav.bench import make_method, run_bench
    from quadnav.bench.suites import BenchWorld

    world = World.from_dict({"bounds": {"extents": [0, 6, 0, 4, 0, 2]}, "blocks": [
        {"extents": [4, 6, 2, 2.2, 0, 2]}, {"extents": [4, 4.2, 2, 4, 0, 2]}],
        "start": [0.5, 0.5, 1.0], "goal": [5.2, 3.2, 1.0]})
    run_bench([BenchWorld("sealed", "sealed", world, "test")], [make_method("generalist")],
              tmp_path)
    _script("generalist_failures").explain(tmp_path, load_generalist("default"))
    line = capsys.readouterr().out.strip()
    assert line.startswith("sealed") and line.endswith("goal proved unreachable")


def test_the_paired_script_averages_over_the_worlds_both_reach(tmp_path, capsys, monkeypatch):
    from quadnav.bench import make_method, run_bench
    from quadnav.bench.runner import read_rows
    from quadnav.bench.suites import _parse_suite

    worlds = _parse_suite("walls:paper:3") + _parse_suite("random:paper:2")
    run_bench(worlds, [make_method("astar")], tmp_path / "a")
    run_bench(worlds, [make_method("dstar-lite:3")], tmp_path / "b")
    rows = {(r.world, r.method): r for d in ("a", "b") for r in read_rows(tmp_path / d /
                                                                            "results.csv")}
    script = _script("paired_cost_ratio")
    table, no_worse, cells = script.paired_table([tmp_path / "a", tmp_path / "b"], "astar",
                                                 "dstar-lite:3")
    assert cells == 2 and no_worse == 2  # A* is the optimum: never worse
    for family in ("walls", "random"):
        both = [(rows[w, "astar"], rows[w, "dstar-lite:3"]) for w, m in rows
                if m == "astar" and w.startswith(family) and rows[w, "astar"].success
                and rows[w, "dstar-lite:3"].success]
        mean = np.mean([b.cost_ratio for _, b in both])
        assert f"| {family} | paper | {len(both)} | 1.000 | {mean:.3f} |" in table
    monkeypatch.setattr(sys, "argv", ["paired_cost_ratio.py", str(tmp_path / "a"),
                                      str(tmp_path / "none"), "--methods", "astar", "x"])
    with pytest.raises(SystemExit) as stop:
        script.main()
    assert stop.value.code == 2 and "no results.csv" in capsys.readouterr().err


@pytest.mark.parametrize(("name", "argv", "message"), [
    ("tune_generalist_decision", ["--onset", "0.2", "-1"], "--onset takes numbers >= 0"),
    ("tune_generalist_decision", ["--radius", "3", "0"],
     "--radius takes integers in [1, 8], got [3, 0]"),
    ("paired_validation", ["--seed", "1000", '{"plan_weight": 2.0}'],
     "differ from the training (0) and evaluation"),
    ("paired_validation", ['{"mu": 2}'], "unknown decision settings ['mu']"),
    ("paired_validation", ['{"plan_weight": -1}'], "plan_weight = -1"),
    ("paired_validation", ["not json"], "a JSON object of settings"),
    ("paired_validation", ['{"plan_weight": 2.0}', "--count", "huge=3"],
     "--count takes SIZE=N"),
    ("paired_validation", ["--agent", "missing.pt", '{"plan_weight": 2.0}'],
     "no generalist weights at missing.pt"),
])
def test_the_decision_validation_scripts_refuse_bad_input(name, argv, message, capsys,
                                                          monkeypatch):
    script = _script(name)
    monkeypatch.setattr(sys, "argv", [f"{name}.py", *argv])
    with pytest.raises(SystemExit) as stop:
        script.main()
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_the_paired_validation_of_the_shipped_rule_against_itself(capsys, monkeypatch):
    # A variant equal to the shipped rule flies the same episodes: equal success, ×1.
    validation = _script("paired_validation")
    monkeypatch.setattr(sys, "argv", [
        "paired_validation.py", "--seed", "5000", "--count", "paper=2", "--count", "medium=0",
        "--count", "12x10x6=0", '{"plan_weight": 3.0}', '{"plan_weight": 0.0}'])
    validation.main()
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("14 worlds (base seed 5000)")
    same = out[1]
    assert "strict success" in same and "×1.0000 of the shipped rule's" in same
    strict = same.split("strict success ")[1].split(" shipped")[0].split(" % against ")
    assert strict[0] == strict[1].rstrip(" %")
