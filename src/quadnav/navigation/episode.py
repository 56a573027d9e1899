"""Episodes under a task's rules: one robot (:class:`NavigationEpisode`) or many
(:class:`EpisodeBatch`), both stepped by :func:`quadnav.navigation.rules.advance`.

>>> from quadnav.worlds import paper_world
>>> from quadnav.navigation import NavigationSettings, NavigationTask
>>> task = NavigationTask.from_world(paper_world(), NavigationSettings(collision="stay"))
>>> episode = NavigationEpisode(task)
>>> t = episode.step(26)               # (+1, +1, +1) collides: the robot stays, 26 is banned
>>> t.collided, t.terminated, bool(episode.allowed[26])
(True, False, False)
>>> t = episode.step(22)               # (+1, 0, 0) moves and lifts the ban
>>> task.table.index(t.next_voxel), bool(episode.allowed[26])
((3, 2, 2), True)
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np

from quadnav.grid import ACTION_COSTS, ACTIONS, IndexLike
from quadnav.navigation.rules import (
    advance,
    advance_and_mask,
    advance_autoreset,
    advance_one,
    entry_point,
)
from quadnav.navigation.task import NavigationTask, TransitionTable

__all__ = ["EpisodeBatch", "NavigationEpisode", "TableArrays", "Transition", "allowed_of_bans"]

_BITS = np.arange(len(ACTIONS), dtype=np.int64)
_COSTS = [float(c) for c in ACTION_COSTS]


def allowed_of_bans(bans: int | np.ndarray) -> np.ndarray:
    """Bool ``(..., 27)``: the moves not banned by the ban bits ``bans`` (bit ``a`` set:
    move ``a`` collided at the robot's voxel)."""
    return ((np.asarray(bans, dtype=np.int64)[..., None] >> _BITS) & 1) == 0


class TableArrays(Protocol):
    """What :class:`EpisodeBatch` reads: a :class:`TransitionTable`, or several
    tables' rows stacked with global flat indices (a batch over many worlds)."""

    next: np.ndarray
    reward: np.ndarray
    collided: np.ndarray
    reached: np.ndarray
    terminal: np.ndarray
    sensed_blocked: np.ndarray


class Transition(NamedTuple):
    """One step of one robot; voxels are flat indices of the task's table."""

    voxel: int
    action: int
    """Column of :data:`~quadnav.grid.ACTIONS`."""
    next_voxel: int
    reward: float
    collided: bool
    reached_goal: bool
    terminated: bool
    truncated: bool


class EpisodeBatch:
    """``n`` robots stepping on one table, each with its step count and bans
    (:attr:`bans`, ``(n,)`` bit sets; :attr:`allowed` as ``(n, 27)`` booleans).

    Parameters
    ----------
    table
        The transition table (every row a robot can reach must be filled).
    n
        Number of robots.
    max_steps
        The step budget of an episode.
    start
        Flat start voxel of every robot, or ``(n,)`` start voxels.
    """

    def __init__(self, table: TableArrays, n: int, max_steps: int,
                 start: int | np.ndarray) -> None:
        self.table, self.max_steps = table, int(max_steps)
        self.voxel = np.empty(n, dtype=np.int64)
        self.steps = np.zeros(n, dtype=np.int64)
        self.bans = np.zeros(n, dtype=np.int64)
        self.reward = np.zeros(n, dtype=np.float64)
        self.collided = np.zeros(n, dtype=bool)
        self.reached = np.zeros(n, dtype=bool)
        self.terminated = np.zeros(n, dtype=bool)
        self.truncated = np.zeros(n, dtype=bool)
        self.start = np.broadcast_to(np.asarray(start, dtype=np.int64), (n,)).copy()
        self.voxel[:] = self.start
        self.ended = np.zeros(n, dtype=bool)
        """Robots whose episode ended at the last :meth:`step_autoreset` (the next one
        restarts them)."""

    def restart(self, which: np.ndarray | slice = slice(None)) -> None:
        """Put the robots ``which`` back at their start with a fresh budget and no bans."""
        self.voxel[which] = self.start[which]
        self.steps[which] = 0
        self.bans[which] = 0
        self.ended[which] = False

    @property
    def allowed(self) -> np.ndarray:
        """``(n, 27)`` bool: False for the moves banned at each robot's voxel."""
        return allowed_of_bans(self.bans)

    def step(self, actions: np.ndarray) -> None:
        """Every robot takes its action (columns of ACTIONS, int64); the outcome is in
        :attr:`reward`, :attr:`collided`, :attr:`reached`, :attr:`terminated`,
        :attr:`truncated` (overwritten by the next step)."""
        t = self.table
        advance(t.next, t.reward, t.collided, t.reached, t.terminal, self.voxel, self.steps,
                self.bans, actions, self.max_steps, self.reward, self.collided,
                self.reached, self.terminated, self.truncated)

    def step_autoreset(self, actions: np.ndarray, columns: np.ndarray) -> np.ndarray | None:
        """One step under Gymnasium's next-step autoreset
        (:func:`~quadnav.navigation.rules.advance_autoreset`): the robots of
        :attr:`ended` restart (reward 0, no flags), the others take the actions
        ``columns[actions]``. The outcome is in :attr:`reward` … :attr:`truncated`,
        new arrays at each call; returns the ``(n, len(columns))`` int8 action masks at
        the robots' new voxels, or None (changing nothing) if an action lies outside
        ``0 .. len(columns) - 1``."""
        n, t = len(self.voxel), self.table
        reward = np.empty(n, dtype=np.float64)
        collided, reached = np.empty(n, dtype=bool), np.empty(n, dtype=bool)
        terminated, truncated = np.empty(n, dtype=bool), np.empty(n, dtype=bool)
        mask = np.empty((n, len(columns)), dtype=np.int8)
        if not advance_autoreset(t.next, t.reward, t.collided, t.reached, t.terminal,
                                 t.sensed_blocked, self.voxel, self.steps, self.bans,
                                 self.start, self.ended, np.asarray(actions, dtype=np.int64),
                                 columns, self.max_steps, reward, collided, reached,
                                 terminated, truncated, mask):
            return None
        self.reward, self.collided, self.reached = reward, collided, reached
        self.terminated, self.truncated = terminated, truncated
        return mask


@functools.cache
def _kernels() -> tuple[Callable[..., tuple[Any, ...]], Callable[..., tuple[Any, ...]]]:
    """:func:`advance_one` and :func:`advance_and_mask` compiled for the array types of
    every :class:`TransitionTable` (C-ordered int64 next voxels, float64 rewards, bool
    flags), called without numba's per-call dispatch: half of a step's kernel time."""
    shape = (1, len(ACTIONS))
    table = (np.zeros(shape, np.int64), np.zeros(shape, np.float64),
             *(np.zeros(shape, bool) for _ in range(3)))
    masked = (*table, np.zeros(1, bool), np.zeros(shape, bool),
              np.zeros(len(ACTIONS), np.int64), np.zeros(shape, np.int8))
    return (entry_point(advance_one, *table, 0, 0, 0, 1, 0),
            entry_point(advance_and_mask, *masked, 0, 0, 0, 1, 0))


def _settings_allowed(task: NavigationTask) -> np.ndarray:
    """``(27,)`` bool: the columns of ACTIONS that ``task``'s settings allow."""
    allowed = np.zeros(len(ACTIONS), dtype=bool)
    allowed[task.actions] = True
    return allowed


def _check_mask_arrays(columns: np.ndarray, mask: np.ndarray) -> None:
    for name, array, dtype, ndim in (("columns", columns, np.int64, 1),
                                     ("mask", mask, np.int8, 2)):
        if not (isinstance(array, np.ndarray) and array.dtype == dtype and array.ndim == ndim
                and array.flags.c_contiguous):
            raise TypeError(f"{name} must be a C-ordered {np.dtype(dtype)} array of {ndim} "
                            f"dimension(s), got {array!r:.60}")
    if not mask.flags.writeable or mask.shape[1] < len(columns):
        raise TypeError(f"mask must be writeable with a row of at least {len(columns)} entries")


class NavigationEpisode:
    """One robot's episode on a task: its voxel, steps, bans, collisions and path.

    Parameters
    ----------
    task
        The problem; its settings give the step budget.
    start
        Start voxel (default: the task's).
    max_steps
        Step budget (default: the task's).
    """

    _mask_arrays_checked: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
    """The last ``(columns, mask)`` pair that :meth:`advance_masked` checked (an env
    passes the same two arrays to each of its episodes)."""

    def __init__(self, task: NavigationTask, start: IndexLike | None = None,
                 max_steps: int | None = None) -> None:
        self.task = task
        self.table: TransitionTable = task.table
        self.voxel = self.table.start if start is None else self.table.flat(start)
        """The robot's flat voxel."""
        self.max_steps = task.settings.max_steps if max_steps is None else int(max_steps)
        self.steps = 0
        """Decisions taken, collisions included."""
        self.bans = 0
        """Bit ``a`` set: move ``a`` collided at the current voxel and is banned there."""
        t = self.table
        self._arrays = (t.next, t.reward, t.collided, t.reached, t.terminal)
        self._filled = t.filled
        self._mask_arrays = (*self._arrays, t.filled, t.sensed_blocked)
        self.table.fill(self.voxel)
        self.collisions = 0
        self.length = 0.0
        """Length of the path flown so far, voxels."""
        self.path = [self.voxel]
        """Flat voxels visited, start first (collisions and null moves add none)."""
        self.done = False
        """Whether the last step terminated or truncated the episode."""
        self.reached_goal = False

    @property
    def index(self) -> tuple[int, int, int]:
        """The robot's voxel ``(i, j, k)``."""
        return self.table.index(self.voxel)

    @property
    def allowed(self) -> np.ndarray:
        """``(27,)`` bool: False for the moves banned at the current voxel."""
        return allowed_of_bans(self.bans)

    def allowed_actions(self) -> np.ndarray:
        """Columns of ACTIONS the settings allow and no ban forbids."""
        if self.bans == 0:
            return np.asarray(self.task.actions)
        return np.flatnonzero(_settings_allowed(self.task) & self.allowed)

    def voxel_path(self) -> np.ndarray:
        """``(n, 3)`` int64 voxels visited, start first."""
        return np.asarray([self.table.index(v) for v in self.path],
                          dtype=np.int64).reshape(-1, 3)

    def step(self, action: int) -> Transition:
        """Take ``action`` (a column of ACTIONS) under the task's rules."""
        return Transition(self.voxel, action, *self.advance(action))

    def advance(self, action: int) -> tuple[int, float, bool, bool, bool, bool]:
        """:meth:`step` without building the :class:`Transition`: ``(next voxel, reward,
        collided, reached, terminated, truncated)``."""
        there, reward, collided, reached, terminated, truncated, bans = _kernels()[0](
            *self._arrays, self.voxel, int(action), self.steps, self.max_steps, self.bans)
        return self._moved(action, there, reward, collided, reached, terminated, truncated,
                           bans)

    def advance_masked(self, action: int, columns: np.ndarray, mask: np.ndarray
                       ) -> tuple[int, float, bool, bool, bool, bool, bool]:
        """:meth:`advance`, and the action mask at the new voxel (the rule of
        :func:`~quadnav.navigation.rules.action_mask_row` for the actions ``columns``)
        into row 0 of the int8 array ``mask``, in one kernel call (the single env's
        step). The last flag says whether the mask was written: it is not when the new
        voxel's table row had to be filled first; ask again then."""
        checked = NavigationEpisode._mask_arrays_checked
        if columns is not checked[0] or mask is not checked[1]:
            _check_mask_arrays(columns, mask)  # the compiled kernel takes them unchecked
            NavigationEpisode._mask_arrays_checked = (columns, mask)
        there, reward, collided, reached, terminated, truncated, bans, masked = _kernels()[1](
            *self._mask_arrays, columns, mask, self.voxel, int(action), self.steps,
            self.max_steps, self.bans)
        moved = self._moved(action, there, reward, collided, reached, terminated, truncated,
                            bans)
        return (*moved, masked)

    def _moved(self, action: int, there: int, reward: float, collided: bool, reached: bool,
               terminated: bool, truncated: bool, bans: int
               ) -> tuple[int, float, bool, bool, bool, bool]:
        """Book what the rule returned: steps, bans, collisions, the path and its length."""
        here = self.voxel
        self.bans = bans
        self.steps += 1
        if collided:
            self.collisions += 1
        elif there != here:
            if not self._filled[there]:
                self.table.fill(there)
            self.voxel = there
            self.length += _COSTS[action]
            self.path.append(there)
        self.done = terminated or truncated
        if reached:
            self.reached_goal = True
        return there, reward, collided, reached, terminated, truncated
