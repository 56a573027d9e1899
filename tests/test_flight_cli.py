"""``quadnav fly``: smoke runs, exit codes, and one-line errors on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from quadnav.cli import main
from quadnav.errors import QuadnavWarning
from quadnav.io import write_json
from quadnav.worldgen import random_block
from quadnav.worlds import paper_world


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("plan")
    assert main(["plan", "fixed", "-o", str(folder / "fixed_astar.json"), "--no-png"]) == 0
    return folder / "fixed_astar.json"


def _error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_fly_a_planned_path_with_video(planned: Path, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    code = main(["fly", "fixed", "--path", str(planned), "--output-dir", str(out), "--video",
                 "--fps", "2", "--max-frames", "6", "--no-progress"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "clean flight" in printed and "collision no" in printed and "at goal yes" in printed
    names = sorted(p.name for p in out.iterdir())
    assert names == ["flight.csv", "flight.json", "flight.mp4", "flight_3d.png", "tracking.png"]
    summary = json.loads((out / "flight.json").read_text())
    assert summary["result"]["success"] is True
    assert summary["settings"]["speed_m_s"] == 1.0
    assert summary["margin_m"] == 0.2 and "quadnav_version" in summary
    assert len(iio.imread(out / "flight.mp4", index=None)) == 6


def test_fly_plans_now_with_dstar_lite_and_writes_a_gif(tmp_path, capsys) -> None:
    out = tmp_path / "out"
    code = main(["fly", "fixed", "--planner", "dstar-lite", "--output-dir", str(out), "--gif",
                 "--max-frames", "3", "--speed", "0.8", "--no-progress"])
    assert code == 0, capsys.readouterr()
    assert "dstar-lite (planned now): clean flight" in capsys.readouterr().out
    assert iio.imread(out / "flight.gif", index=None).shape[0] == 3
    assert json.loads((out / "flight.json").read_text())["settings"]["speed_m_s"] == 0.8


def test_fly_the_best_path_of_a_run(planned: Path, tmp_path, capsys) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "best_path.json").write_text(planned.read_text())
    code = main(["fly", "fixed", "--run", str(run), "--output-dir", str(tmp_path / "out"),
                 "--no-progress"])
    assert code == 0
    assert "best_path.json: clean flight" in capsys.readouterr().out


def test_a_flight_that_collides_exits_1(planned: Path, tmp_path, capsys) -> None:
    # A robot of radius 0.45 m cannot pass between the pillars 1 m apart.
    code = main(["fly", "fixed", "--path", str(planned), "--output-dir", str(tmp_path / "out"),
                 "--robot-radius-m", "0.45", "--no-progress"])
    assert code == 1
    assert "COLLISION" in capsys.readouterr().out
    summary = json.loads((tmp_path / "out" / "flight.json").read_text())
    assert summary["result"]["collided"] is True and summary["settings"]["robot_radius_m"] == 0.45


def _path_file(tmp_path: Path, planned: Path, path: object, **changes: object) -> Path:
    document = json.loads(planned.read_text())
    document["path"] = path
    document.update(changes)
    target = tmp_path / "bad.json"
    write_json(target, document)
    return target


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda doc: [], "the path is empty"),
        (lambda doc: [doc["path"][0], [-2.5, 0.0, 1.0], doc["path"][-1]],
         "leaves the world bounds"),
        (lambda doc: [doc["path"][0], doc["path"][-1]], "crosses an obstacle"),
        (lambda doc: doc["path"][2:], "the path starts at"),
        (lambda doc: "nowhere", "list of [x, y, z] points"),
    ],
)
def test_bad_paths_exit_2_with_one_line(planned: Path, tmp_path, capsys, make, message) -> None:
    document = json.loads(planned.read_text())
    bad = _path_file(tmp_path, planned, make(document))
    # -o, the old spelling of --output-dir, still works
    assert main(["fly", "fixed", "--path", str(bad), "-o", str(tmp_path / "o")]) == 2
    line = _error_line(capsys)
    assert line.startswith("quadnav fly: error:") and message in line
    assert not (tmp_path / "o").exists()


def test_path_planned_for_another_world_exits_2(planned: Path, tmp_path, capsys) -> None:
    other = random_block(seed=3)
    bad = _path_file(tmp_path, planned, json.loads(planned.read_text())["path"],
                     world=other.to_dict())
    assert main(["fly", "fixed", "--path", str(bad)]) == 2
    assert "was planned for another world" in _error_line(capsys)
    # Without the embedded world, the start and goal still give it away.
    nameless = tmp_path / "nameless.json"
    document = json.loads(planned.read_text())
    del document["world"]
    write_json(nameless, document)
    world_file = tmp_path / "other.json"
    paper_world().with_endpoints((2.5, 1.5, 1.0), (2.0, 0.0, 1.5)).to_file(world_file)
    assert main(["fly", str(world_file), "--path", str(nameless)]) == 2
    assert "the path starts at" in _error_line(capsys)


def test_a_path_planned_with_other_endpoints_on_the_same_world_flies_them(
        planned: Path, tmp_path, capsys) -> None:
    # `quadnav plan/navigate WORLD --start ... --goal ...` then `quadnav fly WORLD --path`:
    # the path file embeds the world it was planned for, endpoints and all.
    world_file = tmp_path / "same_blocks.json"
    paper_world().with_endpoints((2.5, 1.5, 1.0), (2.0, 0.0, 1.5)).to_file(world_file)
    out = tmp_path / "flight"
    assert main(["fly", str(world_file), "--path", str(planned), "-o", str(out),
                 "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "was planned from" in err and "flying those" in err
    flight = json.loads((out / "flight.json").read_text())
    assert flight["world"]["start"] == list(paper_world().start)
    # --start given: the user's endpoints, and the path that does not start there is refused.
    assert main(["fly", str(world_file), "--path", str(planned), "--start", "2.5", "1.5",
                 "1.0", "-o", str(tmp_path / "o2")]) == 2
    assert "planned for another world" in _error_line(capsys)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fly", "missing.json", "--planner", "astar"], "world file not found"),
        (["fly", "fixed", "--path", "missing.json"], "file not found"),
        (["fly", "fixed", "--run", "no_such_run"], "no best_path.json in run folder"),
        (["fly", "fixed", "--planner", "astar", "--speed", "0"], "speed_m_s must be a positive"),
        (["fly", "fixed", "--planner", "astar", "--max-frames", "1"], "--max-frames must be"),
    ],
)
def test_bad_arguments_exit_2(argv: list[str], message: str, capsys) -> None:
    assert main(argv) == 2
    assert message in _error_line(capsys)


def test_a_source_is_required(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["fly", "fixed"])
    assert exc.value.code == 2
    assert "one of the arguments --path --planner --run is required" in capsys.readouterr().err


def test_not_a_path_file(tmp_path, capsys) -> None:
    bad = tmp_path / "x.json"
    bad.write_text(json.dumps({"points": []}))
    assert main(["fly", "fixed", "--path", str(bad)]) == 2
    assert "is not a path file" in _error_line(capsys)


def test_a_benchmark_path_file_names_its_world(planned: Path, tmp_path, capsys) -> None:
    # quadnav bench writes OUT/worlds/NAME.json and paths whose "world" is NAME.
    world_file = tmp_path / "worlds" / "paper-0.json"
    world_file.parent.mkdir()
    paper_world().to_file(world_file)
    path = json.loads(planned.read_text())["path"]
    bench_path = tmp_path / "astar_s0.json"
    write_json(bench_path, {"world": "paper-0", "method": "astar", "seed": 0, "path": path})
    out = tmp_path / "flight"
    assert main(["fly", str(world_file), "--path", str(bench_path), "--output-dir", str(out),
                 "--no-progress"]) == 0
    assert (out / "flight.json").is_file()
    write_json(bench_path, {"world": "paper-1", "method": "astar", "seed": 0, "path": path})
    assert main(["fly", str(world_file), "--path", str(bench_path), "--output-dir",
                 str(tmp_path / "o2")]) == 2
    assert "planned for the world 'paper-1', not for the one given ('paper-0')" in (
        _error_line(capsys))


def test_a_start_within_the_margin_is_moved_planned_and_flown(tmp_path, capsys) -> None:
    # The paper map with its start 0.1 m from a pillar's face: free, but its voxel inflated.
    world = paper_world().with_endpoints((-1.25, -1.1, 1.0), None)
    assert world.distance_to_blocks(world.start) == pytest.approx(0.1)
    world_file = tmp_path / "near.json"
    world.to_file(world_file)
    path_file = tmp_path / "near_astar.json"
    assert main(["plan", str(world_file), "-o", str(path_file), "--no-png"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "start [-1.25, -1.1, 1.0] m lies within the 0.2 m margin" in err[0]
    document = json.loads(path_file.read_text())
    moved = document["world"]["start"]
    assert document["path"][0] == moved != [-1.25, -1.1, 1.0]
    out = tmp_path / "flight"
    assert main(["fly", str(world_file), "--path", str(path_file), "--output-dir", str(out),
                 "--no-progress"]) == 0
    printed = capsys.readouterr()
    assert "clean flight" in printed.out
    # The world file's start moves as it did for the planner: no other endpoints to tell of.
    assert printed.err.count("\n") == 1 and "moved" in printed.err
    # A learner's run keeps the moved start too, so that fly --run takes its best path.
    from quadnav.agents import LearnerSettings
    from quadnav.experiments.runs import best_path_document, prepare_run

    with pytest.warns(QuadnavWarning, match="start"):
        run = prepare_run(world, LearnerSettings.paper(episodes=1), 0, tmp_path / "runs")
    assert list(run.world.start) == moved
    document = best_path_document(run.world, run.task.grid,
                                  np.array([run.task.start, run.task.goal]), planner="test")
    assert document["path"][0] == moved
