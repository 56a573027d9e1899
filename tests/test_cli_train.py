"""`quadnav train` and `quadnav reproduce`: smoke runs and bad input (one line, exit 2)."""

from __future__ import annotations

import csv
import json

import matplotlib.image
import pytest

from quadnav.cli import main
from quadnav.experiments.records import read_episodes_csv

TINY = {"bounds": {"extents": [0, 1, 0, 1, 0, 0.5]}, "blocks": [],
        "start": [0.1, 0.1, 0.1], "goal": [0.9, 0.9, 0.4]}
QUICK = ["--max-epochs", "5", "--max-steps", "60", "--no-progress"]


def _valid_png(path) -> None:
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200


def test_train_smoke(tmp_path, capsys) -> None:
    world = tmp_path / "tiny.json"
    world.write_text(json.dumps(TINY))
    out = tmp_path / "runs"
    # 300 steps per episode on this 4x4x2-voxel world: seed 0 reaches the goal in all 4
    # episodes (seeds 0-4 in at least 3), so the best path is always written.
    code = main(["train", "--approach", "persistent", "--world", str(world), "--episodes", "4",
                 "--seed", "0", "--preset", "no-null", "--output-dir", str(out), *QUICK,
                 "--max-steps", "300"])
    assert code == 0
    folder = out / "persistent-no-null-tiny-seed0"
    printed = capsys.readouterr().out
    assert f"wrote {folder}/" in printed
    settings = json.loads((folder / "settings.json").read_text())
    assert settings["settings"]["max_epochs"] == 5 and settings["settings"]["episodes"] == 4
    assert settings["seed"] == 0 and settings["versions"]["quadnav"]
    assert settings["preset"] == "no-null"
    assert settings["settings"]["navigation"]["include_null_action"] is False
    assert settings["settings"]["navigation"]["max_steps"] == 300
    episodes = read_episodes_csv(folder / "episodes.csv")
    assert len(episodes) == 4
    with (folder / "epochs.csv").open() as handle:
        assert next(csv.reader(handle)) == ["epoch", "episode", "loss"]
    for png in ("loss.png", "success.png", "best_path.png"):
        _valid_png(folder / png)
    assert (folder / "checkpoint.pt").stat().st_size > 0
    successes = [e for e in episodes if e["reached_goal"]]
    assert successes, "the run must reach the goal for this test to check best_path.json"
    best = json.loads((folder / "best_path.json").read_text())
    assert {"path", "voxel_path", "cost_voxels", "world"} <= set(best)
    shortest = min(successes, key=lambda e: e["path_length"])
    assert best["cost_voxels"] == pytest.approx(shortest["path_length"])
    assert best["episode"] == shortest["episode"]
    assert best["voxel_path"][0] == [0, 0, 0] and best["voxel_path"][-1] == [3, 3, 1]
    assert best["path"][0] == TINY["start"] and best["path"][-1] == TINY["goal"]
    assert f"best path {best['cost_voxels']:.2f} voxels" in printed


def test_train_without_a_success_writes_no_best_path(tmp_path, capsys) -> None:
    world = tmp_path / "tiny.json"
    world.write_text(json.dumps(TINY))
    out = tmp_path / "runs"
    # The goal voxel (3, 3, 1) is 3 moves from the start (0, 0, 0): 2 steps never reach it.
    code = main(["train", "--approach", "standard", "--world", str(world), "--episodes", "3",
                 "--seed", "0", "--output-dir", str(out), *QUICK, "--max-steps", "2"])
    assert code == 0
    folder = out / "standard-tiny-seed0"
    printed = capsys.readouterr().out
    assert "goal reached in 0 of 3 episodes (first: none)" in printed
    assert "no episode reached the goal: no best_path.json" in printed
    assert not (folder / "best_path.json").exists()
    assert not any(e["reached_goal"] for e in read_episodes_csv(folder / "episodes.csv"))
    assert (folder / "checkpoint.pt").stat().st_size > 0


def test_reproduce_smoke(tmp_path, capsys) -> None:
    out = tmp_path / "repro"
    code = main(["reproduce", "--seeds", "1", "--episodes", "2", "--output-dir", str(out),
                 "--standard-preset", "original-code", *QUICK])
    assert code == 0
    printed = capsys.readouterr().out
    assert printed.startswith("| approach |")
    assert "| standard | original-code | 1 |" in printed and "| persistent | paper | 1 |" in printed
    assert (out / "summary.md").read_text() in printed
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["approach"] for r in rows] == ["standard", "persistent"]
    for png in ("loss.png", "success.png", "best_paths.png", "overview.png"):
        _valid_png(out / png)
    assert {p.name for p in out.iterdir() if p.is_dir()} == {
        "standard-original-code-paper-seed0", "persistent-paper-seed0"}
    # a rerun into the same folder: refused, kept with --resume, replaced with --overwrite
    again = ["reproduce", "--seeds", "1", "--episodes", "2", "--output-dir", str(out),
             "--standard-preset", "original-code", *QUICK]
    assert main(again) == 2
    assert "--resume keeps" in capsys.readouterr().err
    assert main([*again, "--resume"]) == 0

    def without_wall_time(table: str) -> list[str]:  # the last column is wall time
        return [line.rsplit("|", 2)[0] for line in table.splitlines() if line.startswith("|")]

    assert without_wall_time(capsys.readouterr().out) == without_wall_time(printed)
    assert main([*again, "--overwrite"]) == 0
    with pytest.raises(SystemExit) as exit_info:
        main([*again, "--resume", "--overwrite"])
    assert exit_info.value.code == 2


def test_train_rerun_needs_resume_or_overwrite(tmp_path, capsys) -> None:
    argv = ["train", "--approach", "persistent", "--episodes", "2", "--output-dir",
            str(tmp_path), *QUICK]
    assert main(argv) == 0
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds a complete run; --overwrite replaces it" in err
    assert main([*argv, "--resume"]) == 0 and main([*argv, "--overwrite"]) == 0


@pytest.mark.parametrize(("argv", "message"), [
    (["train", "--approach", "greedy"], "invalid choice: 'greedy'"),
    (["train", "--preset", "best"], "invalid choice: 'best'"),
    (["train", "--episodes", "-3"], "episodes must be >= 0, got -3"),
    (["train", "--episodes", "0"], "episodes must be an integer >= 1, got 0"),
    (["train", "--episodes", "many"], "invalid int value: 'many'"),
    (["train", "--world", "MISSING.json"], "world file not found"),
    (["train", "--world", "BROKEN.json"], "is not valid JSON"),
    (["train", "--world", "BLOCKED.json"], "start"),
    (["train", "--seed", "-1"], "expected an integer >= 0"),
    (["reproduce", "--seeds", "0"], "expected an integer >= 1"),
    (["reproduce", "--episodes", "-1"], "episodes must be >= 0, got -1"),
    (["reproduce", "--world", "BROKEN.json"], "is not valid JSON"),
])
def test_bad_input_one_line_exit_2(tmp_path, capsys, monkeypatch, argv, message) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "BROKEN.json").write_text('{"bounds": {"extents": [0, 1,')
    blocked = dict(TINY, blocks=[{"extents": [0, 0.3, 0, 0.3, 0, 0.5]}])
    (tmp_path / "BLOCKED.json").write_text(json.dumps(blocked))
    out = tmp_path / "out"
    try:
        code = main([*argv, "--output-dir", str(out), "--no-progress"])
    except SystemExit as exit_:  # argparse errors exit from parse_args
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert message in err
    assert not out.exists()
