"""Flat lookup tables of a :class:`~quadnav.navigation.NavigationTask`, shared by the envs.

A voxel ``(i, j, k)`` is addressed by its flat (C-order) index. For each voxel
the table holds, per action, the next flat index, the reward, the collision and
goal flags — all produced by :meth:`NavigationTask.step_batch`, never re-derived
here — plus the observation and the action mask the robot's own rays justify.
Rows are filled lazily (a fresh random world per episode only pays for the
voxels the robot visits) or all at once (:meth:`TransitionTable.fill_all`, for
the batched env).

>>> from quadnav.grid import action_set
>>> from quadnav.navigation import NavigationTask
>>> from quadnav.worlds import paper_world
>>> task = NavigationTask.from_world(paper_world())
>>> table = TransitionTable(task, action_set(), "paper")
>>> v = table.flat(task.start)
>>> table.fill(v)
>>> table.index(int(table.next[v, 22])), bool(table.collided[v, 26])
((3, 2, 2), True)
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from gymnasium import spaces

from quadnav.errors import QuadnavError
from quadnav.grid import ACTIONS, IndexLike
from quadnav.navigation import STATE_SIZE, NavigationTask
from quadnav.sensing import RAY_DIRECTIONS

__all__ = [
    "COLLISIONS",
    "OBSERVATIONS",
    "EnvArgumentError",
    "ObservationKind",
    "TransitionTable",
    "check_env_arguments",
    "check_observation_kind",
    "observation_rows",
    "observation_space",
]

ObservationKind = Literal["paper", "egocentric"]
OBSERVATIONS: tuple[str, ...] = ("paper", "egocentric")
"""The observation layouts: the paper's raw state, or a normalised egocentric one."""
COLLISIONS: tuple[str, ...] = ("end", "stay")
"""What a collision does: end the episode (standard) or keep the robot in place (persistent)."""


class EnvArgumentError(QuadnavError, ValueError):
    """An environment argument (world, size, observation, collision, action) is invalid."""


def _ray_of_action() -> np.ndarray:
    """For each of the 27 actions, the ray that looks along it, or -1 (face diagonals, null)."""
    out = np.full(len(ACTIONS), -1, dtype=np.int64)
    for a, offset in enumerate(ACTIONS):
        hits = np.flatnonzero(np.all(RAY_DIRECTIONS == offset, axis=1))
        if hits.size:
            out[a] = hits[0]
    return out


RAY_OF_ACTION = _ray_of_action()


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


def check_env_arguments(observation: str, collision: str, max_steps: int) -> None:
    """Raise :class:`EnvArgumentError` on an unknown observation or collision rule, or a
    step limit that is not a positive integer."""
    check_observation_kind(observation)
    if collision not in COLLISIONS:
        raise EnvArgumentError(f"collision must be one of {list(COLLISIONS)}, got {collision!r}")
    if isinstance(max_steps, bool) or not (isinstance(max_steps, int) and max_steps >= 1):
        raise EnvArgumentError(f"max_steps must be an integer >= 1, got {max_steps!r}")


def observation_rows(task: NavigationTask, indices: np.ndarray, kind: str) -> np.ndarray:
    """Observations (``(m, 20)`` float32) at the voxels ``indices`` (``(m, 3)``).

    ``"paper"`` is exactly :meth:`NavigationTask.observe`. ``"egocentric"`` maps the
    position to ``index / (n − 1)``, each ray reading ``r`` to the clearance
    ``r / (R + 1)`` (1 when nothing lies within range ``R``) and the goal to
    ``(goal − index) / (n − 1)``.
    """
    idx = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    rays = task.sensor.read(idx)
    goal = np.asarray(task.goal, dtype=np.float64)
    out = np.empty((len(idx), STATE_SIZE), dtype=np.float32)
    if kind == "paper":
        out[:, :3] = idx
        out[:, 3:17] = rays
        out[:, 17:] = goal
        return out
    check_observation_kind(kind)
    denom = _denominators(task.grid.shape)
    reach = task.sensor.max_range + 1.0
    out[:, :3] = idx / denom
    out[:, 3:17] = np.where(rays == 0, 1.0, rays / reach)
    out[:, 17:] = (goal - idx) / denom
    return out


class TransitionTable:
    """Per-voxel lookup of a task's moves, observations and sensed action masks.

    Parameters
    ----------
    task
        The navigation problem; every move comes from its ``step_batch``.
    actions
        Indices into :data:`~quadnav.grid.ACTIONS` of the env's actions (column order).
    observation
        ``"paper"`` or ``"egocentric"`` (see :func:`observation_rows`).

    Attributes
    ----------
    next, reward, collided, reached
        ``(voxels, actions)`` arrays: next flat index, reward of the move (SPEC §5
        progress reward, 0 on collision), whether it collides, whether it reaches the goal.
    obs
        ``(voxels, 20)`` float32 observation at each voxel.
    sensed_mask
        ``(voxels, actions)`` int8, 0 where a ray along the action reads 1 (the
        neighbour is known to be occupied or outside the grid), else 1.
    filled
        Which rows are valid.
    """

    def __init__(self, task: NavigationTask, actions: np.ndarray, observation: str) -> None:
        check_observation_kind(observation)
        self.task = task
        self.shape = task.grid.shape
        self.actions = np.asarray(actions, dtype=np.int64)
        self.observation = observation
        n, width = task.grid.size, len(self.actions)
        self.next = np.empty((n, width), dtype=np.int64)
        self.reward = np.empty((n, width), dtype=np.float64)
        self.collided = np.empty((n, width), dtype=bool)
        self.reached = np.empty((n, width), dtype=bool)
        self.obs = np.empty((n, STATE_SIZE), dtype=np.float32)
        self.sensed_mask = np.empty((n, width), dtype=np.int8)
        self.filled = np.zeros(n, dtype=bool)
        self.start = self.flat(task.start)
        self.goal = self.flat(task.goal)

    def flat(self, index: IndexLike) -> int:
        """Flat index of voxel ``(i, j, k)``."""
        i, j, k = (int(c) for c in index)
        return (i * self.shape[1] + j) * self.shape[2] + k

    def index(self, flat: int) -> tuple[int, int, int]:
        """Voxel ``(i, j, k)`` of a flat index."""
        ij, k = divmod(int(flat), self.shape[2])
        i, j = divmod(ij, self.shape[1])
        return (i, j, k)

    def fill(self, flats: int | np.ndarray) -> None:
        """Compute the rows of the given flat voxel indices (already filled ones are skipped)."""
        todo = np.atleast_1d(np.asarray(flats, dtype=np.int64))
        todo = np.unique(todo[~self.filled[todo]])
        if todo.size == 0:
            return
        m, width = len(todo), len(self.actions)
        idx = np.stack(np.unravel_index(todo, self.shape), axis=1)
        nxt, collided, reached, reward = self.task.step_batch(
            np.repeat(idx, width, axis=0), np.tile(self.actions, m)
        )
        self.next[todo] = np.ravel_multi_index(tuple(nxt.T), self.shape).reshape(m, width)
        self.collided[todo] = collided.reshape(m, width)
        self.reached[todo] = reached.reshape(m, width)
        self.reward[todo] = reward.reshape(m, width)
        self.obs[todo] = observation_rows(self.task, idx, self.observation)
        rays = self.task.sensor.read(idx)
        ray_of = RAY_OF_ACTION[self.actions]
        sensed = np.ones((m, width), dtype=np.int8)
        looks = ray_of >= 0
        sensed[:, looks] = rays[:, ray_of[looks]] != 1
        self.sensed_mask[todo] = sensed
        self.filled[todo] = True

    def fill_all(self) -> None:
        """Fill the row of every free voxel (the only places the robot can be)."""
        self.fill(np.flatnonzero(~self.task.grid.occupied.ravel()))
