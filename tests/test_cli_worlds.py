"""The CLI on worlds people already have (RotorPy's, no start or goal, blocks past the
bounds) with ``--start/--goal``, and ``quadnav world new`` for every family."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from quadnav.cli import main
from quadnav.worldgen import FAMILIES
from quadnav.worlds import World

# RotorPy's rotorpy/worlds/double_pillar.json: no start, no goal, bounds from z = -0.5.
DOUBLE_PILLAR = {
    "bounds": {"extents": [-3.5, 3.5, -5, 5, -0.5, 3]},
    "blocks": [
        {"extents": [-1.25, -1, -0.125, 0.125, -0.5, 3.0], "color": [0, 1, 0]},
        {"extents": [1, 1.25, -0.125, 0.125, -0.5, 3.0], "color": [1, 0, 0]},
    ],
}
ENDPOINTS = ["--start", "-3", "0", "1", "--goal", "3", "0", "1"]


@pytest.fixture
def rotorpy_world(tmp_path) -> Path:
    path = tmp_path / "double_pillar.json"
    path.write_text(json.dumps(DOUBLE_PILLAR))
    return path


def _lines(text: str) -> list[str]:
    return text.strip().splitlines()


@pytest.mark.parametrize("command", [
    ["plan"], ["plan", "--planner", "dstar-lite"], ["fly", "--planner", "astar"],
    ["train", "--episodes", "1", "--no-progress"],
])
def test_a_command_that_needs_endpoints_says_so_in_one_line(rotorpy_world, tmp_path, capsys,
                                                           command):
    name, *options = command
    where = ["--world", str(rotorpy_world)] if name == "train" else [str(rotorpy_world)]
    code = main([name, *where, *options, "-o" if name != "train" else "--output-dir",
                 str(tmp_path / "out")])
    assert code == 2
    err = _lines(capsys.readouterr().err)
    assert err == [f"quadnav {name}: error: world 'double_pillar' has no start; "
                   f"give --start X Y Z"]
    assert not (tmp_path / "out").exists()
    code = main([name, *where, *options, "--start", "-3", "0", "1",
                 "-o" if name != "train" else "--output-dir", str(tmp_path / "out")])
    assert code == 2
    assert "has no goal; give --goal X Y Z" in capsys.readouterr().err


def test_plan_a_rotorpy_world_with_start_and_goal(rotorpy_world, tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", str(rotorpy_world), *ENDPOINTS, "-o", str(out), "--no-png"]) == 0
    printed = capsys.readouterr()
    assert printed.err == ""
    assert printed.out.startswith("astar: cost ")
    document = json.loads(out.read_text())
    assert document["world"]["start"] == [-3.0, 0.0, 1.0]
    assert document["world"]["goal"] == [3.0, 0.0, 1.0]
    path = document["path"]
    assert path[0] == [-3.0, 0.0, 1.0] and path[-1] == [3.0, 0.0, 1.0]
    # The straight line runs through both pillars: the path goes round them.
    assert document["cost_m"] > 6.0


def test_endpoints_override_the_world_files(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", "fixed", "--goal", "2", "-1.5", "1", "-o", str(out), "--no-png"]) == 0
    document = json.loads(out.read_text())
    assert document["world"]["start"] == [-1.5, -1.5, 0.5]  # the paper map's own
    assert document["world"]["goal"] == [2.0, -1.5, 1.0]


@pytest.mark.parametrize(("options", "message"), [
    (["--start", "-3", "0"], "expected 3 arguments"),
    (["--start", "-3", "0", "up"], "expected a number, got 'up'"),
    (["--start", "-3", "0", "9", "--goal", "3", "0", "1"], "start [-3.0, 0.0, 9.0] lies outside"),
    (["--start", "-1.1", "0", "1", "--goal", "3", "0", "1"], "start [-1.1, 0.0, 1.0] m lies "
                                                            "inside an obstacle"),
])
def test_bad_endpoints_are_one_line_exit_2(rotorpy_world, capsys, options, message):
    try:
        code = main(["plan", str(rotorpy_world), *options])
    except SystemExit as exc:  # argparse
        code = exc.code
    assert code == 2
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and message in err[0], err


def test_a_block_past_the_bounds_is_one_warning_line_and_the_plan_goes_on(tmp_path, capsys):
    maze = {"bounds": {"extents": [0, 4, 0, 3, 0, 2]},
            "blocks": [{"extents": [-0.1, 4.1, 2.9, 3.1, 0, 2]},
                       {"extents": [2.0, 2.2, 0.0, 2.0, 0, 2]}]}
    path = tmp_path / "maze.json"
    path.write_text(json.dumps(maze))
    out = tmp_path / "plan.json"
    code = main(["plan", str(path), "--start", "0.5", "0.5", "1", "--goal", "3.5", "0.5", "1",
                 "-o", str(out), "--no-png"])
    assert code == 0
    err = _lines(capsys.readouterr().err)
    assert err == ["quadnav plan: warning: world 'maze': block [0] clipped to the bounds "
                   "[0.0, 4.0, 0.0, 3.0, 0.0, 2.0] (by up to 0.1 m)"]
    assert json.loads(out.read_text())["world"]["blocks"][0]["extents"] == [0, 4, 2.9, 3, 0, 2]


def test_world_show_draws_a_world_without_endpoints(rotorpy_world, tmp_path, capsys):
    out = tmp_path / "w.png"
    assert main(["world", "show", str(rotorpy_world), "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["world", "show", str(rotorpy_world), *ENDPOINTS, "-o", str(out)]) == 0


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_world_new_for_every_family(tmp_path, capsys, family):
    out = tmp_path / f"{family}.json"
    assert main(["world", "new", "--kind", family, "--size", "paper", "--seed", "4",
                 "-o", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}: {family}, ")
    world = World.from_file(out)
    assert world.family == family and world.start is not None and world.goal is not None
    again = tmp_path / "again.json"
    assert main(["world", "new", "--kind", family, "--seed", "4", "-o", str(again)]) == 0
    assert again.read_text() == out.read_text()


def test_world_new_sizes_and_paper_only_options(tmp_path, capsys):
    out = tmp_path / "w.json"
    assert main(["world", "new", "--kind", "maze", "--size", "12x6x2.5", "-o", str(out)]) == 0
    assert World.from_file(out).size_m == (12.0, 6.0, 2.5)
    assert main(["world", "new", "--kind", "random", "--blocks", "2", "-o", str(out)]) == 0
    assert len(World.from_file(out).blocks) == 2
    capsys.readouterr()
    for argv, message in [
        (["--kind", "walls", "--blocks", "3"], "--blocks apply to --kind random only"),
        (["--kind", "floors", "--size", "8x6x1.8"], "'floors' needs at least 3×2×2 m"),
        (["--kind", "walls", "--size", "huge"], "world size must be one of"),
    ]:
        assert main(["world", "new", *argv, "-o", str(tmp_path / "bad.json")]) == 2
        err = _lines(capsys.readouterr().err)
        assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "bad.json").exists()


def test_train_on_a_rotorpy_world_with_start_and_goal(rotorpy_world, tmp_path, capsys):
    out = tmp_path / "runs"
    code = main(["train", "--world", str(rotorpy_world), "--start", "-2", "0", "1", "--goal",
                 "2", "0", "1", "--episodes", "2", "--max-epochs", "5", "--max-steps", "40",
                 "--no-progress", "--output-dir", str(out)])
    assert code == 0
    [folder] = out.iterdir()
    assert folder.name.endswith("-double_pillar-seed0")
    settings = json.loads((folder / "settings.json").read_text())
    assert settings["world"]["start"] == [-2.0, 0.0, 1.0]
    assert settings["world"]["goal"] == [2.0, 0.0, 1.0]


def test_fly_a_rotorpy_world_with_start_and_goal(rotorpy_world, tmp_path, capsys):
    out = tmp_path / "flight"
    code = main(["fly", str(rotorpy_world), "--planner", "astar", "--start", "-2", "0", "1",
                 "--goal", "2", "0", "1", "-o", str(out), "--no-progress"])
    printed = capsys.readouterr()
    assert code == 0, printed
    assert "clean flight" in printed.out
    flight = json.loads((out / "flight.json").read_text())
    assert flight["world"]["start"] == [-2.0, 0.0, 1.0]
    assert flight["result"]["success"] is True


def test_fly_a_bench_path_on_the_rotorpy_world_file_it_came_from(rotorpy_world, tmp_path,
                                                                 capsys):
    # The bench draws a RotorPy world's endpoints; its path file flies on the world file
    # as given, which takes the path's own start and goal.
    folder = tmp_path / "worlds"
    folder.mkdir()
    (folder / rotorpy_world.name).write_text(rotorpy_world.read_text())
    bench = tmp_path / "bench"
    assert main(["bench", "--worlds", str(folder), "--methods", "astar", "--output-dir",
                 str(bench), "--no-progress", "-q"]) == 0
    path_file = bench / "paths" / "double_pillar" / "astar_s0.json"
    out = tmp_path / "flight"
    code = main(["fly", str(folder / rotorpy_world.name), "--path", str(path_file), "-o",
                 str(out), "--no-progress"])
    printed = capsys.readouterr()
    assert code == 0, printed
    drawn = json.loads((bench / "worlds" / "double_pillar.json").read_text())
    flight = json.loads((out / "flight.json").read_text())
    assert flight["world"]["start"] == drawn["start"] and flight["world"]["goal"] == drawn["goal"]
    # --start still overrides, and a path that does not start there is refused.
    code = main(["fly", str(folder / rotorpy_world.name), "--path", str(path_file),
                 "--start", *(str(c + 0.5) for c in drawn["start"][:2]), str(drawn["start"][2]),
                 "-o", str(tmp_path / "other"), "--no-progress"])
    assert code == 2 and "start" in capsys.readouterr().err
    # A malformed first point is named with the file it came from, in one line.
    bad = tmp_path / "bad_path.json"
    bad.write_text(json.dumps({"world": "double_pillar", "path": [["a", 0, 1], [1, 0, 1]]}))
    code = main(["fly", str(folder / rotorpy_world.name), "--path", str(bad), "-o",
                 str(tmp_path / "bad"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "bad_path.json" in err[0] and "'a'" in err[0]
