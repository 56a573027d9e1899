"""The paper's experiment: both approaches over several seeds, compared side by side.

For seeds ``0 .. K-1`` both the standard and the persistent approach train on
the same world (the paper map by default), each into its own run folder. Then
the figures put the approaches side by side (mean and spread across seeds) and
a summary table reports, per approach, mean ± standard deviation over seeds of:

- the first successful episode (episode numbers as in ``episodes.csv``; seeds
  that never reached the goal are left out and counted),
- the success rate over the last 20 episodes,
- the best path's cost ÷ the A* optimal cost between the same voxels,
- the wall time of the training loop.

Each run trains on one torch thread, whether the runs go one after another, in
a process pool (``jobs``) or on a Ray cluster (``engine="ray"``, for large
sweeps; the optional ``ray`` extra), so the results depend on neither.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from quadnav.errors import QuadnavError
from quadnav.experiments import figures
from quadnav.experiments.metrics import mean_std
from quadnav.experiments.records import best_path_document
from quadnav.experiments.runs import RunResult, make_task, prepare_run, run_name, train_run
from quadnav.io import atomic_write_text, csv_text
from quadnav.planners import PlanResult, astar
from quadnav.processes import one_thread
from quadnav.worlds import World

if TYPE_CHECKING:
    from quadnav.agents import LearnerSettings
    from quadnav.grid import VoxelGrid

__all__ = [
    "APPROACHES",
    "ApproachSummary",
    "Reproduction",
    "reproduce",
    "runs_csv_text",
    "summarize",
    "summary_csv_text",
    "summary_markdown",
]

APPROACHES: tuple[Literal["standard"], Literal["persistent"]] = ("standard", "persistent")
LAST_EPISODES = 20
"""Success is scored over this many final episodes (the paper's 80 % criterion)."""


@dataclass(frozen=True)
class ApproachSummary:
    """Mean ± std over seeds of one approach's scores (NaN when no seed has the score)."""

    approach: str
    preset: str
    seeds: int
    episodes: int
    first_success_mean: float
    first_success_std: float
    seeds_with_success: int
    success_last_mean: float
    success_last_std: float
    cost_ratio_mean: float
    cost_ratio_std: float
    wall_time_s_mean: float
    wall_time_s_std: float


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Everything :func:`reproduce` produced: the runs, the A* reference and the summary."""

    output_dir: Path
    world: World
    runs: dict[str, tuple[RunResult, ...]]
    optimal: PlanResult
    summaries: tuple[ApproachSummary, ...]


def summarize(approach: str, runs: Sequence[RunResult], preset: str = "paper") -> ApproachSummary:
    """Mean ± std of the scores of ``runs`` (all of one approach and preset)."""
    first = mean_std(r.first_success for r in runs)
    last = mean_std(r.success_last(LAST_EPISODES) for r in runs)
    ratio = mean_std(r.cost_ratio for r in runs)
    wall = mean_std(r.wall_time_s for r in runs)
    return ApproachSummary(
        approach, preset, len(runs), max((len(r.records) for r in runs), default=0),
        first[0], first[1], first[2], last[0], last[1], ratio[0], ratio[1], wall[0], wall[1],
    )


def _fmt(mean: float, std: float, digits: int, scale: float = 1.0, unit: str = "") -> str:
    if not math.isfinite(mean):
        return "n/a"
    return f"{mean * scale:.{digits}f} ± {std * scale:.{digits}f}{unit}"


def summary_markdown(summaries: Sequence[ApproachSummary], optimal_cost: float) -> str:
    """The summary table in Markdown, with a note on how each column is measured."""
    lines = [
        "| approach | preset | seeds | first successful episode | success, last 20 episodes "
        "| best path ÷ A* optimal | wall time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        first = _fmt(s.first_success_mean, s.first_success_std, 1)
        if s.seeds_with_success < s.seeds:
            first += f" ({s.seeds_with_success}/{s.seeds} seeds)"
        lines.append(
            f"| {s.approach} | {s.preset} | {s.seeds} | {first} "
            f"| {_fmt(s.success_last_mean, s.success_last_std, 0, 100.0, ' %')} "
            f"| {_fmt(s.cost_ratio_mean, s.cost_ratio_std, 3)} "
            f"| {_fmt(s.wall_time_s_mean, s.wall_time_s_std, 1)} |"
        )
    episodes = max((s.episodes for s in summaries), default=0)
    lines += [
        "",
        f"Mean ± standard deviation over seeds; {episodes} episodes per run. "
        f"A* optimal cost {optimal_cost:.2f} voxels between the same start and goal voxels. "
        "Episodes are numbered as in episodes.csv; wall time is the training loop only.",
    ]
    return "\n".join(lines) + "\n"


def summary_csv_text(summaries: Sequence[ApproachSummary]) -> str:
    """The summary table as CSV, one row per approach."""
    names = [f.name for f in dataclasses.fields(ApproachSummary)]
    return csv_text(names, ([getattr(s, name) for name in names] for s in summaries))


def runs_csv_text(runs: Sequence[RunResult]) -> str:
    """One row per run: the per-seed scores the summary averages."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["approach", "seed", "episodes", "successes", "first_success",
                     "success_last_20", "best_cost_voxels", "optimal_cost_voxels",
                     "cost_ratio", "epochs", "wall_time_s", "folder"])
    for r in runs:
        writer.writerow([r.approach, r.seed, len(r.records), sum(r.reached),
                         "" if r.first_success is None else r.first_success,
                         r.success_last(LAST_EPISODES), r.best_cost, r.optimal_cost,
                         r.cost_ratio, len(r.epoch_losses), r.wall_time_s, r.folder.name])
    return buffer.getvalue()


def _run_one(world: World, settings: LearnerSettings, seed: int, output_dir: Path,
             progress: bool, preset: str, resume: bool = False,
             overwrite: bool = False) -> RunResult:
    import torch

    with one_thread(torch.get_num_threads, torch.set_num_threads):
        return train_run(world, settings, seed, output_dir, progress=progress, preset=preset,
                         resume=resume, overwrite=overwrite)


def reproduce(
    seeds: int,
    settings: LearnerSettings | Mapping[str, LearnerSettings],
    output_dir: str | Path,
    *,
    world: World | None = None,
    jobs: int = 1,
    progress: bool = False,
    preset: str | Mapping[str, str] = "paper",
    engine: Literal["process", "ray"] = "process",
    resume: bool = False,
    overwrite: bool = False,
) -> Reproduction:
    """Train both approaches for seeds ``0 .. seeds-1``; write figures and the summary.

    Parameters
    ----------
    seeds
        Number of seeds K (seeds 0 .. K-1).
    settings
        Learner settings of every run, or per approach (``{"standard": ...,
        "persistent": ...}``); ``approach`` is set per run.
    output_dir
        Folder of the run folders, figures (``loss.png``, ``success.png``,
        ``best_paths.png``, ``overview.png``) and tables (``summary.csv``,
        ``summary.md``, ``runs.csv``).
    world
        The world (default: the paper map).
    jobs
        Runs trained at once (1 with the process engine: one after another).
    engine
        ``"process"``: a local process pool of ``jobs`` workers. ``"ray"``: Ray
        tasks of one CPU each, on the cluster ``ray.init()`` finds (``RAY_ADDRESS``)
        or on a local one of ``jobs`` CPUs, which is shut down afterwards.
    progress
        Progress bars on stderr.
    preset
        Name of the preset ``settings`` started from, or per approach
        (recorded in each run and in the table).
    resume, overwrite
        Runs already in ``output_dir``: kept (complete) or continued (interrupted)
        with ``resume``, replaced with ``overwrite``; otherwise they are refused
        before any run starts.
    """
    from tqdm import tqdm

    from quadnav.worlds import paper_world

    if seeds < 1:
        raise QuadnavError(f"seeds must be an integer >= 1, got {seeds}")
    if jobs < 1:
        raise QuadnavError(f"jobs must be an integer >= 1, got {jobs}")
    if engine not in ("process", "ray"):
        raise QuadnavError(f"unknown engine {engine!r}; expected 'process' or 'ray'")
    world = paper_world() if world is None else world
    out = Path(output_dir)
    per_approach = {a: (settings[a] if isinstance(settings, Mapping) else settings).replace(
        approach=a) for a in APPROACHES}
    presets = {a: preset if isinstance(preset, str) else preset[a] for a in APPROACHES}
    grids = {(s.navigation.resolution, s.navigation.margin) for s in per_approach.values()}
    if len(grids) > 1:
        raise QuadnavError(f"both approaches must use one grid, got (resolution, margin) "
                           f"{sorted(grids)}")
    task = make_task(world, per_approach["standard"])
    world = task.world or world  # with an endpoint near an obstacle moved to a free voxel
    for a in APPROACHES:  # fail on bad input before any run
        prepare_run(world, per_approach[a], 0, out, preset=presets[a])
    optimal = astar(task.grid, task.start, task.goal, start_point=world.start,
                    goal_point=world.goal)
    plan = [(a, seed) for seed in range(seeds) for a in APPROACHES]
    if not (resume or overwrite):  # refuse before any run starts, not in a worker
        for a, seed in plan:
            folder = out / run_name(a, world.name, seed, presets[a])
            for there in (folder, folder.with_name(folder.name + ".partial")):
                if there.exists():
                    raise QuadnavError(f"{str(there)!r} holds a run already; --resume keeps "
                                       "or continues the runs there, --overwrite replaces them")
    again = (resume, overwrite)
    results: dict[tuple[str, int], RunResult] = {}
    bar = tqdm(total=len(plan), desc="reproduce", unit="run", disable=not progress)
    try:
        if engine == "process" and jobs == 1:
            for a, seed in plan:
                results[a, seed] = _run_one(world, per_approach[a], seed, out, progress,
                                            presets[a], *again)
                bar.update(1)
        else:
            from quadnav.processes import pool_tasks, ray_tasks

            # An interrupt cancels the queued runs and stops the running ones at once.
            tasks = ray_tasks if engine == "ray" else pool_tasks
            calls = [(world, per_approach[a], seed, out, False, presets[a], *again)
                     for a, seed in plan]
            # closing(): an interrupt in this loop's body stops the workers now, not
            # when the suspended generator is collected
            with contextlib.closing(tasks(_run_one, calls, jobs)) as finished:
                for i, result in finished:
                    results[plan[i]] = result
                    bar.update(1)
    finally:
        bar.close()
    runs: dict[str, tuple[RunResult, ...]] = {
        a: tuple(results[a, seed] for seed in range(seeds)) for a in APPROACHES}
    summaries = tuple(summarize(a, runs[a], presets[a]) for a in APPROACHES)
    _write_outputs(out, world, task.grid, runs, optimal, summaries)
    return Reproduction(out, world, runs, optimal, summaries)


def _best_paths(world: World, grid: VoxelGrid, runs: dict[str, tuple[RunResult, ...]],
                optimal: PlanResult) -> dict[str, np.ndarray]:
    """Per approach the shortest best path over seeds, and the A* optimum, in m."""
    paths: dict[str, np.ndarray] = {}
    for approach, results in runs.items():
        found = [r for r in results if r.best_path is not None]
        if not found:
            continue
        best = min(found, key=lambda r: (r.best_cost, r.seed))
        document = best_path_document(world, grid, np.asarray(best.best_path), planner=approach)
        label = f"{approach} (seed {best.seed}, {best.best_cost:.2f} voxels)"
        paths[label] = np.asarray(document["path"])
    paths[f"A* optimal ({optimal.cost:.2f} voxels)"] = optimal.metric_path
    return paths


def _presets_note(summaries: Sequence[ApproachSummary]) -> str:
    names = {s.preset for s in summaries}
    if len(names) == 1:
        return f"{names.pop()!r} preset"
    return ", ".join(f"{s.approach}: {s.preset!r}" for s in summaries) + " presets"


def _write_outputs(out: Path, world: World, grid: VoxelGrid,
                   runs: dict[str, tuple[RunResult, ...]], optimal: PlanResult,
                   summaries: tuple[ApproachSummary, ...]) -> None:
    from quadnav.plots import save_figure

    curves = {a: [r.epoch_losses for r in rs] for a, rs in runs.items()}
    flags = {a: [r.reached for r in rs] for a, rs in runs.items()}
    paths = _best_paths(world, grid, runs, optimal)
    seeds = len(next(iter(runs.values())))
    save_figure(figures.loss_figure(curves), out / "loss.png")
    save_figure(figures.success_figure(flags), out / "success.png")
    save_figure(figures.path_figure(world, paths, "Best path of each approach over "
                                    f"{seeds} seeds vs A* optimal"), out / "best_paths.png")
    save_figure(figures.overview_figure(
        world, curves, flags, paths,
        f"Standard vs persistent Q-learning on the {world.name} map, {seeds} seeds, "
        f"{_presets_note(summaries)}"),
        out / "overview.png")
    atomic_write_text(out / "summary.csv", summary_csv_text(summaries))
    atomic_write_text(out / "summary.md", summary_markdown(summaries, optimal.cost))
    atomic_write_text(out / "runs.csv", runs_csv_text([r for rs in runs.values() for r in rs]))
