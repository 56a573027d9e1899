"""The trained generalist: greedy masked decisions, episodes on any task, batched evaluation.

>>> from quadnav.navigation import NavigationTask
>>> from quadnav.worlds import paper_world
>>> agent = GeneralistAgent(GeneralistNet())            # untrained weights
>>> episode = agent.run_episode(NavigationTask.from_world(paper_world()), max_steps=5)
>>> episode.voxel_path[0].tolist(), episode.steps <= 5
([2, 2, 2], True)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np

from quadnav.agents.generalist.exploration import _gain_of_move, _gains_serial, view_gains
from quadnav.agents.generalist.network import GeneralistNet
from quadnav.agents.generalist.planning import (
    _CERTIFIED_TOLERANCE,
    MAX_PENALTY_RADIUS,
    MAX_UNKNOWN_PENALTY,
    BeliefPlan,
    _certified_move,
    _claim_slabs,
    _prepare_search,
    _record,
    _search_targets,
    _write_delta,
    check_penalty,
    check_radius,
)
from quadnav.agents.generalist.settings import TrainingError
from quadnav.envs.belief import (
    BELIEF_OF_MOVE,
    MOVES,
    NUM_ACTIONS,
    OBS_SIZE,
    OWN_VISITS,
    VISIT_OF_MOVE,
)
from quadnav.envs.multiworld import _Robots
from quadnav.envs.pool import WorldPool
from quadnav.envs.tables import EnvArgumentError
from quadnav.planners._dstar_core import compute_shortest_path_to, settled_targets
from quadnav.processes import one_numba_thread
from quadnav.sensing import PAPER_RAY_RANGE

__all__ = ["DECISION_DEFAULTS", "EvaluationResult", "GeneralistAgent", "GeneralistEpisode",
           "check_decision_settings", "choose", "evaluate_policy", "known_free_moves"]


@dataclass(frozen=True)
class GeneralistEpisode:
    """One episode of the generalist on one task."""

    voxel_path: np.ndarray
    """``(steps + 1, 3)`` int64 voxels visited, start first (a bump repeats the voxel)."""
    steps: int
    """Moves made (collisions included)."""
    collisions: int
    """Moves that ran into an obstacle (the robot stayed)."""
    reached_goal: bool
    """Whether the goal voxel was reached within the budget."""
    decision_seconds: float
    """Total wall time of the decisions: sensing, belief update, network, argmax (s)."""
    proved_unreachable: bool = False
    """Whether the episode stopped because the belief plan proved the goal unreachable:
    cut off by voxels the robot knows are occupied, whatever the unknown ones hold."""

    @property
    def failure(self) -> str:
        """Why the goal was not reached: ``no path`` (proved unreachable), ``budget``; empty
        on success (the bench's ``failure`` column)."""
        return "" if self.reached_goal else "no path" if self.proved_unreachable else "budget"

    @property
    def cost(self) -> float:
        """Length of the path flown, voxels."""
        return float(np.linalg.norm(np.diff(self.voxel_path, axis=0), axis=1).sum())


@dataclass(frozen=True)
class EvaluationResult:
    """Per-world outcome of one greedy episode on each world of a pool."""

    reached: np.ndarray
    collisions: np.ndarray
    steps: np.ndarray
    cost: np.ndarray

    @property
    def strict_success(self) -> float:
        """Share of worlds where the goal was reached without a collision."""
        return float(np.mean(self.reached & (self.collisions == 0)))


_DEAD_END = 1000.0
"""``Δ`` of a move into a voxel the belief map cuts off from the goal (voxels)."""
DECISION_DEFAULTS: dict[str, Any] = {"revisit_penalty": 0.0, "plan_weight": 3.0,
                                     "known_free_moves": True, "gain_weight": 1.0,
                                     "edge_inference": True, "gain_onset": 0.2,
                                     "certified_route": True, "unknown_penalty": 40.0,
                                     "penalty_radius": 3, "loop_visits": 12}
"""The decision rule's settings where a weights file does not store them (the belief plan's
``μ = 3`` with the unknown penalty ``ρ = 40`` reaching 3 voxels, known-free moves with
edge inference, the
view gain's ``ν = 1`` and its onset ``0.2``: the best measured on the validation suites of
``benchmarks/tune_generalist_decision.py``; the certified route and the loop guard from
12 visits on: docs/design.md)."""
MAX_LOOP_VISITS = 16
"""The largest ``loop_visits``: the observation counts the robot's own visits up to 16."""


_FLAG_SETTINGS = ("known_free_moves", "edge_inference", "certified_route")
_INTEGER_SETTINGS = {"penalty_radius": (1, MAX_PENALTY_RADIUS), "loop_visits": (0, MAX_LOOP_VISITS)}
"""The integer settings and their ranges."""


def check_decision_settings(settings: dict[str, Any], source: str) -> None:
    """Refuse a weights file's decision settings (``source`` names it) that the rule cannot
    use: the weights and the onset must be finite numbers ≥ 0 (the unknown penalty at
    most :data:`~quadnav.agents.generalist.planning.MAX_UNKNOWN_PENALTY`), the penalty's
    reach an integer from 1 to
    :data:`~quadnav.agents.generalist.planning.MAX_PENALTY_RADIUS`, ``loop_visits`` one
    from 0 to :data:`MAX_LOOP_VISITS`, the switches true
    or false. Settings it does not name are training settings and are not checked
    here."""
    for name in DECISION_DEFAULTS:
        if name not in settings:
            continue
        value = settings[name]
        if name in _INTEGER_SETTINGS:
            low, high = _INTEGER_SETTINGS[name]
            if (isinstance(value, bool) or not isinstance(value, int)
                    or not low <= value <= high):
                raise TrainingError(f"{source}: decision setting {name} = {value!r}; "
                                    f"expected an integer from {low} to {high}")
        elif name in _FLAG_SETTINGS:
            if not isinstance(value, bool):
                raise TrainingError(f"{source}: decision setting {name} = {value!r}; "
                                    "expected true or false")
        elif (isinstance(value, bool) or not isinstance(value, (int, float))
              or not np.isfinite(value) or value < 0):
            raise TrainingError(f"{source}: decision setting {name} = {value!r}; "
                                "expected a finite number >= 0")
        elif name == "unknown_penalty" and value > MAX_UNKNOWN_PENALTY:
            raise TrainingError(f"{source}: decision setting {name} = {value!r}; expected at "
                                f"most {MAX_UNKNOWN_PENALTY:g} (larger penalties leave the "
                                "plan's rounding tolerance behind)")


def _edge_faces() -> np.ndarray:
    """``(26, 4)``: for an edge-diagonal move, the four moves whose targets share a face
    with its target (its two face moves and the two corner diagonals beside it: all on
    the 14 rays); −1 rows for the other moves."""
    index = {tuple(m): a for a, m in enumerate(MOVES.tolist())}
    faces = np.full((NUM_ACTIONS, 4), -1, dtype=np.int64)
    for a, m in enumerate(MOVES.tolist()):
        if sum(map(abs, m)) != 2:
            continue
        found = []
        for axis in range(3):
            for step in ((0,) if m[axis] else (-1, 1)):
                face = list(m)
                face[axis] = step
                found.append(index[tuple(face)])
        faces[a] = found
    return faces


_EDGE_FACES = _edge_faces()


def known_free_moves(obs: np.ndarray, pos: np.ndarray, goal: np.ndarray,
                     edge_inference: bool = False) -> np.ndarray:
    """``(n, 26)`` bool: each move's target is known free in the belief window, or the goal.

    With ``edge_inference``, an unknown edge-diagonal target whose four face neighbours
    around the robot (:func:`_edge_faces`, always sensed) are known free counts as free
    too: under the grid's occupancy rule only a block thinner than a voxel along the
    axis the move keeps can occupy it then (docs/design.md, the decision rule)."""
    free = np.empty((len(obs), NUM_ACTIONS), dtype=bool)
    _known_free_rows(np.asarray(obs, dtype=np.float32), np.asarray(pos, dtype=np.int64),
                     np.asarray(goal, dtype=np.int64), bool(edge_inference), free)
    return free


@numba.njit(cache=True)
def _known_free_rows(obs: np.ndarray, pos: np.ndarray, goal: np.ndarray, infer: bool,
                     free: np.ndarray) -> None:
    for e in range(obs.shape[0]):
        for a in range(NUM_ACTIONS):
            free[e, a] = (obs[e, BELIEF_OF_MOVE[a]] > 0.5
                          or (goal[e, 0] - pos[e, 0] == MOVES[a, 0]
                              and goal[e, 1] - pos[e, 1] == MOVES[a, 1]
                              and goal[e, 2] - pos[e, 2] == MOVES[a, 2]))
        if infer:
            for a in range(NUM_ACTIONS):
                if free[e, a] or _EDGE_FACES[a, 0] < 0 or obs[e, BELIEF_OF_MOVE[a]] != 0:
                    continue
                free[e, a] = (obs[e, BELIEF_OF_MOVE[_EDGE_FACES[a, 0]]] > 0.5
                              and obs[e, BELIEF_OF_MOVE[_EDGE_FACES[a, 1]]] > 0.5
                              and obs[e, BELIEF_OF_MOVE[_EDGE_FACES[a, 2]]] > 0.5
                              and obs[e, BELIEF_OF_MOVE[_EDGE_FACES[a, 3]]] > 0.5)


_NO_ROWS = np.zeros((0, NUM_ACTIONS))
_NO_FREE_ROWS = np.zeros((0, NUM_ACTIONS), dtype=bool)
"""The empty rows :func:`_choose_rows` takes for a term that is off."""


def choose(q: np.ndarray, obs: np.ndarray, mask: np.ndarray, revisit_penalty: float, *,
           plan_delta: np.ndarray | None = None, plan_weight: float = 0.0,
           known_free: np.ndarray | None = None, view_gain: np.ndarray | None = None,
           gain_weight: float = 0.0, loop_visits: int = 0) -> np.ndarray:
    """The decision rule: ``argmax_a q(a) − λ·visits(a) − μ·Δ(a) + ν·g(a)`` over the
    allowed moves.

    ``visits(a)`` is the robot's own count of visits to the move's target (capped at
    7, from the observation); ``λ = revisit_penalty`` breaks the loops a reactive
    policy falls into where the way on lies outside its window. ``Δ(a) = c(a) +
    Cb(s′_a) − Cb(s)`` (``plan_delta``, :class:`~quadnav.agents.generalist.planning.BeliefPlan`)
    is how much the move lengthens the optimistic route on the belief map, weighted
    by ``μ = plan_weight`` (``docs/design.md``, the decision rule). ``g(a)``
    (``view_gain``, :func:`~quadnav.agents.generalist.exploration.view_gains`) counts
    the rays from the move's target that would reveal an unknown voxel, weighted by
    ``ν = gain_weight``. With ``known_free`` (``(n, 26)`` bool: the target is known
    free, or the goal; :func:`known_free_moves`) a robot with an allowed known-free move
    takes no move into an unknown voxel, so it cannot collide (with edge inference:
    except at a block thinner than a voxel). With ``loop_visits`` ``K > 0``, the plan and
    known-free moves, the **loop guard** (:func:`_loop_guard`) acts on a robot whose own
    voxel it has visited ``K`` times or more. Ties go to the first move (a NaN value, from
    a robot the belief map cuts off from its goal, counts as the largest, as in
    ``np.argmax``). One numba pass over the rows; the arrays are not modified.
    """
    n = len(q)
    use_delta = bool(plan_weight) and plan_delta is not None
    use_gain = bool(gain_weight) and view_gain is not None
    out = np.empty(n, dtype=np.int64)
    _choose_rows(np.asarray(q, dtype=np.float32), np.asarray(obs, dtype=np.float32),
                 np.asarray(mask) != 0, np.float32(7.0 * revisit_penalty),
                 np.asarray(plan_delta, dtype=np.float64) if use_delta else _NO_ROWS,
                 float(plan_weight) if use_delta else 0.0,
                 np.asarray(known_free, dtype=bool) if known_free is not None
                 else _NO_FREE_ROWS,
                 np.asarray(view_gain, dtype=np.float64) if use_gain else _NO_ROWS,
                 float(gain_weight) if use_gain else 0.0, int(loop_visits), out)
    return out


@numba.njit(cache=True, inline="always")
def _first_argmax(values: np.ndarray) -> int:
    # np.argmax's choice: the first largest value, a NaN counting as the largest.
    best, best_value = 0, values[0]
    if not np.isnan(best_value):
        for a in range(1, values.shape[0]):
            v = values[a]
            if np.isnan(v):
                return a
            if v > best_value:
                best, best_value = a, v
    return best


@numba.njit(cache=True, inline="always")
def _sees(a: int, b: int) -> bool:
    # Whether a ray from move b's target meets move a's target at its first step: their
    # offset is one of the 14 rays' directions (a face's or a corner's).
    nonzero = 0
    for c in range(3):
        d = MOVES[a, c] - MOVES[b, c]
        if d < -1 or d > 1:
            return False
        nonzero += d != 0
    return nonzero == 1 or nonzero == 3


@numba.njit(cache=True)
def _loop_guard(delta: np.ndarray, candidate: np.ndarray, free: np.ndarray,
                ok: np.ndarray) -> None:
    """The loop guard for a robot that has stood on its voxel ``loop_visits`` times or more
    and has a known-free move (docs/design.md, the decision rule).

    ``ok`` holds the moves the known-free rule allows (the allowed known-free ones). The
    plan's wish is the first move of least ``Δ`` (``delta``) among the ``candidate``
    moves (allowed, and with an exact ``Δ``). When its target is unknown, which the
    known-free rule forbids, ``ok`` is narrowed to the moves whose targets see the
    wish's target on a ray; where no allowed move does, the wish itself is allowed."""
    wish, least = -1, np.inf
    for a in range(NUM_ACTIONS):
        if candidate[a] and delta[a] < least:
            wish, least = a, delta[a]
    if wish < 0 or free[wish]:
        return
    looks = False
    for b in range(NUM_ACTIONS):
        looks |= ok[b] and _sees(wish, b)
    if looks:
        for b in range(NUM_ACTIONS):
            ok[b] = ok[b] and _sees(wish, b)
    else:
        ok[wish] = True


@numba.njit(cache=True)
def _choose_rows(q: np.ndarray, obs: np.ndarray, allowed: np.ndarray, visit_weight: np.float32,
                 delta: np.ndarray, mu: float, free: np.ndarray, gain: np.ndarray, nu: float,
                 loop_visits: int, out: np.ndarray) -> None:
    # Per row, in the arithmetic of the numpy expressions this rule was first written
    # in: the visit term in float32, the plan and gain terms added in float64 and the
    # sum rounded to float32 after each.
    values = np.empty(NUM_ACTIONS, dtype=np.float32)
    ok = np.empty(NUM_ACTIONS, dtype=np.bool_)
    for e in range(q.shape[0]):
        safe_exists = False
        if free.shape[0]:
            for a in range(NUM_ACTIONS):
                if allowed[e, a] and free[e, a]:
                    safe_exists = True
                    break
        for a in range(NUM_ACTIONS):
            ok[a] = allowed[e, a] and (not safe_exists or free[e, a])
        if (loop_visits and safe_exists and delta.shape[0]
                and obs[e, OWN_VISITS] * 16 >= loop_visits):
            _loop_guard(delta[e], allowed[e], free[e], ok)
        for a in range(NUM_ACTIONS):
            v = q[e, a]
            if visit_weight != 0:
                v = v - visit_weight * obs[e, VISIT_OF_MOVE[a]]
            if delta.shape[0]:
                d = delta[e, a]
                v = np.float32(np.float64(v) - mu * (d if not d > _DEAD_END else _DEAD_END))
            if gain.shape[0]:
                v = np.float32(np.float64(v) + nu * gain[e, a])
            values[a] = v if ok[a] else -np.inf
        out[e] = _first_argmax(values)


@numba.njit(cache=True)
def _lone_choice(q: np.ndarray, obs: np.ndarray, mask: np.ndarray, visit_weight: np.float32,
                 delta: np.ndarray, mu: float, free_moves: bool, edge_inference: bool,
                 belief: np.ndarray, world: np.ndarray, pos: np.ndarray, goal: np.ndarray,
                 shapes: np.ndarray, ray_range: int, nu: float, weight: float,
                 loop_visits: int, gain: np.ndarray, free: np.ndarray,
                 out: np.ndarray) -> None:
    # GeneralistAgent.decide's rule for one robot in one call: the known-free moves,
    # the view gain weighted by ``weight`` (cast only where it is not 0) and
    # _choose_rows, with the arithmetic of the batch path's kernels and numpy steps.
    # ``gain`` and ``free`` are scratch rows; empty ``delta`` or ``nu = 0``: term off;
    # ``loop_visits`` the loop guard's (0: off; it needs ``delta`` and known-free moves).
    if free_moves:
        _known_free_rows(obs, pos, goal, edge_inference, free)
    gains = gain[:0]
    if nu != 0.0:
        gains = gain
        gain[:] = 0.0
        if weight > 0.0:
            _gains_serial(belief, world, pos, shapes, ray_range, np.ones(1, dtype=np.bool_),
                          gain)
            if weight != 1.0:
                gain *= weight
    _choose_rows(q, obs, mask != 0, visit_weight, delta, mu,
                 free if free_moves else free[:0], gains, nu, loop_visits, out)


def _q_rows(x: np.ndarray, w_window: np.ndarray, w_goal: np.ndarray, w_coarse: np.ndarray,
            bias: np.ndarray, w_hidden: np.ndarray, b_hidden: np.ndarray, w_out: np.ndarray,
            b_out: np.ndarray, split: int, fine: int) -> np.ndarray:
    """The network's forward pass in numpy: the window, goal and coarse parts' products
    summed, the biases, ReLU, the hidden layer, ReLU, the move values. The reference
    a batch's compiled pass (:func:`_q_runs`) is tested against."""
    h = x[:, :split] @ w_window
    h += x[:, split:fine] @ w_goal
    h += x[:, fine:] @ w_coarse
    return _trunk_rows(h, bias, w_hidden, b_hidden, w_out, b_out)


def _trunk_rows(h: np.ndarray, bias: np.ndarray, w_hidden: np.ndarray, b_hidden: np.ndarray,
                w_out: np.ndarray, b_out: np.ndarray) -> np.ndarray:
    # The references' rest after the first layer's products ``h`` (modified in place).
    h += bias
    np.maximum(h, 0.0, out=h)
    h = h @ w_hidden + b_hidden
    np.maximum(h, 0.0, out=h)
    out: np.ndarray = h @ w_out + b_out
    return out


def _q_rows_sparse(x: np.ndarray, w_first: np.ndarray, bias: np.ndarray, w_hidden: np.ndarray,
                   b_hidden: np.ndarray, w_out: np.ndarray, b_out: np.ndarray) -> np.ndarray:
    """:func:`_q_rows` with the first layer (the three parts' weights stacked, ``w_first``)
    summed over each row's non-zero inputs in index order: the reference of one row's
    compiled pass (:func:`_q_row`)."""
    h = np.zeros((x.shape[0], w_first.shape[1]), dtype=np.float32)
    for r in range(x.shape[0]):
        for i in np.flatnonzero(x[r]):
            h[r] += x[r, i] * w_first[i]
    return _trunk_rows(h, bias, w_hidden, b_hidden, w_out, b_out)


@numba.njit(cache=True)
def _q_row(x: np.ndarray, w_first: np.ndarray, bias: np.ndarray, w_hidden: np.ndarray,
           b_hidden: np.ndarray, w_out: np.ndarray, b_out: np.ndarray) -> np.ndarray:
    # _q_rows_sparse's sums and products in its order, compiled for one ``(1, n)`` row.
    # About a third of the 953 inputs are non-zero (unknown voxels, unvisited cells and
    # empty coarse blocks read 0), so the first layer reads a third of its 1 MB: one
    # decision's values took 11.6 µs instead of 20.6 µs with BLAS's matrix-vector
    # product. numba's np.dot calls BLAS as numpy's matmul does (the tests hold the
    # values equal).
    width = w_first.shape[1]
    acc = np.zeros(width, dtype=np.float32)
    row = x[0]
    for i in range(row.shape[0]):
        xi = row[i]
        if xi != 0.0:
            for j in range(width):
                acc[j] += xi * w_first[i, j]
    h = np.empty((1, width), dtype=np.float32)
    for j in range(width):
        h[0, j] = max(acc[j] + bias[j], np.float32(0.0))
    h = np.dot(h, w_hidden) + b_hidden
    h = np.maximum(h, np.float32(0.0))
    return np.dot(h, w_out) + b_out


@numba.njit(cache=True)
def _q_dense(x: np.ndarray, w_window: np.ndarray, w_goal: np.ndarray, w_coarse: np.ndarray,
             bias: np.ndarray, w_hidden: np.ndarray, b_hidden: np.ndarray, w_out: np.ndarray,
             b_out: np.ndarray, split: int, fine: int) -> np.ndarray:
    # _q_rows' products and sums in its order, compiled: numba's np.dot calls BLAS as
    # numpy's matmul does (the tests hold the values equal). For many rows the
    # matrix-matrix products are faster than summing each row's non-zero inputs.
    h = np.dot(np.ascontiguousarray(x[:, :split]), w_window)
    h += np.dot(np.ascontiguousarray(x[:, split:fine]), w_goal)
    h += np.dot(np.ascontiguousarray(x[:, fine:]), w_coarse)
    h += bias
    h = np.maximum(h, np.float32(0.0))
    h = np.dot(h, w_hidden) + b_hidden
    h = np.maximum(h, np.float32(0.0))
    return np.dot(h, w_out) + b_out


_BLAS: list[Any] = []


def _single_threaded_blas() -> Any:
    """A context holding every loaded BLAS library at one thread (threadpoolctl),
    the one numba's products call included (SciPy's, loaded here first)."""
    if not _BLAS:
        import scipy.linalg.cython_blas  # noqa: F401
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController().select(user_api="blas"))
    return _BLAS[0].limit(limits=1)


_RUN = 128
"""Rows per BLAS call of a batch (:meth:`GeneralistAgent.q_values`): a fixed cut, so
that a row's values never depend on the machine's thread count (each call streams
the 1 MB of weights once: 256 rows took 3.6-3.7 µs a row in runs of 128, 4.4 µs in
runs of 64)."""


@numba.njit(cache=True, parallel=True)
def _q_runs(x: np.ndarray, w_window: np.ndarray, w_goal: np.ndarray, w_coarse: np.ndarray,
            bias: np.ndarray, w_hidden: np.ndarray, b_hidden: np.ndarray, w_out: np.ndarray,
            b_out: np.ndarray, split: int, fine: int, run: int) -> np.ndarray:
    # _q_dense's products on runs of ``run`` rows (the last one shorter) side by side,
    # one single-threaded BLAS call per run on each of numba's threads: the batch's
    # products then share the threads that the env, the plan and the gain run on,
    # and no BLAS thread spins after its call while numba's wait for the cores.
    n = x.shape[0]
    out = np.empty((n, w_out.shape[1]), dtype=np.float32)
    for c in numba.prange((n + run - 1) // run):
        first, stop = c * run, min((c + 1) * run, n)
        out[first:stop] = _q_dense(x[first:stop], w_window, w_goal, w_coarse, bias, w_hidden,
                                   b_hidden, w_out, b_out, split, fine)
    return out


class _RuleSettings(NamedTuple):
    """The decision settings as the compiled rule reads them (:data:`DECISION_DEFAULTS`
    names them): the plan's ``μ``, the certified route, the unknown penalty ``ρ`` and its
    reach, the gain's onset, ``7λ`` (the visit term), known-free moves, edge inference,
    the gain's ``ν`` and the loop guard's ``loop_visits``."""

    mu: float
    certify: bool
    rho: float
    radius: int
    onset: float
    visit_weight: np.float32
    free_moves: bool
    edge_inference: bool
    nu: float
    loop_visits: int


@numba.njit(cache=True, inline="always")
def _move_value(q: np.ndarray, obs: np.ndarray, a: int, visit_weight: np.float32, d: float,
                mu: float, gain: float, use_gain: bool, nu: float) -> np.float32:
    # One move's value in _choose_rows' arithmetic, with the plan's term Δ = d.
    v = q[a]
    if visit_weight != 0:
        v = v - visit_weight * obs[VISIT_OF_MOVE[a]]
    v = np.float32(np.float64(v) - mu * (d if not d > _DEAD_END else _DEAD_END))
    if use_gain:
        v = np.float32(np.float64(v) + nu * gain)
    return v


_ROUNDS = 3
"""Searches a decision runs past its first two before it settles every candidate left
(:func:`_decide_robot`)."""
_BOUND_SLACK = 1e-9
"""Relative slack of the lower bounds of unsettled moves' ``Δ`` (rounding only)."""
_VALUE_SLACK = 1e-3
"""How far past the point where a candidate's bound would lose (voxels of ``Δ``) a decision
asks its search to go: float32 values round at about 10⁻⁴ of a thousand."""


@numba.njit(cache=True)
def _decide_robot(belief: np.ndarray, rays: np.ndarray, world: np.ndarray, pos: np.ndarray,
                  goal: np.ndarray, shapes: np.ndarray, fresh: np.ndarray, sl: Any,
                  expanded: np.ndarray, runs: np.ndarray, active: np.ndarray,
                  delta: np.ndarray, route: np.ndarray, cost: np.ndarray, certain: np.ndarray,
                  obs: np.ndarray, mask: np.ndarray, q_all: np.ndarray, rule: _RuleSettings,
                  ray_range: int, out: np.ndarray, e: int) -> int:
    """Robot ``e``'s move by the full rule of :meth:`GeneralistAgent.decide` with the
    settings ``rule`` (its plan on, ``μ > 0``), into ``out[e]``; returns 1 when its slabs
    are too short for its world (it is then left alone), else 0.

    The same move as the belief plan's update followed by :func:`choose`, with less
    search: the plan settles the robot's voxel, then its neighbours only as far as the
    decision needs them. A move whose target the search has not settled has ``Δ ≥ ρ·p +
    U.TopKey()₁ − km − Cb(s)`` (:func:`~quadnav.planners._dstar_core.compute_shortest_path_to`,
    ``give_up``); once that bound puts its value below the best settled move's, it
    cannot be chosen and its target is left. The certified route's first step takes
    only settled neighbours: a neighbour it leaves out has ``c + Cb > Cb(s)``
    (docs/design.md, the decision rule). ``delta[e]`` is exact at the settled targets;
    ``q_all[e]`` are the network's move values."""
    if not active[e]:
        return 0
    s = shapes[world[e]]
    if not _claim_slabs(sl, e, s, world[e], fresh):
        return 1
    certify, rho, radius, onset = rule.certify, rule.rho, rule.radius, rule.onset
    visit_weight, mu, nu = rule.visit_weight, rule.mu, rule.nu
    row, p, g_e = belief[e], pos[e], goal[e]
    st, before, went_on = _prepare_search(row, rays[e], s, p, g_e, fresh[e], sl, e, rho,
                                          radius, ray_range)
    fresh[e] = True
    runs[e] += not went_on
    targets, moves, n = _search_targets(st, s, p)
    targets = targets[:n]
    give_up = np.full(n, -np.inf)
    give_up[0] = np.inf  # the robot's voxel: always settled
    done = compute_shortest_path_to(st, targets, True, give_up)
    base = st.rhs[st.vertices[0]]
    km = st.km[0]
    if base < np.inf:
        # The ties: every neighbour that might continue an optimal route is settled or
        # bounded above Cb(s), as the certified route's first step needs.
        budget = base + _CERTIFIED_TOLERANCE * max(1.0, base)
        give_up[1:] = budget + km
    else:
        give_up[:] = np.inf  # cut off: every value as the full rule has it (NaN)
    done += compute_shortest_path_to(st, targets, True, give_up)
    base = _record(st, s, p, went_on, before, delta[e], route[e], cost, e, rho)
    settled = np.empty(n, dtype=np.bool_)
    top1 = settled_targets(st, targets, settled)
    target_of = np.full(NUM_ACTIONS, -1, dtype=np.int64)
    for i in range(1, n):
        target_of[moves[i]] = i
    if certify:
        first_ok = np.ones(NUM_ACTIONS, dtype=np.bool_)
        for a in range(NUM_ACTIONS):
            first_ok[a] = target_of[a] < 0 or settled[target_of[a]]
        certain[e] = _certified_move(st, row, s, p, g_e, base, first_ok)
        if certain[e] >= 0:
            out[e] = certain[e]
            expanded[e] += done
            return 0
    else:
        certain[e] = -1
    # The rule (_lone_choice, _choose_rows), its values computed as there.
    q, o = q_all[e], obs[e]
    weight = 1.0
    if onset:
        weight = min(1.0, route[e, 1] / max(route[e, 0], 1.0) / onset)
    use_gain = nu != 0.0
    free = np.zeros((1, NUM_ACTIONS), dtype=np.bool_)
    if rule.free_moves:
        _known_free_rows(obs[e:e + 1], pos[e:e + 1], goal[e:e + 1], rule.edge_inference, free)
    ok = np.empty(NUM_ACTIONS, dtype=np.bool_)
    safe_exists = False
    for a in range(NUM_ACTIONS):
        ok[a] = mask[e, a] != 0
        safe_exists |= ok[a] and free[0, a]
    if safe_exists:
        for a in range(NUM_ACTIONS):
            ok[a] = ok[a] and free[0, a]
        if rule.loop_visits and o[OWN_VISITS] * 16 >= rule.loop_visits:
            # The wish among the settled moves: every move of Δ within the ties is one.
            candidate = np.zeros(NUM_ACTIONS, dtype=np.bool_)
            for a in range(NUM_ACTIONS):
                candidate[a] = mask[e, a] != 0 and target_of[a] >= 0 and settled[target_of[a]]
            _loop_guard(delta[e], candidate, free[0], ok)
    gain = np.zeros(NUM_ACTIONS)
    for a in range(NUM_ACTIONS):
        if ok[a] and use_gain and weight > 0.0:
            gain[a] = _gain_of_move(row, s[0], s[1], s[2], p[0] + MOVES[a, 0],
                                    p[1] + MOVES[a, 1], p[2] + MOVES[a, 2], ray_range)
            if weight != 1.0:
                gain[a] *= weight
    values = np.full(NUM_ACTIONS, -np.inf, dtype=np.float32)
    py, pz = s[1] + 2, s[2] + 2
    s_start = st.vertices[0]
    slack = _BOUND_SLACK * max(1.0, base)
    for r in range(_ROUNDS + 1):  # the last only reads the values the one before settled
        best = -np.inf
        for a in range(NUM_ACTIONS):
            i = target_of[a]
            if ok[a] and (i < 0 or settled[i]):
                values[a] = _move_value(q, o, a, visit_weight, delta[e, a], mu, gain[a],
                                        use_gain, nu)
                if values[a] > best:
                    best = values[a]
        more = False
        for a in range(NUM_ACTIONS):
            i = target_of[a]
            if not ok[a] or i < 0 or settled[i]:
                continue
            t = s_start + (MOVES[a, 0] * py + MOVES[a, 1]) * pz + MOVES[a, 2]
            bound = rho * st.penalty[t] + top1 - km - base - slack
            if _move_value(q, o, a, visit_weight, bound, mu, gain[a], use_gain, nu) < best:
                give_up[i] = -np.inf  # it cannot win: left unsettled
                values[a] = -np.inf
                continue
            more = True
            if r >= _ROUNDS - 1 or not best > -np.inf:
                give_up[i] = np.inf
            else:  # far enough that its bound loses, and a little more
                need = (np.float64(q[a]) - np.float64(visit_weight) * o[VISIT_OF_MOVE[a]]
                        + nu * gain[a] - best) / mu + _VALUE_SLACK
                give_up[i] = base + km + need - rho * st.penalty[t] + slack
        if not more or r == _ROUNDS:
            break
        for i in range(1, n):
            if settled[i]:
                give_up[i] = -np.inf
        done += compute_shortest_path_to(st, targets, True, give_up)
        top1 = settled_targets(st, targets, settled)
        _write_delta(st, s, p, delta[e], rho, base)
    expanded[e] += done
    out[e] = _first_argmax(values)
    return 0


@numba.njit(cache=True, parallel=True)
def _decide_batch(belief: np.ndarray, rays: np.ndarray, world: np.ndarray, pos: np.ndarray,
                  goal: np.ndarray, shapes: np.ndarray, fresh: np.ndarray, sl: Any,
                  expanded: np.ndarray, runs: np.ndarray, active: np.ndarray,
                  delta: np.ndarray, route: np.ndarray, cost: np.ndarray, certain: np.ndarray,
                  obs: np.ndarray, mask: np.ndarray, q_all: np.ndarray, rule: _RuleSettings,
                  ray_range: int, out: np.ndarray, short: np.ndarray) -> bool:
    # _decide_robot for every robot; whether some robot's slabs were too short. A
    # parallel loop serves a lone robot too (see planning._update_batch).
    for e in numba.prange(belief.shape[0]):
        short[e] = _decide_robot(belief, rays, world, pos, goal, shapes, fresh, sl, expanded,
                                 runs, active, delta, route, cost, certain, obs, mask, q_all,
                                 rule, ray_range, out, e)
    return bool(short.any())


class GeneralistAgent:
    """Greedy, masked decisions of a :class:`GeneralistNet` (moves known to be blocked
    are never chosen)."""

    def __init__(self, net: GeneralistNet, settings: dict[str, Any] | None = None) -> None:
        self.net = net.eval()
        self.settings = dict(settings or {})
        self._cached_rule: tuple[tuple[Any, ...], _RuleSettings] | None = None
        self._spare_plans: list[BeliefPlan] = []
        """Single-robot plans of finished episodes, whose slabs the next ones reuse
        (:meth:`run_episode`)."""
        # Decisions run in numpy: a forward pass of one observation takes ~20 µs instead
        # of torch's ~100 µs call overhead, and batches use the same arithmetic.
        w = {k: v.detach().numpy().astype(np.float32) for k, v in net.state_dict().items()}
        self._w_window, self._b_window = w["window.weight"].T.copy(), w["window.bias"]
        self._w_goal, self._b_goal = w["goal.weight"].T.copy(), w["goal.bias"]
        self._w_hidden, self._b_hidden = w["trunk.1.weight"].T.copy(), w["trunk.1.bias"]
        self._w_out, self._b_out = w["trunk.3.weight"].T.copy(), w["trunk.3.bias"]
        self._w_coarse, self._b_coarse = w["coarse.weight"].T.copy(), w["coarse.bias"]
        self._w_first = np.ascontiguousarray(np.vstack([self._w_window, self._w_goal,
                                                        self._w_coarse]))
        self._split = self._w_window.shape[0]
        self._fine = self._split + self._w_goal.shape[0]
        self._bias = self._b_window + self._b_goal + self._b_coarse

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """``(n, 26)`` move values of ``(n, OBS_SIZE)`` observations (float32).

        One row (a single robot's decision) goes through one compiled call
        (:func:`_q_row`), whose first layer sums only the row's non-zero inputs. A batch
        is cut into runs of :data:`_RUN` rows shared out among numba's threads
        (:func:`_q_runs`): with BLAS limited to one thread, as the batched loops run
        it, 256 rows took 3.8 µs a row on 2 cores instead of numpy's 5.5 µs on one."""
        x = np.ascontiguousarray(obs, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != OBS_SIZE:
            # The compiled products would fail with an unreadable error.
            raise EnvArgumentError(f"observations must have shape (n, {OBS_SIZE}), "
                                   f"got {x.shape}")
        if len(x) == 1:
            row: np.ndarray = _q_row(x, self._w_first, self._bias, self._w_hidden,
                                     self._b_hidden, self._w_out, self._b_out)
            return row
        weights = (self._w_window, self._w_goal, self._w_coarse, self._bias, self._w_hidden,
                   self._b_hidden, self._w_out, self._b_out, self._split, self._fine)
        # Inside numba's threads (OpenMP) each BLAS call must stay on its caller's
        # thread: OpenBLAS threads of its own there warn that the program may hang,
        # and took 7.8k decisions/s instead of 55k in a test run. BLAS is held at one
        # thread for the call (12 µs) and given back its own count.
        with _single_threaded_blas():
            out: np.ndarray = _q_runs(x, *weights, _RUN)
        return out

    def setting(self, name: str) -> Any:
        """A decision setting: the stored one, else :data:`DECISION_DEFAULTS`."""
        return self.settings.get(name, DECISION_DEFAULTS[name])

    def act(self, obs: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Reactive greedy moves for ``(n, OBS_SIZE)`` observations and ``(n, 26)`` masks
        (int64 ``(n,)``): :func:`choose` with the run's revisit penalty, without the
        belief plan (which needs the robots' belief rows: :meth:`decide`)."""
        return choose(self.q_values(obs), obs, mask, float(self.setting("revisit_penalty")))

    def decide(self, robots: _Robots, plan: BeliefPlan, active: np.ndarray | None = None
               ) -> np.ndarray:
        """Greedy moves of ``robots`` by the full rule of :func:`choose`: revisit penalty,
        the belief plan ``plan`` (brought up to date here, for the ``active`` robots),
        the view gain and known-free moves; with ``certified_route``, a robot whose plan
        certifies a known-free route as short as the plan's own takes its move
        (:attr:`BeliefPlan.certain`).

        With ``gain_onset`` ``κ > 0`` a robot's view gain is weighted by ``min(1,
        surprise / κ)`` (:meth:`BeliefPlan.surprise`): nothing where the world has
        proved as open as the plan assumed, in full once the optimistic route has
        proved ``κ`` longer than it first seemed (docs/design.md, the decision rule)."""
        if len(robots.state.pos) == 1 and active is None:
            return self._decide_lone(robots, plan)
        rule = self._rule_settings()
        if rule.mu:
            return self._decide_planned(robots, plan, active, rule, self.q_values(robots.obs))
        # Without the plan: the network, the visit term, known-free moves and the gain.
        st = robots.state
        gain = None
        if rule.nu:
            run = np.ones(len(st.pos), dtype=bool) if active is None else active
            gain = view_gains(st.belief, st.world, st.pos, robots.pool.arrays.shape,
                              plan.ray_range, run, np.zeros((len(st.pos), NUM_ACTIONS)))
        free = (known_free_moves(robots.obs, st.pos, st.goal, rule.edge_inference)
                if rule.free_moves else None)
        return choose(self.q_values(robots.obs), robots.obs, robots.mask,
                      float(self.setting("revisit_penalty")), known_free=free, view_gain=gain,
                      gain_weight=rule.nu)

    def _decide_planned(self, robots: _Robots, plan: BeliefPlan, active: np.ndarray | None,
                        rule: _RuleSettings, q: np.ndarray) -> np.ndarray:
        # The rule with the plan, for every robot in one compiled pass (_decide_robot):
        # the plan's search, the certified route, the gain and the masked argmax, with
        # the network's values ``q`` computed before.
        st = robots.state
        shapes = np.ascontiguousarray(robots.pool.arrays.shape, dtype=np.int64)
        plan.use_penalty(rule.rho, rule.radius)
        run = np.ones(len(st.pos), dtype=bool) if active is None else np.asarray(active, bool)
        out = np.zeros(len(st.pos), dtype=np.int64)
        args = (st.belief, st.rays, st.world, st.pos, st.goal, shapes, plan.fresh, plan.slabs,
                plan.expanded, plan.runs, run, plan.delta, plan.route, plan.cost, plan.certain,
                robots.obs, robots.mask, q, rule, int(plan.ray_range), out,
                np.zeros(len(st.pos), np.int8))
        if _decide_batch(*args):
            # Some robot's world outgrew its slabs: lay them all out again.
            args = (*args[:7], plan.lay_out(shapes[st.world]), *args[8:])
            _decide_batch(*args)
        return out

    def _rule_settings(self) -> _RuleSettings:
        # The settings as the compiled rule reads them, resolved again only when they change.
        key = tuple(self.settings.items())
        cached = self._cached_rule
        if cached is not None and cached[0] == key:
            return cached[1]
        rule = _RuleSettings(
            mu=float(self.setting("plan_weight")),
            certify=bool(self.setting("certified_route")),
            rho=check_penalty(self.setting("unknown_penalty")),
            radius=check_radius(self.setting("penalty_radius")),
            onset=float(self.setting("gain_onset")),
            visit_weight=np.float32(7.0 * float(self.setting("revisit_penalty"))),
            free_moves=bool(self.setting("known_free_moves")),
            edge_inference=bool(self.setting("edge_inference")),
            nu=float(self.setting("gain_weight")),
            loop_visits=self._loop_visits())
        self._cached_rule = (key, rule)
        return rule

    def _loop_visits(self) -> int:
        # Checked as a weights file's is: a negative value would turn the guard on everywhere.
        value = self.setting("loop_visits")
        check_decision_settings({"loop_visits": value}, "decision settings")
        return int(value)

    def _decide_lone(self, robots: _Robots, plan: BeliefPlan) -> np.ndarray:
        # decide() for a lone robot, with the settings resolved once (_rule_settings) and the
        # network's compiled row (_q_row): with the plan, one compiled pass
        # (_decide_planned); without, the rule in one call (_lone_choice).
        obs = robots.obs
        q = _q_row(obs, self._w_first, self._bias, self._w_hidden, self._b_hidden,
                   self._w_out, self._b_out)
        rule = self._rule_settings()
        if rule.mu:
            return self._decide_planned(robots, plan, None, rule, q)
        st = robots.state
        out = np.empty(1, dtype=np.int64)
        _lone_choice(q, obs, robots.mask, rule.visit_weight, _NO_ROWS, 0.0, rule.free_moves,
                     rule.edge_inference, st.belief, st.world, st.pos, st.goal,
                     np.ascontiguousarray(robots.pool.arrays.shape, dtype=np.int64),
                     int(plan.ray_range), rule.nu, 1.0, 0, np.empty((1, NUM_ACTIONS)),
                     np.empty((1, NUM_ACTIONS), dtype=bool), out)
        return out

    def warm_up(self) -> None:
        """Load (or compile) the numba kernels once, so that no decision time counts it."""
        occupied = np.zeros((3, 3, 3), dtype=bool)
        grid = type("Grid", (), {"occupied": occupied})()
        task = type("Task", (), {"grid": grid, "start": (0, 0, 0), "goal": (2, 2, 2)})()
        # In this open box every route is certified at once, which skips the network and
        # the rest of the rule: one episode without the certified route loads them too.
        settings = self.settings
        self.settings = {**settings, "certified_route": False}
        try:
            self.run_episode(task, 2)
        finally:
            self.settings = settings
        self.run_episode(task, 2)

    def run_episode(self, task: Any, max_steps: int) -> GeneralistEpisode:
        """Fly one episode on ``task`` (a :class:`~quadnav.navigation.NavigationTask`:
        its grid, start and goal); a collision leaves the robot in place and counts.

        One robot runs on one thread (numba's and BLAS's): there is nothing to share
        out, and several episodes run side by side (``quadnav bench --jobs 2``) then
        do not wait on each other's threads. With two threads each, two such episodes
        took 5-8 ms a decision on 2 cores instead of 0.14 ms."""
        from threadpoolctl import threadpool_limits

        with one_numba_thread(), threadpool_limits(limits=1, user_api="blas"):
            return self._run_episode(task, max_steps)

    def _run_episode(self, task: Any, max_steps: int) -> GeneralistEpisode:
        pool = WorldPool.from_grids([task.grid.occupied], [task.start], [task.goal])
        ray_range = int(getattr(getattr(task, "sensor", None), "max_range", PAPER_RAY_RANGE))
        robots = _Robots(pool, 1, "stay", max(int(max_steps), 1), ray_range, 100.0)
        # A fresh search writes every voxel's record of its slab; on new memory that is
        # a page fault per 4 KB (2 ms of a large world's first step), so the slabs of an
        # earlier episode are reused. Popped, so episodes on other threads take others.
        spares = self._spare_plans
        plan = spares.pop() if spares else BeliefPlan(1, ray_range)
        try:
            return self._fly(robots, plan, ray_range, task, max_steps)
        finally:
            if len(spares) < 4:
                spares.append(plan)

    def _fly(self, robots: _Robots, plan: BeliefPlan, ray_range: int, task: Any,
             max_steps: int) -> GeneralistEpisode:
        plan.reset()
        plan.ray_range = ray_range
        path = [tuple(int(c) for c in task.start)]
        collisions = 0
        unreachable = False
        begin = time.perf_counter()
        robots.reset(0, np.random.default_rng(0), {"world": 0})
        # A robot that starts on its goal has arrived: no move is made.
        reached = tuple(int(c) for c in task.start) == tuple(int(c) for c in task.goal)
        for _ in range(0 if reached else int(max_steps)):
            moves = self.decide(robots, plan)
            if plan.cut_off()[0]:  # never while the plan is off: its rows stay 0
                unreachable = True
                break
            robots.step(moves)
            collisions += int(robots.collided[0])
            p = robots.state.pos[0]
            path.append((int(p[0]), int(p[1]), int(p[2])))
            if robots.reached[0]:
                reached = True
                break
        elapsed = time.perf_counter() - begin
        return GeneralistEpisode(np.array(path, dtype=np.int64).reshape(-1, 3), len(path) - 1,
                                 collisions, reached, elapsed, unreachable)

    def evaluate(self, pool: WorldPool, max_steps: int = 500,
                 ray_range: int = PAPER_RAY_RANGE) -> EvaluationResult:
        """One greedy episode per world of ``pool`` (from its start), all in one batch, by
        the full rule (:meth:`decide`)."""
        plan = BeliefPlan(len(pool), ray_range)
        return _rollout(lambda robots, active: self.decide(robots, plan, active), pool,
                        max_steps, ray_range, plan)


def evaluate_policy(act: Callable[[np.ndarray, np.ndarray], np.ndarray], pool: WorldPool,
                    max_steps: int = 500, ray_range: int = PAPER_RAY_RANGE) -> EvaluationResult:
    """One episode of the policy ``act(obs, mask) -> moves`` on each world of ``pool``
    (from its start, collisions leave the robot in place), all robots in one batch."""
    return _rollout(lambda robots, _: act(robots.obs, robots.mask), pool, max_steps,
                    ray_range)


def _rollout(decide: Callable[[_Robots, np.ndarray], np.ndarray], pool: WorldPool, max_steps: int,
             ray_range: int, plan: BeliefPlan | None = None) -> EvaluationResult:
    # numpy's BLAS threads spin for a while after each product (the network's); numba's
    # parallel kernels of the env and the plan then share the cores with them and ran
    # 3-10x slower (benchmarks/bench_generalist.py decisions). One BLAS thread gives the
    # same products: the batch's rows are split between threads, never a dot product.
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _rollout_batch(decide, pool, max_steps, ray_range, plan)


def _rollout_batch(decide: Callable[[_Robots, np.ndarray], np.ndarray], pool: WorldPool,
                   max_steps: int, ray_range: int, plan: BeliefPlan | None) -> EvaluationResult:
    # ``plan``: the decisions' belief plan; a robot it proves cut off from its goal stops.
    n = len(pool)
    robots = _Robots(pool, n, "stay", max_steps, ray_range, 100.0)
    rng = np.random.default_rng(0)
    for e in range(n):
        robots.reset(e, rng, {"world": e})
    # A robot that starts on its goal has arrived: no move is made.
    reached = np.all(pool.arrays.start[:n] == pool.arrays.goal[:n], axis=1)
    active = ~reached
    collisions = np.zeros(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    cost = np.zeros(n, dtype=np.float64)
    for _ in range(max_steps):
        before = robots.state.pos.copy()
        moves = np.asarray(decide(robots, active), dtype=np.int64)
        if plan is not None:
            active &= ~plan.cut_off()
            if not active.any():
                break
        robots.step(moves)
        moved = np.linalg.norm(robots.state.pos - before, axis=1)
        collisions += active & robots.collided
        steps += active
        cost += np.where(active, moved, 0.0)
        newly = active & robots.reached
        reached |= newly
        active &= ~newly
        if not active.any():
            break
    return EvaluationResult(reached, collisions, steps, cost)
