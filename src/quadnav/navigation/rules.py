"""The rules of a move, written once, compiled with numba (docs/design.md, "Rules").

:func:`transition` is the rule of one move. :func:`fill_rows` applies it to given
voxels and each of the 27 actions: the next voxel, the full reward, the collision,
goal and terminal flags and whether the robot's own rays say the move is blocked.
:class:`~quadnav.navigation.NavigationTask` stores them in its transition table;
the paper's learner and the one-world envs read that table, and the multi-world env
(:mod:`quadnav.envs.belief`) calls :func:`transition` itself.

:func:`advance_one` applies the episode rule to one robot: it reads the table,
bans a move that collided at the robot's voxel until the robot next moves, and
flags termination (from the table) and truncation (the step budget);
:func:`advance` runs it over a batch. The single env, the batched env and the
learner all step through it, so a rule cannot drift between them.
:func:`advance_and_mask` is that rule followed by the action-mask rule, in one
call for the single env's step, and :func:`advance_autoreset` the batch form with
Gymnasium's next-step autoreset, in one pass over the robots for the batched env.
:func:`entry_point` calls a kernel without numba's per-call type dispatch (about
half of a small kernel's call time).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba import njit

from quadnav.grid import ACTIONS
from quadnav.sensing import RAY_DIRECTIONS

__all__ = ["RAY_OF_ACTION", "action_mask", "action_mask_row", "advance", "advance_and_mask",
           "advance_autoreset", "advance_one", "entry_point", "fill_rows", "goal_distance",
           "transition"]


def _ray_of_action() -> np.ndarray:
    """For each of the 27 actions, the ray that looks along it, or -1 (face diagonals, null)."""
    out = np.full(len(ACTIONS), -1, dtype=np.int64)
    for a, offset in enumerate(ACTIONS):
        hits = np.flatnonzero(np.all(RAY_DIRECTIONS == offset, axis=1))
        if hits.size:
            out[a] = hits[0]
    return out


RAY_OF_ACTION = _ray_of_action()
RAY_OF_ACTION.setflags(write=False)


@njit(cache=True)
def goal_distance(i: int, j: int, k: int, goal: np.ndarray) -> float:
    """Straight-line distance from voxel ``(i, j, k)`` to the goal voxel, in voxels."""
    di, dj, dk = float(i - goal[0]), float(j - goal[1]), float(k - goal[2])
    return math.sqrt(di * di + dj * dj + dk * dk)


@njit(cache=True, inline="always")
def transition(i: int, j: int, k: int, ti: int, tj: int, tk: int, free: bool,
               goal: np.ndarray, d_current: float, rho: float, goal_reward: float,
               collision_reward: float) -> tuple[int, int, int, bool, bool, float]:
    """The rule of one move from voxel ``(i, j, k)`` towards ``(ti, tj, tk)``, whose
    target is ``free`` (inside the grid and not occupied): ``(next i, next j, next k,
    collided, reached, reward)``.

    A move into an occupied voxel or out of the grid collides: the robot stays,
    the reward is ``collision_reward``. A move onto the goal earns ``goal_reward``.
    Any other move earns ``ρ·(Dc − Dn)/Dc`` (0 when already at the goal), with
    ``Dc = d_current``, ``Dn`` the straight-line distances to the goal in voxels
    before and after it (``d_current`` is the caller's :func:`goal_distance` of
    ``(i, j, k)``, computed once for all the moves from it).
    """
    if not free:
        return i, j, k, True, False, collision_reward
    at_goal = ti == goal[0] and tj == goal[1] and tk == goal[2]
    if at_goal:
        reward = goal_reward
    elif d_current == 0.0:
        reward = 0.0
    else:
        reward = rho * (d_current - goal_distance(ti, tj, tk, goal)) / d_current
    return ti, tj, tk, False, at_goal, reward


@njit(cache=True)
def fill_rows(occupied: np.ndarray, goal: np.ndarray, rho: float, goal_reward: float,
              collision_reward: float, collision_ends: bool, actions: np.ndarray,
              ray_of_action: np.ndarray, rows: np.ndarray, rays: np.ndarray,
              next_voxel: np.ndarray, reward: np.ndarray, collided: np.ndarray,
              reached: np.ndarray, terminal: np.ndarray, sensed_blocked: np.ndarray) -> None:
    """Fill the table rows of the flat voxel indices ``rows`` (``rays``: their readings)
    by :func:`transition` for each action. Terminal: the goal is reached, or a
    collision when collisions end.
    """
    nx, ny, nz = occupied.shape
    for r in range(rows.shape[0]):
        v = rows[r]
        i = v // (ny * nz)
        j = (v // nz) % ny
        k = v % nz
        d_current = goal_distance(i, j, k, goal)
        for a in range(actions.shape[0]):
            ti, tj, tk = i + actions[a, 0], j + actions[a, 1], k + actions[a, 2]
            free = (0 <= ti < nx and 0 <= tj < ny and 0 <= tk < nz
                    and not occupied[ti, tj, tk])
            ray = ray_of_action[a]
            sensed_blocked[v, a] = ray >= 0 and rays[r, ray] == 1
            ni, nj, nk, hit, at_goal, r_move = transition(
                i, j, k, ti, tj, tk, free, goal, d_current, rho, goal_reward, collision_reward)
            next_voxel[v, a] = (ni * ny + nj) * nz + nk
            reward[v, a] = r_move
            collided[v, a] = hit
            reached[v, a] = at_goal
            terminal[v, a] = collision_ends if hit else at_goal


@njit(cache=True)
def advance_one(next_voxel: np.ndarray, reward: np.ndarray, collided: np.ndarray,
                reached: np.ndarray, terminal: np.ndarray, voxel: int, action: int, steps: int,
                max_steps: int, bans: int) -> tuple[int, float, bool, bool, bool, bool, int]:
    """The episode rule for one robot: action ``action`` (a column of the table) from
    flat voxel ``voxel`` after ``steps`` steps, with the moves ``bans`` banned there
    (bit ``a`` set: move ``a`` collided at this voxel).

    ``next_voxel`` … ``terminal`` are the table's ``(voxels, 27)`` arrays. A
    collision bans its action at the robot's voxel; a move that changes the voxel
    lifts every ban (a null move keeps them). Truncation: the step budget
    ``max_steps`` is used up and the step did not terminate. Returns ``(next
    voxel, reward, collided, reached, terminated, truncated, bans)``.
    """
    nv = next_voxel[voxel, action]
    hit = collided[voxel, action]
    done = terminal[voxel, action]
    if hit:
        bans |= 1 << action
    elif nv != voxel:
        bans = 0
    return (nv, reward[voxel, action], hit, reached[voxel, action], done,
            steps + 1 >= max_steps and not done, bans)


@njit(cache=True)
def advance(next_voxel: np.ndarray, reward: np.ndarray, collided: np.ndarray,
            reached: np.ndarray, terminal: np.ndarray, voxel: np.ndarray, steps: np.ndarray,
            bans: np.ndarray, actions: np.ndarray, max_steps: int, out_reward: np.ndarray,
            out_collided: np.ndarray, out_reached: np.ndarray, out_terminated: np.ndarray,
            out_truncated: np.ndarray) -> None:
    """:func:`advance_one` for every robot ``e`` of a batch; updates ``voxel``,
    ``steps`` and ``bans`` in place and writes each robot's reward and flags into
    the ``out_*`` arrays."""
    for e in range(voxel.shape[0]):
        _advance_robot(next_voxel, reward, collided, reached, terminal, voxel, steps, bans, e,
                       actions[e], max_steps, out_reward, out_collided, out_reached,
                       out_terminated, out_truncated)


@njit(cache=True, inline="always")
def _advance_robot(next_voxel: np.ndarray, reward: np.ndarray, collided: np.ndarray,
                   reached: np.ndarray, terminal: np.ndarray, voxel: np.ndarray,
                   steps: np.ndarray, bans: np.ndarray, e: int, action: int, max_steps: int,
                   out_reward: np.ndarray, out_collided: np.ndarray, out_reached: np.ndarray,
                   out_terminated: np.ndarray, out_truncated: np.ndarray) -> bool:
    """:func:`advance_one` for robot ``e`` of a batch, written in place; returns whether
    its episode ended (terminated or truncated)."""
    nv, r, hit, got, done, cut, banned = advance_one(
        next_voxel, reward, collided, reached, terminal, voxel[e], action, steps[e],
        max_steps, bans[e])
    voxel[e] = nv
    steps[e] += 1
    bans[e] = banned
    out_reward[e] = r
    out_collided[e] = hit
    out_reached[e] = got
    out_terminated[e] = done
    out_truncated[e] = cut
    return done or cut


@njit(cache=True)
def action_mask_row(sensed_blocked: np.ndarray, voxel: int, bans: int, columns: np.ndarray,
                    out: np.ndarray, row: int) -> None:
    """The action mask of one robot, into row ``row`` of ``out`` (int8): entry ``j``
    is 0 when move ``columns[j]`` is known to collide at flat voxel ``voxel`` (a ray
    along it reads 1, or it collided there already: its bit in ``bans``), else 1."""
    if bans == 0:  # the common case: only the rays
        for j in range(columns.shape[0]):
            out[row, j] = not sensed_blocked[voxel, columns[j]]
        return
    for j in range(columns.shape[0]):
        a = columns[j]
        out[row, j] = 0 if sensed_blocked[voxel, a] or (bans >> a) & 1 else 1


@njit(cache=True)
def action_mask(sensed_blocked: np.ndarray, voxels: np.ndarray, bans: np.ndarray,
                columns: np.ndarray, out: np.ndarray) -> None:
    """:func:`action_mask_row` for every robot of a batch (``out``: ``(n, columns)``)."""
    for e in range(voxels.shape[0]):
        action_mask_row(sensed_blocked, voxels[e], bans[e], columns, out, e)


@njit(cache=True)
def advance_and_mask(next_voxel: np.ndarray, reward: np.ndarray, collided: np.ndarray,
                     reached: np.ndarray, terminal: np.ndarray, filled: np.ndarray,
                     sensed_blocked: np.ndarray, columns: np.ndarray, mask_out: np.ndarray,
                     voxel: int, action: int, steps: int, max_steps: int,
                     bans: int) -> tuple[int, float, bool, bool, bool, bool, int, bool]:
    """:func:`advance_one`, then :func:`action_mask_row` at the robot's new voxel into
    row 0 of ``mask_out``. Returns :func:`advance_one`'s tuple and whether the mask was
    written: it is not when the new voxel's table row is not filled yet (``filled``
    False), which the caller fills before asking for the mask."""
    nv, r, hit, got, done, cut, banned = advance_one(
        next_voxel, reward, collided, reached, terminal, voxel, action, steps, max_steps, bans)
    masked = filled[nv]
    if masked:
        action_mask_row(sensed_blocked, nv, banned, columns, mask_out, 0)
    return nv, r, hit, got, done, cut, banned, masked



@njit(cache=True)
def advance_autoreset(next_voxel: np.ndarray, reward: np.ndarray, collided: np.ndarray,
                      reached: np.ndarray, terminal: np.ndarray, sensed_blocked: np.ndarray,
                      voxel: np.ndarray, steps: np.ndarray, bans: np.ndarray,
                      start: np.ndarray, done: np.ndarray, actions: np.ndarray,
                      columns: np.ndarray, max_steps: int, out_reward: np.ndarray,
                      out_collided: np.ndarray, out_reached: np.ndarray,
                      out_terminated: np.ndarray, out_truncated: np.ndarray,
                      out_mask: np.ndarray) -> bool:
    """One step of a batch under Gymnasium's next-step autoreset, in one pass.

    A robot whose episode ended at the previous step (``done``) is put back at its
    ``start`` with a fresh budget and no bans, and reports reward 0 and no flags;
    every other robot takes action ``columns[actions[e]]`` by :func:`advance_one`.
    ``done`` becomes this step's terminated-or-truncated, and ``out_mask`` each
    robot's action mask (:func:`action_mask_row`) at its new voxel. Returns False,
    changing nothing, if an action lies outside ``0 .. len(columns) - 1``.
    """
    width = columns.shape[0]
    for e in range(voxel.shape[0]):
        if actions[e] < 0 or actions[e] >= width:
            return False
    for e in range(voxel.shape[0]):
        if done[e]:
            voxel[e] = start[e]
            steps[e] = 0
            bans[e] = 0
            out_reward[e] = 0.0
            out_collided[e] = out_reached[e] = out_terminated[e] = out_truncated[e] = False
            done[e] = False
        else:
            done[e] = _advance_robot(next_voxel, reward, collided, reached, terminal, voxel,
                                     steps, bans, e, columns[actions[e]], max_steps,
                                     out_reward, out_collided, out_reached, out_terminated,
                                     out_truncated)
        action_mask_row(sensed_blocked, voxel[e], bans[e], columns, out_mask, e)
    return True


def entry_point(kernel: Any, *example: Any) -> Callable[..., Any]:
    """The compiled code of the numba ``kernel`` for the argument types of ``example``,
    callable without numba's dispatch (which types every argument on every call).

    Only for hot paths whose argument types never change: the result must be called
    with arguments of exactly ``example``'s types (it converts them as compiled, it
    does not check them). Falls back to ``kernel`` itself if numba keys the compiled
    version differently.
    """
    types = tuple(numba.typeof(value) for value in example)
    kernel.compile(types)  # or load it from numba's cache (a no-op once compiled)
    compiled = kernel.overloads.get(types)
    return kernel if compiled is None else compiled.entry_point
