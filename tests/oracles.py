"""Independent reference implementations used by the tests (slow, obvious, loop-based)."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np

from quadnav.worlds import World

OFFSETS = [o for o in itertools.product((-1, 0, 1), repeat=3) if o != (0, 0, 0)]


def grid_graph(occupied: np.ndarray) -> nx.Graph:
    """The 26-connected graph of the free voxels, edge weight = step length."""
    graph = nx.Graph()
    shape = occupied.shape
    for index in zip(*np.nonzero(~occupied), strict=True):
        graph.add_node(tuple(int(i) for i in index))
    for node in list(graph.nodes):
        for off in OFFSETS:
            nb = (node[0] + off[0], node[1] + off[1], node[2] + off[2])
            if all(0 <= nb[k] < shape[k] for k in range(3)) and not occupied[nb]:
                graph.add_edge(node, nb, weight=math.sqrt(sum(o * o for o in off)))
    return graph


def naive_occupancy(world: World, resolution: float, margin: float) -> np.ndarray:
    """The box-distance rule, one voxel at a time; a voxel whose centre lies beyond the
    world's bounds is occupied."""
    size = world.upper - world.lower
    shape = tuple(math.ceil(s / resolution - 1e-9) for s in size)
    occupied = np.zeros(shape, dtype=bool)
    for index in itertools.product(*(range(n) for n in shape)):
        vlo = world.lower + np.array(index) * resolution
        vhi = vlo + resolution
        if np.any(vlo + resolution / 2 > world.upper + 1e-9):
            occupied[index] = True
            continue
        for block in world.blocks:
            gap = np.maximum(0.0, np.maximum(block.lower - vhi, vlo - block.upper))
            if math.sqrt(float(gap @ gap)) <= margin + 1e-9:
                occupied[index] = True
                break
    return occupied


def naive_rays(occupied: np.ndarray, index: tuple[int, int, int], directions: np.ndarray,
               max_range: int) -> list[int]:
    """March each ray one voxel at a time."""
    readings = []
    for direction in directions:
        reading = 0
        for step in range(1, max_range + 1):
            p = np.array(index) + step * direction
            if np.any(p < 0) or np.any(p >= occupied.shape) or occupied[tuple(p)]:
                reading = step
                break
        readings.append(reading)
    return readings


def reference_choose(q: np.ndarray, obs: np.ndarray, mask: np.ndarray, revisit_penalty: float,
                     plan_delta: np.ndarray | None = None, plan_weight: float = 0.0,
                     known_free: np.ndarray | None = None, view_gain: np.ndarray | None = None,
                     gain_weight: float = 0.0, loop_visits: int = 0) -> np.ndarray:
    """The generalist's decision rule in whole-array numpy (its first implementation),
    with the loop guard written out move by move."""
    from quadnav.envs.belief import MOVES, OWN_VISITS, VISIT_OF_MOVE

    q = np.array(q, dtype=np.float32)
    if revisit_penalty:
        q -= (7.0 * revisit_penalty) * np.asarray(obs)[:, VISIT_OF_MOVE]
    if plan_weight and plan_delta is not None:
        q -= plan_weight * np.minimum(plan_delta, 1000.0)
    if gain_weight and view_gain is not None:
        q += gain_weight * view_gain
    allowed = np.asarray(mask) != 0
    mask_allowed = allowed
    if known_free is not None:
        safe = allowed & known_free
        allowed = np.where(safe.any(axis=1, keepdims=True), safe, allowed)
        if loop_visits and plan_weight and plan_delta is not None:
            looping = safe.any(axis=1) & (np.asarray(obs)[:, OWN_VISITS] * 16 >= loop_visits)
            for e in np.flatnonzero(looping):
                d = np.asarray(plan_delta[e], dtype=float)
                d = np.where(mask_allowed[e] & ~np.isnan(d), d, np.inf)
                if not np.any(d < np.inf):
                    continue
                wish = int(np.argmin(d))  # the plan's wish; its target unknown below
                if known_free[e, wish]:
                    continue
                offsets = MOVES[wish] - MOVES  # from each move's target to the wish's
                on_ray = (np.abs(offsets).max(axis=1) <= 1) & np.isin(
                    np.count_nonzero(offsets, axis=1), (1, 3))
                if (allowed[e] & on_ray).any():
                    allowed[e] &= on_ray  # look at it from a known-free voxel
                else:
                    allowed[e, wish] = True  # no such voxel: try it
    q[~allowed] = -np.inf
    return np.argmax(q, axis=1).astype(np.int64)


def reference_decide(agent, robots, plan, active=None) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The generalist's full rule by its parts, as decide() ran it before its compiled
    pass: the plan's update with every target settled (``plan.update``), the view gain,
    known-free moves, :func:`choose` on the network's values, and the certified moves
    taken."""
    from quadnav.agents.generalist.agent import choose, known_free_moves
    from quadnav.agents.generalist.exploration import view_gains

    st = robots.state
    shapes = robots.pool.arrays.shape
    mu = float(agent.setting("plan_weight"))
    certify = bool(agent.setting("certified_route"))
    delta = plan.update(st, shapes, active, certify, float(agent.setting("unknown_penalty")),
                        int(agent.setting("penalty_radius")))
    certain = plan.certain if certify else None
    nu = float(agent.setting("gain_weight"))
    gain = None
    if nu:
        run = np.ones(len(st.pos), dtype=bool) if active is None else active
        if certain is not None:
            run = run & (certain < 0)
        onset = float(agent.setting("gain_onset"))
        weight = None
        if onset:
            weight = np.minimum(1.0, plan.surprise() / onset)
            run = run & (weight > 0.0)
        gain = view_gains(st.belief, st.world, st.pos, shapes, plan.ray_range, run,
                          np.zeros((len(st.pos), 26)))
        if weight is not None:
            gain *= weight[:, None]
    free = (known_free_moves(robots.obs, st.pos, st.goal, agent.setting("edge_inference"))
            if agent.setting("known_free_moves") else None)
    moves = choose(agent.q_values(robots.obs), robots.obs, robots.mask,
                   float(agent.setting("revisit_penalty")), plan_delta=delta, plan_weight=mu,
                   known_free=free, view_gain=gain, gain_weight=nu,
                   loop_visits=int(agent.setting("loop_visits")))
    if certain is not None:
        moves = np.where(certain >= 0, certain, moves)
    return moves
