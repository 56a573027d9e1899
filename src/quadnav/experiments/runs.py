"""One training run of the paper's learner, written to a run folder.

A run folder is named by what ran and its seed (``standard-paper-seed0``) and
holds:

``settings.json``
    every learner setting, the seed, the world, the quadnav / torch / numpy /
    Python versions and the A* optimal cost on the same grid.
``episodes.csv``, ``epochs.csv``
    one row per episode and per fit epoch (:mod:`quadnav.experiments.records`).
``best_path.json``
    the shortest successful episode's path in ``quadnav plan``'s format (only
    when an episode reached the goal).
``checkpoint.pt``
    the network's ``state_dict`` and settings (load with ``weights_only=True``).
``loss.png``, ``success.png``, ``best_path.png``
    the paper's three figures.

``training_state.pt``
    the learner's whole training state (:mod:`quadnav.agents.training_state`):
    what ``--resume`` continues from, and what a finished run is reloaded from.

The run is built in ``<name>.partial`` beside its final place and renamed when
complete, so a folder with the run's name is always whole. The training state
and ``episodes.csv`` are rewritten (atomically) after every episode and
``epochs.csv`` every few seconds, so an interrupted run, even one killed with
SIGKILL, keeps its episodes in the ``.partial`` folder, and ``resume=True``
continues it from its last completed episode to the same records and weights as
an unbroken run (the wall-time columns aside). A run whose fit diverges (a
non-finite loss) stops with :class:`TrainingDivergedError` and publishes nothing.
"""

from __future__ import annotations

import contextlib
import platform
import re
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from quadnav import __version__
from quadnav.errors import QuadnavError
from quadnav.experiments import figures
from quadnav.experiments.metrics import first_success, success_rate_last
from quadnav.experiments.records import (
    WALL_TIME_COLUMNS,
    best_path_document,
    write_episodes_csv,
    write_epochs_csv,
)
from quadnav.io import BackgroundWriter, write_json
from quadnav.navigation import NavigationTask
from quadnav.planners import astar, path_cost
from quadnav.worlds import World

if TYPE_CHECKING:
    from quadnav.agents import EpisodeRecord, LearnerSettings, QLearner

__all__ = [
    "STATE_FILE", "PreparedRun", "RunResult", "TrainingDivergedError", "execute_run",
    "load_run_result", "make_task", "prepare_run", "run_name", "train_run",
]


EPOCHS_CHECKPOINT_S = 5.0
"""During a run, ``epochs.csv`` is rewritten at most this often (s); at the end, always."""
STATE_FILE = "training_state.pt"


class TrainingDivergedError(QuadnavError):
    """The fit's loss became NaN or infinite: the run is stopped and nothing is published."""


def run_name(approach: str, world_name: str, seed: int, preset: str = "paper") -> str:
    """Folder name of a run: ``<approach>[-<preset>]-<world>-seed<seed>``, safe as a file name.

    The preset appears only when it is not the paper's.

    >>> run_name("standard", "paper", 0)
    'standard-paper-seed0'
    >>> run_name("persistent", "my map", 3, preset="no-null")
    'persistent-no-null-my_map-seed3'
    """
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", world_name).strip("._") or "world"
    label = approach if preset == "paper" else f"{approach}-{preset}"
    return f"{label}-{safe}-seed{seed}"


@dataclass(frozen=True, eq=False)
class RunResult:
    """What one training run produced (its files are in ``folder``).

    Attributes
    ----------
    folder
        The run folder.
    approach, seed
        What ran.
    records
        One :class:`~quadnav.agents.EpisodeRecord` per episode, in order.
    epoch_losses
        Loss of every fit epoch, cumulative across episodes.
    best_path
        ``(n, 3)`` voxel path of the shortest successful episode, or ``None``.
    optimal_cost
        A* optimal cost between the same start and goal voxels, voxels.
    wall_time_s
        Wall time of the training loop, s (files and figures excluded).
    """

    folder: Path
    approach: str
    seed: int
    records: tuple[EpisodeRecord, ...]
    epoch_losses: np.ndarray
    best_path: np.ndarray | None
    optimal_cost: float
    wall_time_s: float

    @property
    def reached(self) -> list[bool]:
        """Whether each episode reached the goal."""
        return [bool(r.reached_goal) for r in self.records]

    @property
    def first_success(self) -> int | None:
        """Episode number (as in ``episodes.csv``) of the first success, or ``None``."""
        position = first_success(self.reached)
        return None if position is None else int(self.records[position].episode)

    def success_last(self, count: int = 20) -> float:
        """Fraction of the last ``count`` episodes that reached the goal."""
        return success_rate_last(self.reached, count)

    @property
    def best_cost(self) -> float:
        """Length of the best path in voxels (NaN without a success)."""
        return float("nan") if self.best_path is None else path_cost(self.best_path)

    @property
    def cost_ratio(self) -> float:
        """Best path cost ÷ A* optimal cost (≥ 1; NaN without a success)."""
        return self.best_cost / self.optimal_cost


def make_task(world: World, settings: LearnerSettings) -> NavigationTask:
    """The navigation task of ``world`` under the settings' navigation rules."""
    return settings.make_task(world)


def _versions() -> dict[str, str]:
    import torch

    return {"quadnav": __version__, "torch": str(torch.__version__),
            "numpy": np.__version__, "python": platform.python_version()}


def _settings_document(world: World, settings: LearnerSettings, seed: int,
                       optimal_cost: float, preset: str) -> dict[str, Any]:
    return {
        "approach": settings.approach,
        "preset": preset,
        "seed": seed,
        "episodes": settings.episodes,
        "settings": settings.to_dict(),
        "world_name": world.name,
        "world": world.to_dict(),
        "astar_optimal_cost_voxels": optimal_cost,
        "versions": _versions(),
        "wall_time_columns": list(WALL_TIME_COLUMNS),
    }


@dataclass(frozen=True, eq=False)
class PreparedRun:
    """A validated run, ready to train: nothing has been written yet."""

    world: World
    settings: LearnerSettings
    seed: int
    task: NavigationTask
    learner: QLearner
    optimal_cost: float
    folder: Path
    preset: str = "paper"


def prepare_run(world: World, settings: LearnerSettings, seed: int,
                output_dir: str | Path, *, preset: str = "paper") -> PreparedRun:
    """Check everything a run needs and build its learner, before any file is written.

    ``preset`` names the preset ``settings`` started from (recorded in
    ``settings.json`` and, when not ``"paper"``, in the folder name).

    Raises
    ------
    QuadnavError
        On a bad setting (e.g. fewer than one episode), a start or goal in an
        obstacle, no path between them, or a run folder name taken by a folder
        that is not a quadnav run.
    """
    from quadnav.agents import QLearner

    if settings.episodes < 1:
        raise QuadnavError(f"episodes must be an integer >= 1, got {settings.episodes}")
    if seed < 0:
        raise QuadnavError(f"seed must be an integer >= 0, got {seed}")
    task = make_task(world, settings)
    world = task.world or world  # with an endpoint near an obstacle moved to a free voxel
    optimal = astar(task.grid, task.start, task.goal).cost
    folder = Path(output_dir) / run_name(settings.approach, world.name, seed, preset)
    if folder.exists() and not (folder / "settings.json").is_file():
        raise QuadnavError(f"{str(folder)!r} exists and is not a quadnav run folder; "
                           "move it or choose another --output-dir")
    try:
        learner = QLearner(task, settings, seed=seed)
    except ValueError as exc:
        raise QuadnavError(str(exc)) from None
    return PreparedRun(world, settings, seed, task, learner, optimal, folder, preset)


def _write_figures(folder: Path, run: PreparedRun, result_records: list[EpisodeRecord],
                   losses: np.ndarray, best: np.ndarray | None) -> None:
    from quadnav.plots import save_figure

    label = run.settings.approach
    name = folder.name.removesuffix(".partial")
    save_figure(figures.loss_figure({label: [losses]}, title=f"Training loss — {name}"),
                folder / "loss.png")
    save_figure(figures.success_figure({label: [[r.reached_goal for r in result_records]]},
                                       title=f"Goal reached per 5 episodes — {name}"),
                folder / "success.png")
    grid = run.task.grid
    if best is not None:
        paths = {f"{label} (best, {path_cost(best):.2f} voxels)": best}
        title = (f"Best path — {name}: {path_cost(best):.2f} voxels, "
                 f"A* optimal {run.optimal_cost:.2f}")
    else:
        last = result_records[-1].voxel_path if result_records else np.empty((0, 3))
        paths = {f"{label} (last episode, goal not reached)": last}
        title = f"No episode reached the goal — {name}"
    metric = {k: np.asarray(best_path_document(run.world, grid, v, planner=label)["path"])
              for k, v in paths.items()}
    save_figure(figures.path_figure(run.world, metric, title), folder / "best_path.png")


def train_run(
    world: World,
    settings: LearnerSettings,
    seed: int,
    output_dir: str | Path,
    *,
    progress: bool = False,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
    preset: str = "paper",
    resume: bool = False,
    overwrite: bool = False,
) -> RunResult:
    """Train one learner on ``world`` and write its run folder under ``output_dir``.

    Parameters
    ----------
    world
        The world to learn in.
    settings
        Learner settings (``settings.episodes`` episodes are run).
    seed
        Seed of the learner: the same seed gives the same ``episodes.csv``
        (apart from the wall-time ``seconds`` column).
    output_dir
        Parent folder of the run folder.
    progress
        Show a tqdm bar on stderr with the episode, ε and running success rate.
    on_episode
        Called with each episode record as it completes.
    preset
        Name of the preset ``settings`` started from (recorded; in the folder
        name unless ``"paper"``).
    resume, overwrite
        What to do with a run already there: see :func:`execute_run`.
    """
    return execute_run(prepare_run(world, settings, seed, output_dir, preset=preset),
                       progress=progress, on_episode=on_episode, resume=resume,
                       overwrite=overwrite)


def execute_run(run: PreparedRun, *, progress: bool = False,
                on_episode: Callable[[EpisodeRecord], None] | None = None,
                resume: bool = False, overwrite: bool = False) -> RunResult:
    """Train a :func:`prepare_run` result and write its folder (see :func:`train_run`).

    A complete run already in the folder is returned as it is with ``resume``,
    replaced with ``overwrite``, and otherwise refused; an interrupted one
    (``<name>.partial``) is continued with ``resume``, started over with
    ``overwrite``, and otherwise refused.
    """
    from tqdm import tqdm

    from quadnav.agents.training_state import (
        load_training_state,
        restore_training_state,
        training_state,
        write_training_state,
    )

    staging = run.folder.with_name(run.folder.name + ".partial")
    if (run.folder / "settings.json").is_file() and not overwrite:
        if resume and not (run.folder / STATE_FILE).is_file():
            raise QuadnavError(f"{str(run.folder)!r} holds a complete run without a training "
                               "state (an older quadnav's); --overwrite replaces it")
        if resume:
            return load_run_result(run.folder, run.settings.approach, run.seed, run.optimal_cost)
        raise QuadnavError(f"{str(run.folder)!r} holds a complete run; --overwrite replaces it, "
                           "--resume keeps it")
    if staging.exists() and not (resume and (staging / STATE_FILE).is_file()):
        if not overwrite:
            raise QuadnavError(f"{str(staging)!r} holds an interrupted run; --resume continues "
                               "it, --overwrite starts over")
        shutil.rmtree(staging)
    learner = run.learner
    parent_made = not staging.parent.exists()  # removed again if the run fails
    if staging.exists():  # resume: the state of the last completed episode
        for stale in staging.glob(".*"):  # temporary files of writes a kill cut short
            stale.unlink()
        restore_training_state(learner, load_training_state(staging / STATE_FILE))
    else:
        staging.mkdir(parents=True)
        write_json(staging / "settings.json",
                   _settings_document(run.world, run.settings, run.seed, run.optimal_cost,
                                      run.preset))
    done_before = len(learner.records)
    bar = tqdm(total=run.settings.episodes, initial=done_before, desc=run.folder.name, unit="ep",
               disable=not progress, leave=True, dynamic_ncols=True)
    successes = sum(bool(r.reached_goal) for r in learner.records)
    bookkeeping_s = 0.0  # time spent here, left out of the run's wall time
    epochs_written = time.perf_counter()
    # The state of every episode is written by a background thread while the next
    # episode runs (its fit frees the GIL); each write is whole, so a kill leaves the
    # state of the last episode written, which --resume continues exactly.
    writer = BackgroundWriter(run.folder.name)

    def write_progress(state: dict[str, Any], records: list[EpisodeRecord],
                       epoch_losses: list[float] | None) -> None:
        write_training_state(state, staging / STATE_FILE)
        write_episodes_csv(staging / "episodes.csv", records)
        if epoch_losses is not None:
            write_epochs_csv(staging / "epochs.csv", epoch_losses, records)

    def after_episode(record: EpisodeRecord) -> None:
        nonlocal successes, bookkeeping_s, epochs_written
        entered = time.perf_counter()
        if not np.isfinite(record.final_loss) and record.epochs > 0:
            raise TrainingDivergedError(
                f"the fit diverged in episode {record.episode} (loss {record.final_loss}); "
                f"nothing was written: try a smaller --learning-rate "
                f"(now {run.settings.learning_rate:g})")
        successes += bool(record.reached_goal)
        done = len(learner.records)
        losses_now = None
        if entered - epochs_written >= EPOCHS_CHECKPOINT_S:  # it grows to ~10^4 rows
            losses_now = list(learner.epoch_losses)
            epochs_written = entered
        writer.submit(partial(write_progress, training_state(learner), list(learner.records),
                              losses_now))
        bar.set_postfix_str(f"ep {record.episode} ε {record.epsilon:.3f} "
                            f"success {100.0 * successes / done:.0f}%", refresh=False)
        bar.update(1)
        if on_episode is not None:
            on_episode(record)
        bookkeeping_s += time.perf_counter() - entered

    from quadnav.plots import preload_in_background

    preload_in_background()  # matplotlib loads while the fit (which frees the GIL) runs
    began = time.perf_counter()
    try:
        try:
            learner.train(run.settings.episodes - done_before, callback=after_episode)
        finally:
            bar.close()
        writer.close()  # the last episode's state is on disk before the final files
        wall = time.perf_counter() - began - bookkeeping_s
        wall += sum(r.seconds for r in learner.records[:done_before])
        records = list(learner.records)
        losses = np.asarray(learner.epoch_losses, dtype=float)
        best = None if learner.best_path is None else np.asarray(learner.best_path)
        write_episodes_csv(staging / "episodes.csv", records)
        write_epochs_csv(staging / "epochs.csv", losses.tolist(), records)
        if best is not None:
            write_json(staging / "best_path.json", best_path_document(
                run.world, run.task.grid, best, planner=f"qlearning-{run.settings.approach}",
                seed=run.seed, episode=_best_episode(records, best)))
        learner.save_checkpoint(staging / "checkpoint.pt")
        # (training_state.pt is already the last episode's, written in after_episode)
        _write_figures(staging, run, records, losses, best)
    except KeyboardInterrupt:
        # keep the .partial folder: its state continues with --resume (a failed last
        # write leaves the state of an earlier episode, which continues just as well)
        with contextlib.suppress(Exception):
            writer.close()
        raise
    except BaseException:
        writer.close(discard=True)
        shutil.rmtree(staging, ignore_errors=True)
        if parent_made and not any(staging.parent.iterdir()):
            staging.parent.rmdir()
        raise
    _publish(staging, run.folder)
    return RunResult(run.folder, run.settings.approach, run.seed, tuple(records), losses,
                     best, run.optimal_cost, wall)


def load_run_result(folder: str | Path, approach: str, seed: int,
                    optimal_cost: float) -> RunResult:
    """The :class:`RunResult` of a complete run folder, from its training state (its
    wall time is the sum of its episodes' times)."""
    from quadnav.agents.training_state import load_training_state, records_of

    state = load_training_state(Path(folder) / STATE_FILE)
    records = tuple(records_of(state["records"]))
    best = state["best_path"]
    return RunResult(Path(folder), approach, seed, records, state["epoch_losses"].numpy(),
                     None if best is None else best.numpy().astype(np.int64), optimal_cost,
                     float(sum(r.seconds for r in records)))


def _best_episode(records: list[EpisodeRecord], best: np.ndarray) -> int | None:
    for record in records:
        if record.reached_goal and np.array_equal(np.asarray(record.voxel_path), best):
            return int(record.episode)
    return None


def _publish(staging: Path, folder: Path) -> None:
    """Move a complete staging folder onto ``folder``, replacing an older run there."""
    if folder.exists():
        old = folder.with_name(folder.name + ".old")
        if old.exists():
            shutil.rmtree(old)
        folder.rename(old)
        staging.rename(folder)
        shutil.rmtree(old)
    else:
        staging.rename(folder)
