"""The files of a run folder: episodes and epochs as CSV, the best path as JSON.

``episodes.csv`` holds one row per episode with the columns of
:data:`EPISODE_COLUMNS`; floats are written with Python's shortest round-trip
``repr``, so two runs with one seed give byte-identical files except for the
``seconds`` column, which is wall time. ``epochs.csv`` holds the loss of every
fit epoch, numbered across episodes (cumulative epoch, 1-based), with the
episode whose fit it belongs to. ``best_path.json`` is a path document
(:mod:`quadnav.planners.documents`, the layout ``quadnav plan`` writes: ``path``
in m with the exact start and goal at the ends, ``voxel_path``, ``cost_voxels``,
``world``) so that ``quadnav fly --path`` reads either.

>>> text = epochs_csv_text([0.5, 0.25, 0.125], [(0, 2), (1, 1)])
>>> print(text, end="")
epoch,episode,loss
1,0,0.5
2,0,0.25
3,1,0.125
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from quadnav.errors import QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.io import atomic_write_text, csv_text
from quadnav.planners import PlanResult
from quadnav.planners.documents import path_document
from quadnav.worlds import World

if TYPE_CHECKING:
    from quadnav.agents import EpisodeRecord

__all__ = [
    "EPISODE_COLUMNS",
    "best_path_document",
    "episodes_csv_text",
    "epochs_csv_text",
    "read_episodes_csv",
    "write_episodes_csv",
    "write_epochs_csv",
]

EPISODE_COLUMNS: tuple[str, ...] = (
    "episode", "epsilon", "steps", "collisions", "reached_goal", "path_length",
    "training_set_size", "epochs", "final_loss", "seconds",
)
"""Columns of ``episodes.csv``; ``path_length`` in voxels, ``seconds`` wall time."""

WALL_TIME_COLUMNS: tuple[str, ...] = ("seconds",)
"""Columns that measure wall time and so differ between two runs with one seed."""


def _cell(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "1" if value else "0"
    if isinstance(value, int | np.integer):
        return str(int(value))
    return repr(float(value))


def episodes_csv_text(records: Sequence[EpisodeRecord]) -> str:
    """The ``episodes.csv`` document of a list of episode records."""
    return csv_text(EPISODE_COLUMNS, ([_cell(getattr(record, column))
                                       for column in EPISODE_COLUMNS] for record in records))


def write_episodes_csv(path: str | os.PathLike[str], records: Sequence[EpisodeRecord]) -> None:
    """Write ``episodes.csv`` atomically."""
    atomic_write_text(path, episodes_csv_text(records))


def read_episodes_csv(path: str | os.PathLike[str]) -> list[dict[str, float]]:
    """Read an ``episodes.csv`` back as one ``{column: number}`` dict per episode.

    Raises
    ------
    QuadnavError
        If the file is missing or its header is not :data:`EPISODE_COLUMNS`.
    """
    if not os.path.isfile(path):
        raise QuadnavError(f"episodes file not found: {os.fspath(path)!r}")
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        if tuple(reader.fieldnames or ()) != EPISODE_COLUMNS:
            raise QuadnavError(
                f"{os.fspath(path)!r} has columns {reader.fieldnames}, "
                f"expected {list(EPISODE_COLUMNS)}"
            )
        return [{key: float(value) for key, value in row.items()} for row in reader]


def epochs_csv_text(epoch_losses: Sequence[float], fits: Sequence[tuple[int, int]]) -> str:
    """The ``epochs.csv`` document: cumulative epoch (1-based), episode, loss.

    ``fits`` lists ``(episode, epochs)`` in order: the losses are attributed to
    the episodes whose fit produced them. Losses beyond the sum of the counts
    (none, normally) are attributed to the last episode.
    """
    owners = [episode for episode, count in fits for _ in range(count)]
    last = fits[-1][0] if fits else 0
    lines = ["epoch,episode,loss"]
    for epoch, loss in enumerate(epoch_losses):
        owner = owners[epoch] if epoch < len(owners) else last
        lines.append(f"{epoch + 1},{owner},{float(loss)!r}")
    return "\n".join(lines) + "\n"


def write_epochs_csv(
    path: str | os.PathLike[str], epoch_losses: Sequence[float], records: Sequence[EpisodeRecord]
) -> None:
    """Write ``epochs.csv`` atomically; the episode of each epoch comes from ``records``."""
    fits = [(int(record.episode), int(record.epochs)) for record in records]
    atomic_write_text(path, epochs_csv_text(epoch_losses, fits))


def best_path_document(
    world: World, grid: VoxelGrid, voxel_path: np.ndarray, *, planner: str, **extra: Any
) -> dict[str, Any]:
    """A learned path as :func:`~quadnav.planners.documents.path_document` writes it.

    The metric path is the voxel centres with the world's exact start first and,
    when the path ends in the goal voxel, the exact goal last.

    >>> from quadnav.worlds import paper_world
    >>> world = paper_world()
    >>> grid = VoxelGrid.from_world(world)
    >>> doc = best_path_document(world, grid, np.array([[2, 2, 2], [3, 2, 2]]), planner="demo")
    >>> doc["path"], doc["cost_voxels"]
    ([[-1.5, -1.5, 0.5], [-1.125, -1.375, 0.625]], 1.0)
    """
    start, goal = world.endpoints()
    voxels = np.asarray(voxel_path, dtype=np.int64).reshape(-1, 3)
    reached = len(voxels) > 0 and np.array_equal(voxels[-1], grid.point_to_index(goal))
    result = PlanResult.from_voxels(grid, voxels, planner, start_point=start,
                                    goal_point=goal if reached else None)
    return path_document(world, grid, result, **extra)
