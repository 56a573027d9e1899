"""Observation tables of the envs: what the robot is shown at each voxel.

The rules (next voxel, reward, termination, sensed blocks) are the task's
:class:`~quadnav.navigation.TransitionTable`; an env adds only how a voxel is
shown to the agent. :class:`ObservationTable` holds, per voxel, the observation
row of one layout (``"paper"`` or ``"egocentric"``), filled on first use like
the task's rows.

>>> from quadnav.navigation import NavigationTask
>>> from quadnav.worlds import paper_world
>>> task = NavigationTask.from_world(paper_world())
>>> table = ObservationTable(task, "paper")
>>> table.row(task.table.start)[:3].tolist()
[2.0, 2.0, 2.0]
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from gymnasium import spaces

from quadnav.errors import QuadnavError
from quadnav.navigation import STATE_SIZE, NavigationTask

__all__ = [
    "OBSERVATIONS",
    "EnvArgumentError",
    "ObservationKind",
    "ObservationTable",
    "check_observation_kind",
    "observation_rows",
    "observation_space",
]

ObservationKind = Literal["paper", "egocentric"]
OBSERVATIONS: tuple[str, ...] = ("paper", "egocentric")
"""The observation layouts: the paper's raw state, or a normalised egocentric one."""


class EnvArgumentError(QuadnavError, ValueError):
    """An environment argument (world, size, observation, collision, action) is invalid."""


def _denominators(shape: tuple[int, int, int]) -> np.ndarray:
    return np.maximum(np.array(shape, dtype=np.float64) - 1.0, 1.0)


def observation_space(
    kind: str, shape: tuple[int, int, int], ray_range: int
) -> spaces.Box:
    """The exact ``Box`` (float32, 20 numbers) of an observation layout on a grid ``shape``.

    ``"paper"``: position index in ``[0, n - 1]``, rays in ``[0, R]``, goal index in
    ``[0, n - 1]``. ``"egocentric"``: position / (n − 1) in ``[0, 1]``, ray
    clearances in ``[0, 1]``, (goal − position) / (n − 1) in ``[-1, 1]``.

    >>> observation_space("paper", (20, 16, 8), 20).high[:3].tolist()
    [19.0, 15.0, 7.0]
    """
    check_observation_kind(kind)
    top = np.array(shape, dtype=np.float32) - 1
    if kind == "paper":
        low = np.zeros(STATE_SIZE, dtype=np.float32)
        high = np.concatenate([top, np.full(14, ray_range, np.float32), top])
    else:
        low = np.concatenate([np.zeros(17, np.float32), -np.ones(3, np.float32)])
        high = np.ones(STATE_SIZE, dtype=np.float32)
    return spaces.Box(low=low, high=high.astype(np.float32), dtype=np.float32)


def check_observation_kind(kind: str) -> None:
    """Raise :class:`EnvArgumentError` unless ``kind`` is one of :data:`OBSERVATIONS`."""
    if kind not in OBSERVATIONS:
        raise EnvArgumentError(f"observation must be one of {list(OBSERVATIONS)}, got {kind!r}")


def observation_rows(task: NavigationTask, indices: np.ndarray, kind: str) -> np.ndarray:
    """Observations (``(m, 20)`` float32) at the voxels ``indices`` (``(m, 3)``).

    ``"paper"`` is exactly :meth:`NavigationTask.observe`. ``"egocentric"`` maps the
    position to ``index / (n − 1)``, each ray reading ``r`` to the clearance
    ``r / (R + 1)`` (1 when nothing lies within range ``R``) and the goal to
    ``(goal − index) / (n − 1)``.
    """
    check_observation_kind(kind)
    idx = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    rays = task.sensor.read(idx)
    goal = np.asarray(task.goal, dtype=np.float64)
    out = np.empty((len(idx), STATE_SIZE), dtype=np.float32)
    if kind == "paper":
        out[:, :3] = idx
        out[:, 3:17] = rays
        out[:, 17:] = goal
        return out
    denom = _denominators(task.grid.shape)
    reach = task.sensor.max_range + 1.0
    out[:, :3] = idx / denom
    out[:, 3:17] = np.where(rays == 0, 1.0, rays / reach)
    out[:, 17:] = (goal - idx) / denom
    return out


class ObservationTable:
    """Per-voxel observation rows of one layout on a task (filled on first use)."""

    def __init__(self, task: NavigationTask, kind: str) -> None:
        check_observation_kind(kind)
        self.task, self.kind = task, kind
        self.obs = np.empty((task.grid.size, STATE_SIZE), dtype=np.float32)
        self.filled = np.zeros(task.grid.size, dtype=bool)

    def fill(self, flats: int | np.ndarray) -> None:
        """Compute the rows of the given flat voxels, and the task's rows there."""
        todo = np.atleast_1d(np.asarray(flats, dtype=np.int64))
        todo = np.unique(todo[~self.filled[todo]])
        if todo.size == 0:
            return
        self.task.table.fill(todo)
        idx = np.stack(np.unravel_index(todo, self.task.grid.shape), axis=1)
        self.obs[todo] = observation_rows(self.task, idx, self.kind)
        self.filled[todo] = True

    def fill_all(self) -> None:
        """Fill every free voxel's row."""
        self.fill(np.flatnonzero(~self.task.grid.occupied.ravel()))

    def row(self, flat: int) -> np.ndarray:
        """The observation at a flat voxel (a view; filled if needed)."""
        if not self.filled[flat]:
            self.fill(flat)
        return self.obs[flat]
