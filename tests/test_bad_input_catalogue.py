"""The bad-input catalogue: what a hostile new user types, and the one line they get back.

One table row per bad input over every command (world, plan, train, reproduce,
fly, bench, navigate, generalist) and the environment API. Each CLI row runs
``quadnav.cli.main`` in-process in an empty folder and asserts the exit code
(2: bad input), a one-line message naming the problem, no traceback, and no file
left behind. The size rows are run once more in a subprocess under a 3 GB
address-space limit (``resource.setrlimit``): the refusal comes before any
large allocation, while the same command with its limits lifted runs out of
memory under that limit.
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium
import numpy as np
import pytest

from quadnav.cli import main
from quadnav.errors import QuadnavError


@dataclass(frozen=True)
class Case:
    """One bad input: the arguments ({d} is the folder of prepared inputs), a regex
    the error line must match, and the exit code."""

    argv: tuple[str, ...]
    message: str
    code: int = 2

    @property
    def id(self) -> str:
        return " ".join(a if a else "''" for a in self.argv)[:80]


def C(*argv: str, message: str, code: int = 2) -> Case:
    return Case(tuple(argv), message, code)


PLAN = ("plan", "fixed")
FLY = ("fly", "fixed", "--planner", "astar", "--no-progress")
BENCH = ("bench", "--worlds", "random:paper:2", "--output-dir", "b")
TRAIN = ("train", "--episodes", "1", "--no-progress")

CASES: list[Case] = [
    # ---------------------------------------------------------------- world new
    C("world", "new", "--seed", "-1", "-o", "w.json", message=r"--seed: expected an integer >= 0"),
    C("world", "new", "-o", "", message=r"-o/--output '': expected a file name"),
    C("world", "new", "-o", "DIR", message=r"'DIR' is a folder"),
    C("world", "new", "-o", "afile/w.json", message=r"'afile' is not a folder"),
    C("world", "new", "--kind", "nope", "-o", "w.json", message=r"invalid choice: 'nope'"),
    C("world", "new", "--kind", "random", "--size", "huge", "-o", "w.json",
      message=r"world size must be one of"),
    C("world", "new", "--kind", "random", "--size", "0x4x2", "-o", "w.json",
      message=r"each side must be above 0"),
    C("world", "new", "--size", "12x8x3", "-o", "w.json", message=r"not to --kind fixed"),
    C("world", "new", "--blocks", "3", "-o", "w.json", message=r"--blocks apply to --kind random"),
    C("world", "new", "--kind", "random", "--blocks", "100000", "-o", "w.json",
      message=r"100000 blocks cannot be placed"),
    C("world", "new", "--max-tries", "0", "-o", "w.json", message=r"expected an integer >= 1"),
    C("world", "new", "--kind", "random", "--size", "100x100x100", "-o", "w.json",
      message=r"64,000,000 voxels .*; use a smaller --size or raise --max-voxels"),
    C("world", "new", "-o", "/proc/quadnav-test.json",  # unwritable: the target is named
      message=r"No such file or directory: '/proc/quadnav-test.json'$"),
    C("world", "new", "--kind", "random", "--block-width", "nan", "-o", "w.json",
      message=r"expected a finite number"),
    # --------------------------------------------------------------- world show
    C("world", "show", "fixed", "-o", "a.xyz", message=r"'a.xyz': expected a file ending in"),
    C("world", "show", "fixed", "-o", "DIR", message=r"'DIR' is a folder"),
    C("world", "show", "fixed", "-o", "", message=r"'': expected a file name"),
    C("world", "show", "missing.json", message=r"world file not found: 'missing.json'"),
    C("world", "show", "{d}/huge.json", "-o", "x.png", message=r"integer of 401 digits"),
    C("world", "show", "{d}/deep.json", "-o", "x.png", message=r"nested too deeply"),
    C("world", "show", "{d}/notjson.json", "-o", "x.png", message=r"is not valid JSON"),
    C("world", "show", "{d}/binary.json", "-o", "x.png", message=r"not a UTF-8 text file"),
    C("world", "show", "{d}/list.json", "-o", "x.png", message=r"must be a JSON object"),
    C("world", "show", "{d}/many.json", "-o", "x.png", message=r"100,000 blocks.*--max-blocks"),
    C("world", "show", "fixed", "--inflated", "--resolution", "0.002", "-o", "x.png",
      message=r"5,000,000,000 voxels.*--max-voxels"),
    C("world", "show", "fixed", "--inflated", "--resolution", "-1", "-o", "x.png",
      message=r"resolution must be a positive number"),
    C("world", "show", "fixed", "--resolution", "inf", message=r"expected a finite number"),
    # --------------------------------------------------------------------- plan
    C(*PLAN, "--resolution", "0.002", message=r"--max-voxels 30,000,000"),
    C(*PLAN, "--resolution", "1e-300", message=r"more than 10\^15 voxels"),
    C(*PLAN, "--planner", "dstar-lite", "--resolution", "0.02", "--max-memory-gb", "0.1",
      message=r"would need about .* GB, more than --max-memory-gb 0.1"),
    C(*PLAN, "--max-voxels", "0", message=r"--max-voxels: expected an integer >= 1"),
    C(*PLAN, "--max-memory-gb", "-1", message=r"expected a number > 0"),
    C(*PLAN, "-o", "", message=r"'': expected a file name"),
    C(*PLAN, "-o", "a.png", message=r"expected the path JSON's name"),
    C(*PLAN, "-o", "DIR", message=r"'DIR' is a folder"),
    C(*PLAN, "-o", "/proc/quadnav-test.json", message=r"No such file or directory: "
      r"'/proc/quadnav-test.json'$"),
    C(*PLAN, "--start", "100", "100", "100", message=r"start \[100.0, 100.0, 100.0\] lies outside"),
    C(*PLAN, "--start", "1", "nan", "1", message=r"expected a finite number"),
    C(*PLAN, "--margin", "-1", message=r"margin must be a non-negative number"),
    C(*PLAN, "--planner", "nope", message=r"invalid choice: 'nope'"),
    C(*PLAN, "--sensor-range", "0", message=r"expected an integer >= 1"),
    C("plan", "{d}/nostart.json", message=r"has no start; give --start X Y Z"),
    C("plan", "{d}/huge.json", message=r"integer of 401 digits"),
    # -------------------------------------------------------------------- train
    C(*TRAIN, "--ray-range", "300", message=r"ray_range must be an integer in 1..255, got 300"),
    C(*TRAIN, "--resolution", "0.002", message=r"5,000,000,000 voxels.*--max-voxels"),
    C(*TRAIN, "--resolution", "0.02", message=r"learner's grid, tables.*--max-memory-gb 3"),
    C(*TRAIN, "--max-epochs", "10000000000", message=r"fit of up to 10,000,000,000 epochs"),
    C(*TRAIN, "--max-epochs", "1e10", message=r"invalid int value: '1e10'"),
    C(*TRAIN, "--hidden-units", "1000000", message=r"Q-network of 1,000,000 hidden units"),
    C(*TRAIN, "--seed", "-1", message=r"expected an integer >= 0"),
    C(*TRAIN, "--world", "missing.json", message=r"world file not found"),
    C(*TRAIN, "--world", "{d}/deep.json", message=r"nested too deeply"),
    C(*TRAIN, "--rho", "nan", message=r"--rho: expected a finite number"),
    C(*TRAIN, "--learning-rate", "-1", message=r"learning_rate must be a positive number"),
    C(*TRAIN, "--episodes", "0", message=r"episodes must be an integer >= 1"),
    C(*TRAIN, "--epsilon-start", "2", message=r"epsilon_start must lie in \[0, 1\]"),
    C(*TRAIN, "--output-dir", "", message=r"--output-dir '': expected a folder name"),
    C(*TRAIN, "--output-dir", "afile", message=r"'afile' is not a folder"),
    C(*TRAIN, "--resume", "--overwrite", message=r"not allowed with argument"),
    C(*TRAIN, "--preset", "nope", message=r"invalid choice: 'nope'"),
    C("train", "--learning-rate", "1e308", "--episodes", "5", "--no-progress",
      message=r"the fit diverged in episode \d+ \(loss nan\); nothing was written", code=1),
    # ---------------------------------------------------------------- reproduce
    C("reproduce", "--ray-range", "300", message=r"ray_range must be an integer in 1..255"),
    C("reproduce", "--resolution", "0.002", message=r"--max-voxels"),
    C("reproduce", "--hidden-units", "1000000", message=r"Q-network of 1,000,000 hidden units"),
    C("reproduce", "--seeds", "0", message=r"expected an integer >= 1"),
    C("reproduce", "--jobs", "0", message=r"expected an integer >= 1"),
    C("reproduce", "--engine", "nope", message=r"invalid choice: 'nope'"),
    C("reproduce", "--output-dir", "", message=r"--output-dir '': expected a folder name"),
    C("reproduce", "--resolution", "0.025", "--jobs", "2", message=r"for 2 runs at once"),
    # ---------------------------------------------------------------------- fly
    C(*FLY, "--max-acceleration-m-s2", "1e-9", message=r"simulation steps.*--max-sim-steps"),
    C(*FLY, "--max-jerk-m-s3", "1e-12", message=r"simulation steps.*--max-jerk-m-s3"),
    C(*FLY, "--max-jerk-m-s3", "0", message=r"max_jerk_m_s3 must be a positive number"),
    C(*FLY, "--sim-rate-hz", "1e6", message=r"at 1e\+06 Hz.*--max-sim-steps 1,000,000"),
    C(*FLY, "--sim-rate-hz", "0", message=r"sim_rate_hz must be a positive number"),
    C(*FLY, "--speed", "0", message=r"speed_m_s must be a positive number"),
    C(*FLY, "--speed", "1e9", message=r"min-snap solver failed at 1e\+09 m/s"),
    C(*FLY, "--settle-time-s", "1e9", message=r"--max-sim-steps"),
    C(*FLY, "--resolution", "0.002", message=r"--max-voxels"),
    C(*FLY, "--output-dir", "", message=r"--output-dir '': expected a folder name"),
    C(*FLY, "--output-dir", "afile", message=r"'afile' is not a folder"),
    C(*FLY, "--max-frames", "1", message=r"--max-frames must be in 2..10000, got 1"),
    C(*FLY, "--video", "--max-frames", "1000000000", message=r"--max-frames must be in 2..10000"),
    C(*FLY, "--gif", "--fps", "1e9", message=r"--fps must be in \(0, 240\]"),
    C(*FLY, "--wind", "gale", message=r"unknown wind 'gale'"),
    C(*FLY, "--vehicle", "nope", message=r"unknown vehicle 'nope'"),
    C("fly", "fixed", "--path", "{d}/notjson.json", message=r"is not valid JSON"),
    C("fly", "fixed", "--run", "missingdir", message=r"no best_path.json in run folder"),
    C("fly", "fixed", message=r"one of the arguments --path --planner --run is required"),
    # -------------------------------------------------------------------- bench
    C(*BENCH, "--resolution", "0.001", message=r"world 'random-paper-0-0': .*--max-voxels"),
    C("bench", "--worlds", "random:paper:2", "--output-dir", "",
      message=r"--output-dir '': expected a folder name"),
    C("bench", "--worlds", "nope", "--output-dir", "b",
      message=r"neither a directory, a world file nor a suite"),
    C("bench", "--worlds", "random:paper:0", "--output-dir", "b",
      message=r"N must be an integer >= 1"),
    C(*BENCH, "--methods", "nope", message=r"unknown method 'nope'"),
    C(*BENCH, "--methods", ",", message=r"names no method"),
    C(*BENCH, "--seeds", "0", message=r"expected an integer >= 1"),
    # --------------------------------------------------- navigate, generalist, top
    C("navigate", "fixed", "-o", "", message=r"'': expected a file name"),
    C("navigate", "fixed", "--resolution", "0.002", message=r"--max-voxels"),
    C("navigate", "fixed", "--agent", "missing.pt", message=r"no generalist weights"),
    C("navigate", "fixed", "--agent", "{d}/onset.pt",
      message=r"onset.pt: decision setting gain_onset = -0.2; expected a finite number >= 0"),
    C("navigate", "fixed", "--agent", "{d}/flag.pt",
      message=r"flag.pt: decision setting edge_inference = 'yes'; expected true or false"),
    C("navigate", "fixed", "--agent", "{d}/penalty.pt",
      message=r"penalty.pt: decision setting unknown_penalty = inf; expected a finite "
              r"number >= 0"),
    C("navigate", "fixed", "--agent", "{d}/huge_penalty.pt",
      message=r"huge_penalty.pt: decision setting unknown_penalty = 1e\+300; expected at "
              r"most 1000"),
    C("navigate", "fixed", "--agent", "{d}/radius.pt",
      message=r"radius.pt: decision setting penalty_radius = 2.5; expected an integer from 1 "
              r"to 8"),
    C("navigate", "fixed", "--agent", "{d}/loop.pt",
      message=r"loop.pt: decision setting loop_visits = 17; expected an integer from 0 to 16"),
    C("generalist", "train", "--output-dir", "", message=r"--output-dir '': expected a folder"),
    C("generalist", "train", "--output-dir", "afile", message=r"'afile' is not a folder"),
    C("generalist", "train", "--output-dir", "g", "--hidden", "1000000",
      message=r"a network of 1,000,000 hidden units"),
    C("generalist", "train", "--output-dir", "g", "--num-envs", "1000000000",
      message=r"1,000,000,000 envs would need"),
    C("generalist", "train", "--output-dir", "g", "--pool-size", "10000000",
      message=r"a pool of 10,000,000 worlds"),
    C("generalist", "train", "--output-dir", "g", "--sizes", "100x100x100",
      message=r"64,000,000 voxels .*use smaller --sizes or raise --max-voxels"),
    C("nope", message=r"invalid choice: 'nope'"),
    C(message=r"the following arguments are required: COMMAND"),
]


def _world(blocks: list[dict] | None = None, **extra: object) -> dict:
    return {"bounds": {"extents": [0, 5, 0, 4, 0, 2]}, "blocks": blocks or [], **extra}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """Bad input files, outside the folder each case runs in."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "huge.json").write_text(
        '{"bounds": {"extents": [0, 1' + "0" * 400 + ', 0, 4, 0, 2]}, "blocks": [], '
        '"start": [1, 1, 1], "goal": [4, 3, 1]}')
    (d / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (d / "notjson.json").write_text('{"bounds": ')
    (d / "binary.json").write_bytes(b"\xff\xfe\x00")
    (d / "list.json").write_text("[1, 2, 3]")
    (d / "nostart.json").write_text(json.dumps(_world(goal=[4, 3, 1])))
    rng = np.random.default_rng(0)
    lo = rng.uniform(0, 99, (100_000, 3)).round(3)
    blocks = [{"extents": [a, a + 0.1, b, b + 0.1, c, c + 0.1]} for a, b, c in lo.tolist()]
    many = {"bounds": {"extents": [0, 100, 0, 100, 0, 100]}, "blocks": blocks}
    (d / "many.json").write_text(json.dumps(many))
    import torch

    from quadnav.agents.generalist import DEFAULT_WEIGHTS
    shipped = torch.load(DEFAULT_WEIGHTS, weights_only=True)
    for name, key, value in (("onset.pt", "gain_onset", -0.2),
                             ("flag.pt", "edge_inference", "yes"),
                             ("penalty.pt", "unknown_penalty", float("inf")),
                             ("huge_penalty.pt", "unknown_penalty", 1e300),
                             ("radius.pt", "penalty_radius", 2.5),
                             ("loop.pt", "loop_visits", 17)):
        settings = {**json.loads(shipped["settings_json"]), key: value}
        torch.save({**shipped, "settings_json": json.dumps(settings)}, d / name)
    return d


def _prepare(folder: Path) -> set[str]:
    """The folder a case runs in: an empty folder ``DIR`` and a plain file ``afile``;
    returns its files (empty folders do not count as output)."""
    (folder / "DIR").mkdir()
    (folder / "afile").write_text("not a folder")
    return {"afile"}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_cli_bad_input(case, inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    before = _prepare(tmp_path)
    argv = [a.replace("{d}", str(inputs)) for a in case.argv]
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse
        code = exit_.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == case.code, captured.err
    assert "Traceback" not in captured.err + captured.out
    # argparse prints its usage above the error; nothing else may be there
    messages = [line for line in lines if not line.startswith(("usage:", " "))]
    assert len(messages) == 1, captured.err
    assert messages[0].startswith("quadnav")
    assert (": error: " in messages[0]) == (case.code == 2), messages[0]
    assert re.search(case.message, messages[0]), messages[0]
    after = {str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")
             if p.is_file() or any(p.iterdir())}
    assert after == before, f"left behind: {sorted(after - before)}"


def test_the_catalogue_is_large_and_covers_every_command():
    assert len(CASES) + len(ENV_CASES) >= 60
    commands = {c.argv[0] for c in CASES if c.argv}
    assert commands >= {"world", "plan", "train", "reproduce", "fly", "bench", "navigate",
                        "generalist"}


def test_rerunning_train_into_a_complete_run_is_refused_and_keeps_it(tmp_path, monkeypatch,
                                                                     capsys):
    monkeypatch.chdir(tmp_path)
    args = ["train", "--episodes", "1", "--max-steps", "5", "--max-epochs", "2",
            "--no-progress", "--output-dir", "runs"]
    assert main(args) == 0
    folder = next((tmp_path / "runs").iterdir())
    files = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    capsys.readouterr()
    assert main([*args, "--seed", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "holds a complete run; --overwrite replaces it" in err
    assert {p.name: p.stat().st_mtime_ns for p in folder.iterdir()} == files
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [folder.name]


def test_plan_publishes_nothing_when_the_json_fails(tmp_path, monkeypatch, capsys):
    # The path JSON fails after the PNG was drawn: neither is published.
    import quadnav.cli.plan as plan_cli

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device", str(args[0]))

    monkeypatch.setattr(plan_cli, "write_path_document", fail)
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "fixed", "-o", "out/p.json"]) == 2
    err = capsys.readouterr().err
    assert "No space left on device: 'out/p.json'" in err  # the target, not a temporary
    assert not list((tmp_path / "out").iterdir())


def test_fly_publishes_nothing_when_flight_json_fails(tmp_path, monkeypatch, capsys):
    import quadnav.cli.fly as fly_cli

    real = fly_cli.write_json

    def fail(path, data):
        if Path(path).name == "flight.json":
            raise OSError(28, "No space left on device", str(path))
        real(path, data)

    monkeypatch.setattr(fly_cli, "write_json", fail)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "flight"
    assert main(["fly", "fixed", "--planner", "astar", "--no-progress", "--output-dir",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert f"No space left on device: '{out / 'flight.json'}'" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ------------------------------------------------------------------- env API
def _env():
    from quadnav.envs import QuadnavEnv

    return QuadnavEnv()


def _vector():
    from quadnav.envs import QuadnavVectorEnv

    return QuadnavVectorEnv(num_envs=2)


def _reset(env):
    env.reset(seed=0)
    return env


def _after_collision():
    env = _reset(_env())
    # Action 6 collides at the paper map's start (its mask bit is 0).
    _, _, terminated, _, info = env.step(6)
    assert terminated and info.get("collided", True)
    return env


def _make(**kwargs):
    return lambda: gymnasium.make("quadnav/PaperMap-v0", **kwargs).unwrapped


ENV_CASES = [
    ("step before reset", lambda: _env().step(0), gymnasium.error.ResetNeeded, "reset"),
    ("vector step before reset", lambda: _vector().step(np.zeros(2, int)),
     gymnasium.error.ResetNeeded, "reset"),
    ("step(3.7)", lambda: _reset(_env()).step(3.7), QuadnavError, "3.7"),
    ("step('22')", lambda: _reset(_env()).step("22"), QuadnavError, "'22'"),
    ("step(True)", lambda: _reset(_env()).step(True), QuadnavError, "True"),
    ("step(27)", lambda: _reset(_env()).step(27), QuadnavError, "27"),
    ("step(-1)", lambda: _reset(_env()).step(-1), QuadnavError, "-1"),
    ("step(None)", lambda: _reset(_env()).step(None), QuadnavError, "None"),
    ("step after a terminating collision", lambda: _after_collision().step(0),
     QuadnavError, "reset"),
    ("vector step floats", lambda: _reset(_vector()).step(np.array([3.7, 1.0])),
     QuadnavError, "float64"),
    ("vector step bools", lambda: _reset(_vector()).step(np.array([True, False])),
     QuadnavError, "bool"),
    ("vector step strings", lambda: _reset(_vector()).step(np.array(["22", "1"])),
     QuadnavError, "2 integers"),
    ("vector step out of range", lambda: _reset(_vector()).step(np.array([27, 0])),
     QuadnavError, "0..26"),
    ("vector step wrong shape", lambda: _reset(_vector()).step(np.array([0])),
     QuadnavError, "shape"),
    ("env rho=nan", lambda: _make(rho=float("nan"))(), QuadnavError, "rho"),
    ("vector rho=nan", lambda: __import__("quadnav.envs", fromlist=["x"]).QuadnavVectorEnv(
        num_envs=2, rho=float("nan")), QuadnavError, "rho"),
    ("env observation='nope'", lambda: _make(observation="nope")(), QuadnavError, "nope"),
    ("env collision='nope'", lambda: _make(collision="nope")(), QuadnavError, "nope"),
    ("NavigationSettings rho=nan", lambda: __import__(
        "quadnav.navigation", fromlist=["x"]).NavigationSettings(rho=float("nan")),
     QuadnavError, "rho"),
]


@pytest.mark.parametrize(("name", "call", "error", "named"), ENV_CASES,
                         ids=[c[0] for c in ENV_CASES])
def test_env_misuse(name, call, error, named):
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    assert "\n" not in message and named in message


# ----------------------------------------------- size cases under a memory limit
MEMORY_LIMIT_BYTES = 3 * 2**30

SIZE_CASES = [
    ("train", "--resolution", "0.002", "--episodes", "1"),
    ("train", "--max-epochs", "10000000000", "--episodes", "1"),
    ("train", "--hidden-units", "1000000", "--episodes", "1", "--backend", "torch"),
    ("world", "show", "fixed", "--inflated", "--resolution", "0.002"),
    ("plan", "fixed", "--resolution", "0.002"),
]


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


def _run_limited(argv: tuple[str, ...], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "quadnav", *argv], cwd=cwd, env=env,
                          preexec_fn=_limited, capture_output=True, text=True, timeout=120)


@pytest.mark.slow
@pytest.mark.parametrize("argv", SIZE_CASES, ids=[" ".join(a) for a in SIZE_CASES])
def test_size_cases_are_refused_before_allocating(argv, tmp_path):
    done = _run_limited(argv, tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and ("--max-voxels" in lines[0] or "--max-memory-gb" in lines[0])
    assert "Traceback" not in done.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_memory_limit_bites_without_the_guard(tmp_path):
    # The control: with the limits lifted the same request exhausts the 3 GB.
    done = _run_limited(("plan", "fixed", "--resolution", "0.002", "--max-voxels",
                         "100000000000", "--max-memory-gb", "1000"), tmp_path)
    assert done.returncode == 2 and "out of memory" in done.stderr, done.stderr
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------- interrupts
@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_an_interrupt_stops_reproduce_jobs_2_at_once(tmp_path, signum):
    # 6 runs on 2 workers: once two are running, the signal must stop them and
    # the 4 queued ones must never start.
    out = tmp_path / "rp"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    process = subprocess.Popen(
        [sys.executable, "-m", "quadnav", "reproduce", "--jobs", "2", "--seeds", "3",
         "--output-dir", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        # A shell starts background jobs (CI here) with SIGINT ignored, and Python
        # then keeps ignoring it: give the command the disposition a terminal gives.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (
                out.is_dir() and len(list(out.glob("*.partial"))) >= 2):
            time.sleep(0.1)
        assert len(list(out.glob("*.partial"))) >= 2, "the runs never started"
        sent = time.monotonic()
        process.send_signal(signum)
        _, err = process.communicate(timeout=30)
        stopped_s = time.monotonic() - sent
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "quadnav reproduce: interrupted", err
    assert "Traceback" not in err and "leaked" not in err
    assert stopped_s < 10
    runs = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert len(runs) == 2 and all(r.endswith(".partial") for r in runs), runs


def test_rerunning_train_never_deletes_an_interrupted_run(tmp_path, monkeypatch, capsys):
    # The .partial folder the Ctrl-C message points to survives a plain rerun.
    monkeypatch.chdir(tmp_path)
    partial = tmp_path / "runs" / "standard-paper-seed0.partial"
    partial.mkdir(parents=True)
    (partial / "episodes.csv").write_text("episode\n0\n")
    assert main(["train", "--episodes", "1", "--no-progress", "--output-dir", "runs"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "holds an interrupted run; --resume" in err
    assert (partial / "episodes.csv").read_text() == "episode\n0\n"
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [partial.name]
