"""Run a benchmark: one row per (world, method, seed), resumable, in a pool or on Ray.

:func:`run_bench` plans the rows (worlds × methods × seeds, in that order),
keeps those ``OUT/results.csv`` already holds, computes the others one row per
task (a local process pool of ``jobs`` workers, or Ray tasks), and rewrites
``results.csv`` atomically as rows complete (at most once a second, and at the
end), in plan order. The travelled path of each row goes to
``OUT/paths/WORLD/METHOD_sSEED.json`` and every world to ``OUT/worlds/``, so
that the figures can be drawn again from the folder alone.

Rows are deterministic: the same worlds, methods and seeds give the same rows
whatever ``jobs`` and ``engine``, except the wall-clock columns
(:data:`TIMING_COLUMNS`). A rerun into the same folder with other methods or
worlds adds their rows to the file; one with another resolution, margin or
step budget is refused (its rows would not compare).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import math
import re
import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from quadnav import __version__
from quadnav.bench.problem import Episode, Method, Problem
from quadnav.bench.suites import BenchError, BenchWorld
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M
from quadnav.io import atomic_write_text, csv_text, read_json, write_json
from quadnav.processes import pool_tasks, ray_tasks

__all__ = [
    "FLIGHT_COLUMNS",
    "TIMING_COLUMNS",
    "BenchResult",
    "BenchRow",
    "read_rows",
    "rows_csv_text",
    "run_bench",
    "run_row",
]

Engine = Literal["process", "ray"]
WRITE_EVERY_S = 1.0
"""results.csv is rewritten at most this often while rows complete (and at the end)."""


@dataclass(frozen=True)
class BenchRow:
    """One method on one world with one seed.

    ``success``: the goal reached within the step budget; ``success_strict``: and
    with no collision. Costs are travelled lengths in voxels (steps of 1, √2, √3);
    ``cost_ratio = cost / optimal_cost`` on success (NaN otherwise, and 1.0 when
    start and goal share a voxel). ``decision_ms`` is the decision time per step
    (a full-map planner's one search spread over its steps); ``train_s`` the
    learning before the rollout; ``wall_s`` the whole row. The ``flight_*``
    columns (``--fly``) judge the RotorPy flight of a successful row's path; they
    are empty otherwise.
    """

    world: str
    family: str
    method: str
    seed: int
    settings: str
    success: int
    success_strict: int
    collisions: int
    steps: int
    max_steps: int
    cost: float
    optimal_cost: float
    optimal_steps: int
    cost_ratio: float
    decision_ms: float
    train_s: float
    wall_s: float
    failure: str
    flight_success: int | None = None
    flight_collided: int | None = None
    flight_at_goal: int | None = None
    flight_goal_error_m: float | None = None
    flight_min_clearance_m: float | None = None
    flight_time_s: float | None = None

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.world, self.method, self.seed)

    def outcome(self) -> dict[str, Any]:
        """Every column but the wall-clock ones (what a fixed seed reproduces); NaN
        becomes None so that equal outcomes compare equal."""
        return {k: None if isinstance(v, float) and math.isnan(v) else v
                for k, v in dataclasses.asdict(self).items() if k not in TIMING_COLUMNS}


COLUMNS = tuple(f.name for f in dataclasses.fields(BenchRow))
FLIGHT_COLUMNS = tuple(c for c in COLUMNS if c.startswith("flight_"))
BASE_COLUMNS = tuple(c for c in COLUMNS if c not in FLIGHT_COLUMNS)
TIMING_COLUMNS = ("decision_ms", "train_s", "wall_s")
"""Columns that measure wall-clock time; everything else is deterministic."""
_TYPES = {f.name: f.type for f in dataclasses.fields(BenchRow)}


# ---------------------------------------------------------------------- one row
def voxel_length(voxel_path: np.ndarray) -> float:
    """Length of a 26-connected voxel path in voxels, summed per kind of step
    (``n1 + n2·√2 + n3·√3``): equal for every path with the same steps, in any
    order, so an optimal path's ratio to the optimum is exactly 1.

    >>> voxel_length(np.array([[0, 0, 0], [1, 1, 0], [1, 1, 1], [2, 2, 2]])) == 1 + 2**0.5 + 3**0.5
    True
    """
    steps = np.abs(np.diff(np.asarray(voxel_path).reshape(-1, 3), axis=0)).sum(axis=1)
    n1, n2, n3 = (int(np.count_nonzero(steps == k)) for k in (1, 2, 3))
    return n1 + n2 * math.sqrt(2.0) + n3 * math.sqrt(3.0)


_PROBLEMS: dict[tuple[str, float, float, int | None], Problem] = {}
_PROBLEM_CACHE_SIZE = 4


def _problem(world: BenchWorld, resolution: float, margin: float,
             max_steps: int | None) -> Problem:
    # Rows of one world usually follow each other: a worker keeps its last few problems.
    key = (world.name, resolution, margin, max_steps)
    if key not in _PROBLEMS:
        if len(_PROBLEMS) >= _PROBLEM_CACHE_SIZE:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        _PROBLEMS[key] = Problem.from_world(world.world, resolution, margin, max_steps)
    return _PROBLEMS[key]


def run_row(world: BenchWorld, method: Method, seed: int, *, resolution: float = 0.25,
            margin: float = 0.2, max_steps: int | None = None,
            fly: bool = False) -> tuple[BenchRow, np.ndarray]:
    """Run ``method`` once on ``world``: its row and its ``(n, 3)`` metric path, m."""
    problem = _problem(world, resolution, margin, max_steps)
    began = time.perf_counter()
    episode = method.run(problem, seed)
    wall = time.perf_counter() - began
    path = problem.metric_path(episode.voxel_path, episode.reached_goal)
    optimal = problem.optimal
    optimal_cost = math.inf if optimal is None else voxel_length(optimal.voxel_path)
    cost = voxel_length(episode.voxel_path)
    if not episode.reached_goal:
        ratio = math.nan
    else:
        ratio = 1.0 if optimal_cost == 0.0 else cost / optimal_cost
    row = BenchRow(
        world=world.name, family=world.family, method=method.name, seed=seed,
        settings=method.settings(), success=int(episode.reached_goal),
        success_strict=int(episode.reached_goal and episode.collisions == 0),
        collisions=episode.collisions, steps=episode.steps, max_steps=problem.max_steps,
        cost=cost, optimal_cost=optimal_cost,
        optimal_steps=-1 if optimal is None else optimal.num_steps, cost_ratio=ratio,
        decision_ms=1e3 * episode.decision_seconds / max(episode.steps, 1),
        train_s=episode.train_seconds, wall_s=wall,
        failure="" if episode.reached_goal else episode.failure or "budget",
    )
    if fly:
        row = _fly(row, problem, episode, path)
    return row, path


def _fly(row: BenchRow, problem: Problem, episode: Episode, path: np.ndarray) -> BenchRow:
    if not episode.reached_goal:
        return row
    from quadnav.flight import TrajectoryError, fly_path

    try:
        flight = fly_path(problem.world, problem.grid, path)
    except TrajectoryError:
        # No trajectory could be built through the path (RotorPy's solver): not a
        # clean flight, and the other rows still run.
        return dataclasses.replace(row, flight_success=0)
    return dataclasses.replace(
        row, flight_success=int(flight.success), flight_collided=int(flight.collided),
        flight_at_goal=int(flight.at_goal), flight_goal_error_m=flight.goal_error_m,
        flight_min_clearance_m=flight.min_clearance_m, flight_time_s=flight.flight_time_s)


# ---------------------------------------------------------------------- CSV
def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def rows_csv_text(rows: Sequence[BenchRow], fly: bool = False) -> str:
    """``results.csv``: a header and one line per row (NaN and missing cells empty)."""
    columns = COLUMNS if fly else BASE_COLUMNS
    return csv_text(columns, ([_cell(getattr(row, c)) for c in columns] for row in rows))


def _parse(column: str, text: str) -> Any:
    kind = str(_TYPES[column])
    if kind == "str":
        return text
    if text == "":
        return None if "None" in kind else (math.nan if "float" in kind else 0)
    return float(text) if "float" in kind else int(text)


def read_rows(path: str | Path) -> list[BenchRow]:
    """The rows of a ``results.csv`` (missing flight columns read as empty)."""
    source = Path(path)
    with source.open(newline="") as handle:
        reader = csv.DictReader(handle)
        missing = [c for c in BASE_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise BenchError(f"{str(source)!r} is not a bench results.csv: no columns {missing}")
        try:
            return [BenchRow(**{c: _parse(c, line.get(c) or "") for c in COLUMNS})
                    for line in reader]
        except ValueError as exc:
            raise BenchError(f"{str(source)!r}: unreadable row ({exc})") from None


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "-", name)


def _world_folder(world: str) -> Path:
    # A world's name as a relative folder: one level per part of a subfolder world's
    # name (city/03), so that it never shares a folder with a world named city-03.
    return Path(*(_safe(part) for part in world.split("/")))


def path_file(out: Path, key: tuple[str, str, int]) -> Path:
    """Where a row's travelled path is kept."""
    world, method, seed = key
    return out / "paths" / _world_folder(world) / f"{_safe(method)}_s{seed}.json"


def world_file(out: Path, world: str) -> Path:
    """Where a run keeps the world it ran (with the endpoints every method was given)."""
    folder = _world_folder(world)
    return out / "worlds" / folder.parent / f"{folder.name}.json"


# ---------------------------------------------------------------------- engines
_Call = tuple[BenchWorld, Method, int, dict[str, Any]]


def _call(world: BenchWorld, method: Method, seed: int,
          options: dict[str, Any]) -> tuple[BenchRow, np.ndarray]:
    return run_row(world, method, seed, **options)


_Rows = Generator[tuple[int, tuple["BenchRow", np.ndarray]], None, None]


def _serial(calls: list[_Call], jobs: int) -> _Rows:
    for index, call in enumerate(calls):
        yield index, _call(*call)


def _pool(calls: list[_Call], jobs: int) -> _Rows:
    return pool_tasks(_call, calls, jobs)


def _ray(calls: list[_Call], jobs: int) -> _Rows:
    return ray_tasks(_call, calls, jobs)


_ENGINES: dict[str, Callable[[list[_Call], int],
                             _Rows]] = {
    "process": _pool, "ray": _ray}


# ---------------------------------------------------------------------- the benchmark
@dataclass(frozen=True, eq=False)
class BenchResult:
    """What :func:`run_bench` did: every row of ``results.csv`` and how many it computed."""

    output_dir: Path
    rows: tuple[BenchRow, ...]
    computed: int
    kept: int
    worlds: tuple[BenchWorld, ...]


def _check_settings(out: Path, settings: dict[str, Any]) -> None:
    record = out / "bench.json"
    if record.is_file():
        before = read_json(record)
        changed = {k: (before.get(k), v) for k, v in settings.items() if before.get(k) != v}
        if changed:
            details = ", ".join(f"{k} {a!r} -> {b!r}" for k, (a, b) in changed.items())
            raise BenchError(f"{str(out)!r} holds a benchmark with other settings ({details}); "
                             "use another --output-dir")
    write_json(record, {**settings, "quadnav_version": __version__})


def run_bench(
    worlds: Sequence[BenchWorld],
    methods: Sequence[Method],
    output_dir: str | Path,
    *,
    seeds: int = 1,
    jobs: int = 1,
    engine: Engine = "process",
    resolution: float = PAPER_RESOLUTION_M,
    margin: float = PAPER_MARGIN_M,
    max_steps: int | None = None,
    fly: bool = False,
    progress: bool = False,
) -> BenchResult:
    """Run every method on every world with seeds ``0 .. seeds-1`` into ``output_dir``.

    Parameters
    ----------
    worlds
        The worlds (:func:`~quadnav.bench.suites.parse_worlds`).
    methods
        The methods (:func:`~quadnav.bench.methods.make_method`); names must differ.
    output_dir
        ``results.csv``, ``bench.json`` (the settings), ``paths/``, ``worlds/``;
        rows already in ``results.csv`` are kept, not recomputed.
    seeds
        Seeds per (world, method).
    jobs, engine
        ``jobs`` rows at once, in a local process pool (``"process"``; 1: in this
        process) or as Ray tasks (``"ray"``: a local cluster of ``jobs`` CPUs, or
        the one ``RAY_ADDRESS`` names).
    resolution, margin
        Voxel size and obstacle inflation, m, for every method.
    max_steps
        The step budget of every row (default: ``max(500, 10 × optimal steps)``).
    fly
        Fly every successful path through RotorPy and add the ``flight_*`` columns.
    progress
        A progress bar over rows on stderr.
    """
    from tqdm import tqdm

    if seeds < 1 or jobs < 1:
        raise BenchError(f"seeds and jobs must be integers >= 1, got {seeds} and {jobs}")
    if engine not in _ENGINES:
        raise BenchError(f"unknown engine {engine!r}; expected one of {sorted(_ENGINES)}")
    if max_steps is not None and max_steps < 1:
        raise BenchError(f"max_steps must be an integer >= 1, got {max_steps}")
    names = [m.name for m in methods]
    if not methods or len(set(names)) < len(names):
        raise BenchError(f"methods must be one or more distinct names, got {names}")
    if not worlds:
        raise BenchError("no worlds to benchmark")
    out = Path(output_dir)
    _check_settings(out, {"resolution_m": resolution, "margin_m": margin,
                          "max_steps": max_steps})
    results_file = out / "results.csv"
    earlier = read_rows(results_file) if results_file.is_file() else []
    done = {r.key: r for r in earlier}
    plan = [(w, m, s) for w in worlds for m in methods for s in range(seeds)]
    planned = {(w.name, m.name, s) for w, m, s in plan}
    others = [r for r in earlier if r.key not in planned]
    options = {"resolution": resolution, "margin": margin, "max_steps": max_steps, "fly": fly}
    todo = [(w, m, s, options) for w, m, s in plan if (w.name, m.name, s) not in done]
    for w in worlds:
        kept = world_file(out, w.name)
        if not kept.is_file():
            w.world.to_file(kept)
    fly_columns = fly or any(r.flight_success is not None for r in earlier)

    def ordered() -> list[BenchRow]:
        return others + [done[k] for k in ((w.name, m.name, s) for w, m, s in plan) if k in done]

    def save() -> None:
        atomic_write_text(results_file, rows_csv_text(ordered(), fly_columns))

    run = _serial if jobs == 1 and engine == "process" else _ENGINES[engine]
    bar = tqdm(total=len(plan), initial=len(plan) - len(todo), desc="bench", unit="row",
               disable=not progress)
    last_write = time.monotonic()
    try:
        # closing(): an interrupt in this loop's body stops the workers now, not when
        # the suspended generator is collected (after the exception has gone by)
        with contextlib.closing(run(todo, jobs)) as rows:
            for index, (row, path) in rows:
                done[row.key] = row
                write_json(path_file(out, row.key), {"world": row.world, "method": row.method,
                                                     "seed": row.seed, "path": path.tolist()})
                bar.update(1)
                bar.set_postfix_str(f"{todo[index][0].name} {row.method}", refresh=False)
                if time.monotonic() - last_write >= WRITE_EVERY_S:
                    save()
                    last_write = time.monotonic()
    finally:
        bar.close()
        save()
    return BenchResult(out, tuple(ordered()), len(todo), len(plan) - len(todo), tuple(worlds))
