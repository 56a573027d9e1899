"""`quadnav plan --planner dstar-lite`: printed figures, path JSON, PNG and bad input."""

from __future__ import annotations

import json
import math

import pytest

from quadnav.cli import main
from quadnav.grid import VoxelGrid
from quadnav.planners import dstar_lite
from quadnav.worlds import paper_world


def _png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dstar_lite_rays14_prints_writes_json_and_png(tmp_path, capsys):
    out = tmp_path / "paper_dstar.json"
    assert main(["plan", "fixed", "--planner", "dstar-lite", "--sensor", "rays14",
                 "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    expected = dstar_lite(grid, grid.check_free_point(world.start, "start"),
                          grid.check_free_point(world.goal, "goal"), sensor="rays14")
    assert f"travelled cost {expected.cost:.4f} voxels" in printed
    assert f"cost ÷ A* optimal {expected.cost_ratio:.4f}" in printed
    assert f"{expected.replans} replans" in printed
    doc = json.loads(out.read_text())
    # The keys of the A* document, plus the D* Lite fields.
    for key in ("quadnav_version", "world", "resolution_m", "margin_m", "planner",
                "cost_voxels", "cost_m", "nodes_expanded", "time_s", "voxel_path", "path",
                "sensor", "sensor_range", "replans", "collisions", "reached_goal",
                "optimal_cost_voxels", "cost_ratio", "optimal_path"):
        assert key in doc, key
    assert doc["planner"] == "dstar-lite" and doc["sensor"] == "rays14"
    assert doc["sensor_range"] == 20 and doc["reached_goal"] is True
    assert doc["heuristic"] == "euclidean"
    assert doc["voxel_path"] == expected.voxel_path.tolist()
    assert doc["cost_voxels"] == pytest.approx(expected.cost)
    assert doc["optimal_cost_voxels"] == pytest.approx(18.928203)
    assert doc["path"][0] == [-1.5, -1.5, 0.5] and doc["path"][-1] == [2.0, 0.0, 1.5]
    assert doc["optimal_path"][0] == [-1.5, -1.5, 0.5]
    assert _png(out.with_suffix(".png"))


def test_dstar_lite_sphere_range_and_default_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    paper_world().to_file("paper.json")
    assert main(["plan", "paper.json", "--planner", "dstar-lite", "--sensor", "sphere",
                 "--sensor-range", "3", "--heuristic", "octile", "--no-png"]) == 0
    assert "dstar-lite (sphere, R=3)" in capsys.readouterr().out
    doc = json.loads((tmp_path / "paper_dstar-lite.json").read_text())
    assert doc["sensor"] == "sphere" and doc["sensor_range"] == 3
    assert doc["heuristic"] == "octile"
    assert doc["cost_ratio"] >= 1.0 and math.isfinite(doc["cost_ratio"])
    assert not (tmp_path / "paper_dstar-lite.png").exists()


def test_astar_output_keeps_its_format(tmp_path, capsys):
    out = tmp_path / "a.json"
    assert main(["plan", "fixed", "-o", str(out), "--no-png"]) == 0
    assert "astar: cost 18.9282 voxels" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["planner"] == "astar" and "replans" not in doc and "sensor" not in doc


def _enclosed_goal(tmp_path):
    # The goal in a closed room: walls, floor and ceiling of the room are blocks.
    room = [[2, 2.25, 0, 1.5, 0, 1.5], [3.25, 3.5, 0, 1.5, 0, 1.5],
            [2, 3.5, 0, 0.25, 0, 1.5], [2, 3.5, 1.25, 1.5, 0, 1.5],
            [2, 3.5, 0, 1.5, 0, 0.25], [2, 3.5, 0, 1.5, 1.25, 1.5]]
    path = tmp_path / "room.json"
    path.write_text(json.dumps({
        "bounds": {"extents": [0, 4, 0, 2, 0, 2]},
        "blocks": [{"extents": e, "color": [1, 0, 0]} for e in room],
        "start": [0.5, 1, 1], "goal": [2.75, 0.75, 0.75]}))
    return str(path)


@pytest.mark.parametrize(("argv", "message"), [
    (["--sensor-range", "0"], "expected an integer >= 1"),
    (["--sensor-range", "300"], "sensor range must be an integer in 1..255 voxels, got 300"),
    (["--sensor", "lidar"], "invalid choice: 'lidar'"),
])
def test_bad_sensor_options_are_one_line(argv, message, capsys):
    try:  # argparse rejects a bad choice by exiting, quadnav errors return the code
        code = main(["plan", "fixed", "--planner", "dstar-lite", "--no-png", *argv])
    except SystemExit as exit_:
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_unreachable_goal_is_one_line(tmp_path, capsys):
    code = main(["plan", _enclosed_goal(tmp_path), "--planner", "dstar-lite", "--margin", "0",
                 "--no-png", "-o", str(tmp_path / "x.json")])
    err = capsys.readouterr().err
    assert code == 2 and "unreachable" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.json").exists()
