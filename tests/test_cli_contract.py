"""The contract every command keeps: --quiet, python -m quadnav, SIGTERM as Ctrl-C,
one spelling for outputs, and outputs published together or not at all (quadnav.io)."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from quadnav.cli import _leaf_parsers, build_parser, main
from quadnav.io import OutputError, atomic_path, staged_directory, staged_files


def test_every_command_takes_quiet():
    names = sorted(p.prog for p in _leaf_parsers(build_parser()))
    assert names == sorted(["quadnav world new", "quadnav world show", "quadnav plan",
                            "quadnav train", "quadnav reproduce", "quadnav fly", "quadnav bench",
                            "quadnav generalist train", "quadnav navigate"])
    for parser in _leaf_parsers(build_parser()):
        assert any("--quiet" in a.option_strings for a in parser._actions), parser.prog


def test_quiet_prints_nothing_and_still_writes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "fixed", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fixed_astar.json", "fixed_astar.png"]
    assert main(["plan", "fixed", "-o", "loud.json"]) == 0
    assert "wrote loud.json and loud.png" in capsys.readouterr().out


def test_quiet_train_has_no_progress_bar(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["train", "--episodes", "2", "--max-steps", "5", "--max-epochs", "2",
                 "--quiet", "--output-dir", "runs"])
    assert code == 0
    captured = capsys.readouterr()
    assert captured.out == "" and "ep/s" not in captured.err and captured.err == ""


def test_python_dash_m_quadnav(tmp_path):
    done = subprocess.run([sys.executable, "-m", "quadnav", "world", "new", "-o", "w.json"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("wrote w.json: fixed")
    done = subprocess.run([sys.executable, "-m", "quadnav", "plan", "w.json", "-o", ""],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr == "quadnav plan: error: -o/--output '': expected a file name\n"


def test_help_describes_the_package_not_its_errors():
    import pydoc

    import quadnav

    text = pydoc.render_doc(quadnav, renderer=pydoc.plaintext)
    assert "quadrotor navigation in unknown 3D environments" in text.splitlines()[3]
    assert "CLASSES" not in text and "with_traceback" not in text
    from quadnav import QuadnavError  # still importable from the top

    assert QuadnavError.__module__ == "quadnav.errors"


def test_outputs_have_one_spelling():
    # -o/--output names one file, --output-dir a folder; fly's old -o stays a hidden alias.
    parser = build_parser()
    for parser_ in _leaf_parsers(parser):
        options = {o for a in parser_._actions for o in a.option_strings}
        folder = parser_.prog.split()[1] in ("train", "reproduce", "fly", "bench", "generalist")
        assert ("--output-dir" in options) == folder, parser_.prog
        helped = [a for a in parser_._actions if "--output" in a.option_strings]
        if folder and helped:
            assert helped[0].help == "==SUPPRESS==" and helped[0].dest == "output_dir"


@pytest.mark.slow
def test_sigterm_stops_train_like_ctrl_c(tmp_path):
    process = subprocess.Popen(
        [sys.executable, "-m", "quadnav", "train", "--episodes", "100000", "--no-progress",
         "--output-dir", "runs"], cwd=tmp_path, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list((tmp_path / "runs").glob("*.partial/*")):
            time.sleep(0.1)
        time.sleep(0.5)
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "quadnav train: interrupted"
    assert "rerun with --resume" in err and "Traceback" not in err


# --------------------------------------------------------------- quadnav.io
def test_staged_files_publish_all_or_nothing(tmp_path):
    (tmp_path / "a.json").write_text("old")
    with pytest.raises(RuntimeError), staged_files(tmp_path / "a.json", tmp_path / "a.png") \
            as (j, p):
        j.write_text("new")
        raise RuntimeError("the PNG failed")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.json"]
    assert (tmp_path / "a.json").read_text() == "old"
    with staged_files(tmp_path / "a.json", None, tmp_path / "a.png") as (j, none, p):
        assert none is None and j.name == "a.json" and p.suffix == ".png"
        j.write_text("new")
        p.write_bytes(b"png")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.json", "a.png"]
    assert (tmp_path / "a.json").read_text() == "new"


def test_staged_files_refuse_a_target_never_written(tmp_path):
    with pytest.raises(OutputError, match="nothing was written to"), \
            staged_files(tmp_path / "a.json") as (_,):
        pass
    assert list(tmp_path.iterdir()) == []


def test_staged_errors_name_the_target_not_the_temporary(tmp_path):
    target = tmp_path / "out" / "a.json"
    with pytest.raises(OSError) as info, staged_files(target) as (staged,):
        raise OSError(28, "No space left on device", str(staged))
    assert info.value.filename == str(target)
    folder = tmp_path / "flight"
    with pytest.raises(OSError) as info, staged_directory(folder) as stage:
        raise OSError(28, "No space left on device", str(stage / "flight.csv"))
    assert info.value.filename == str(folder / "flight.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert list((tmp_path / "out").iterdir()) == []


def test_staged_directory_creates_or_fills_the_folder(tmp_path):
    folder = tmp_path / "flight"
    with staged_directory(folder) as stage:
        (stage / "a.csv").write_text("1")
    assert sorted(p.name for p in folder.iterdir()) == ["a.csv"]
    (folder / "keep.txt").write_text("mine")
    with staged_directory(folder) as stage:
        (stage / "a.csv").write_text("2")
        (stage / "b.png").write_text("3")
    assert sorted(p.name for p in folder.iterdir()) == ["a.csv", "b.png", "keep.txt"]
    assert (folder / "a.csv").read_text() == "2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_folder_is_named_not_the_temporary(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(PermissionError) as info, atomic_path(folder / "a.json") as tmp:
            tmp.write_text("x")
        assert info.value.filename == str(folder / "a.json")
    finally:
        folder.chmod(0o700)


def test_quiet_does_not_swallow_errors(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["plan", "missing.json", "--quiet"]) == 2
    assert "world file not found: 'missing.json'" in capsys.readouterr().err
    assert not list(Path(tmp_path).iterdir())


# ------------------------------------------------------------------ bounded work
@pytest.mark.parametrize(("family", "resolution"), [("random", 0.25), ("walls", 0.1),
                                                    ("clutter", 0.3), ("forest", 0.25)])
def test_inflated_margin_is_the_voxels_whose_centre_is_in_no_block(family, resolution):
    # world show --inflated draws the margin with one window per block (it compared
    # every voxel with every block: minutes on large worlds); same voxels as before.
    import numpy as np

    from quadnav.grid import VoxelGrid
    from quadnav.plots import _centres_in_blocks
    from quadnav.worldgen import generate_world

    world = generate_world(family, "medium", 1)
    grid = VoxelGrid.from_world(world, resolution, 0.2)
    centres = grid.index_to_point(np.argwhere(grid.occupied))
    brute = np.zeros(len(centres), dtype=bool)
    for block in world.blocks:
        brute |= np.all((centres >= block.lower) & (centres <= block.upper), axis=1)
    assert brute.any() and not brute.all()
    assert np.array_equal(_centres_in_blocks(world, grid)[grid.occupied], brute)
