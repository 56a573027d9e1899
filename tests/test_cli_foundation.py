"""CLI smoke tests for `world new`, `world show` and `plan`, and their bad-input handling."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from quadnav.cli import main
from quadnav.worlds import World, paper_world


def _png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_world_new_fixed_and_plan_print_the_optimum(tmp_path, capsys):
    world = tmp_path / "w.json"
    assert main(["world", "new", "--kind", "fixed", "-o", str(world)]) == 0
    assert World.from_file(world) == paper_world()
    out = tmp_path / "plan.json"
    assert main(["plan", str(world), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "astar: cost 18.9282 voxels" in printed
    doc = json.loads(out.read_text())
    assert doc["cost_voxels"] == pytest.approx(18.928203)
    assert doc["path"][0] == [-1.5, -1.5, 0.5] and doc["path"][-1] == [2.0, 0.0, 1.5]
    assert _png(out.with_suffix(".png"))


def test_plan_dijkstra_and_default_names(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    paper_world().to_file("paper.json")
    assert main(["plan", "paper.json", "--planner", "dijkstra"]) == 0
    assert "dijkstra: cost 18.9282" in capsys.readouterr().out
    assert (tmp_path / "paper_dijkstra.json").is_file() and _png(tmp_path / "paper_dijkstra.png")


def test_world_new_random_is_seeded(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path in (a, b):
        assert main(["world", "new", "--kind", "random", "--size", "medium", "--seed", "4",
                     "-o", str(path)]) == 0
    assert a.read_text() == b.read_text()
    assert len(World.from_file(a).blocks) == 12


def test_world_show(tmp_path):
    png = tmp_path / "paper.png"
    assert main(["world", "show", "fixed", "-o", str(png), "--inflated"]) == 0
    assert _png(png)


def _write(tmp_path, text, name="bad.json"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _doc(**changes):
    doc = paper_world().to_dict()
    doc.update(changes)
    return json.dumps(doc)


def _unreachable():
    # A full-height wall across the world between start and goal.
    return json.dumps({"bounds": {"extents": [0, 4, 0, 2, 0, 1]},
                       "blocks": [{"extents": [1.9, 2.1, 0, 2, 0, 1], "color": [1, 0, 0]}],
                       "start": [0.5, 1, 0.5], "goal": [3.5, 1, 0.5]})


BAD_INPUTS = [
    ("missing file", lambda d: ["plan", str(d / "nope.json")], "world file not found"),
    ("malformed JSON", lambda d: ["plan", _write(d, "{oops")], "not valid JSON"),
    ("missing key", lambda d: ["plan", _write(d, '{"blocks": []}')], "missing the key 'bounds'"),
    ("no start", lambda d: ["plan", _write(d, '{"bounds": {"extents": [0,1,0,1,0,1]}}')],
     "has no start; give --start X Y Z"),
    ("NaN", lambda d: ["plan", _write(d, _doc(start=[float("nan"), 0, 1]))], "finite"),
    ("goal outside bounds", lambda d: ["plan", "fixed", "--goal", "9", "0", "1"],
     "goal [9.0, 0.0, 1.0] lies outside the bounds"),
    ("start in obstacle", lambda d: ["plan", _write(d, _doc(start=[-1.25, -0.75, 1.0]))],
     "start [-1.25, -0.75, 1.0] m lies inside an obstacle"),
    ("unreachable goal", lambda d: ["plan", _write(d, _unreachable())], "no collision-free path"),
    ("infeasible generator", lambda d: ["world", "new", "--kind", "random", "--blocks", "40",
                                        "-o", str(d / "out.json")], "cannot be placed"),
    ("bad planner", lambda d: ["plan", "fixed", "--planner", "rrt"], "invalid choice: 'rrt'"),
    ("show missing", lambda d: ["world", "show", str(d / "nope.json"), "-o", str(d / "x.png")],
     "world file not found"),
    ("bad number", lambda d: ["world", "new", "--kind", "random", "--margin", "nan",
                              "-o", str(d / "out.json")], "finite number"),
]


@pytest.mark.parametrize(("case", "argv", "message"), BAD_INPUTS, ids=[c[0] for c in BAD_INPUTS])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, case, argv, message):
    args = argv(tmp_path)
    before = set(tmp_path.iterdir())
    code = None
    try:
        code = main(args)
    except SystemExit as exc:  # argparse errors exit directly
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert message in err
    assert set(tmp_path.iterdir()) == before  # nothing written, not even a temporary file


def test_failed_plan_keeps_existing_output(tmp_path):
    out = tmp_path / "plan.json"
    out.write_text("precious")
    assert main(["plan", _write(tmp_path, _unreachable()), "-o", str(out)]) == 2
    assert out.read_text() == "precious"


def test_console_script_runs_as_a_process(tmp_path):
    bad = _write(tmp_path, "[]")
    proc = subprocess.run([sys.executable, "-m", "quadnav.cli", "plan", bad],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (f"quadnav plan: error: {bad!r}: a world must be a JSON "
                                   "object, got list")
    version = subprocess.run([sys.executable, "-m", "quadnav.cli", "--version"],
                             capture_output=True, text=True, check=True)
    assert version.stdout.startswith("quadnav ")


def _console(prelude: str, *words: str) -> subprocess.CompletedProcess[str]:
    """``quadnav WORDS`` through the console entry point ``run``, after ``prelude``."""
    script = ("import sys\n" + prelude + "\nfrom quadnav.cli import run\n"
              "sys.argv = ['quadnav'] + sys.argv[1:]\nrun()\n")
    return subprocess.run([sys.executable, "-c", script, *words], capture_output=True,
                          text=True)


def test_the_console_command_exits_fast_with_its_code_output_and_exit_handlers(tmp_path):
    """``run`` ends the process with ``os._exit`` after the exit handlers and a flush."""
    handler = "import atexit; atexit.register(lambda: print('exit handler ran', flush=True))"
    good = _console(handler, "world", "new", "--kind", "fixed", "-o", str(tmp_path / "w.json"))
    assert good.returncode == 0, good.stderr
    assert good.stdout.startswith("wrote ") and good.stdout.endswith("exit handler ran\n")
    assert (tmp_path / "w.json").is_file()
    bad = _console(handler, "plan", str(tmp_path / "none.json"))
    assert bad.returncode == 2
    assert bad.stderr.startswith("quadnav plan: error: ") and "Traceback" not in bad.stderr
    assert bad.stdout == "exit handler ran\n"


def test_the_console_command_waits_for_a_running_thread_and_its_exit_hooks(tmp_path):
    """A non-daemon thread still running when the command returns (a pool's manager, say)
    gets the interpreter's ordinary shutdown instead of the fast exit."""
    # The thread prints once the main thread has finished (the command returned), so
    # it is still running then, however long the command takes.
    thread = ("import threading, time\n"
              "def wait():\n"
              "    while threading.main_thread().is_alive():\n"
              "        time.sleep(0.01)\n"
              "    print('thread done')\n"
              "threading.Thread(target=wait).start()")
    done = _console(thread, "world", "new", "--kind", "fixed", "-o", str(tmp_path / "w.json"))
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("wrote ") and done.stdout.endswith("thread done\n")
