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

from typing import NamedTuple, Protocol

import numpy as np

from quadnav.grid import ACTION_COSTS, ACTIONS, IndexLike
from quadnav.navigation.rules import advance, advance_one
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

    def restart(self, which: np.ndarray | slice = slice(None)) -> None:
        """Put the robots ``which`` back at their start with a fresh budget and no bans."""
        self.voxel[which] = self.start[which]
        self.steps[which] = 0
        self.bans[which] = 0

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
        self._settings_allowed = np.zeros(len(ACTIONS), dtype=bool)
        self._settings_allowed[task.actions] = True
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
            return np.flatnonzero(self._settings_allowed)
        return np.flatnonzero(self._settings_allowed & self.allowed)

    def voxel_path(self) -> np.ndarray:
        """``(n, 3)`` int64 voxels visited, start first."""
        return np.asarray([self.table.index(v) for v in self.path],
                          dtype=np.int64).reshape(-1, 3)

    def step(self, action: int) -> Transition:
        """Take ``action`` (a column of ACTIONS) under the task's rules."""
        return Transition(self.voxel, action, *self.advance(action))

    def advance(self, action: int) -> tuple[int, float, bool, bool, bool, bool]:
        """:meth:`step` without building the :class:`Transition` (the envs' hot path):
        ``(next voxel, reward, collided, reached, terminated, truncated)``."""
        here = self.voxel
        there, reward, collided, reached, terminated, truncated, self.bans = advance_one(
            *self._arrays, here, action, self.steps, self.max_steps, self.bans)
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
