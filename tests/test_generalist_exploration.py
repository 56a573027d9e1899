"""The generalist's view gain: the rays from each move's target that would reveal an
unknown voxel, read from belief rows only; and its term in the decision rule."""

from __future__ import annotations

import numpy as np
import pytest

from quadnav.agents.generalist import load_generalist
from quadnav.agents.generalist.agent import choose
from quadnav.agents.generalist.exploration import view_gains
from quadnav.agents.generalist.planning import BeliefPlan
from quadnav.envs.belief import FREE, MOVES, NUM_ACTIONS, OBS_SIZE, OCCUPIED, UNKNOWN
from quadnav.envs.multiworld import _Robots
from quadnav.envs.pool import WorldPool
from quadnav.sensing import RAY_DIRECTIONS
from quadnav.worldgen.families import world_suite


def _reference(belief: np.ndarray, shape: tuple[int, int, int], pos: np.ndarray,
               ray_range: int) -> np.ndarray:
    """The gain by its definition, one ray at a time."""
    grid = (belief[: int(np.prod(shape))] & 3).reshape(shape)
    out = np.zeros(NUM_ACTIONS)
    for a, move in enumerate(MOVES):
        t = pos + move
        if np.any(t < 0) or np.any(t >= shape) or grid[tuple(t)] == OCCUPIED:
            continue
        for d in RAY_DIRECTIONS:
            for k in range(1, ray_range + 1):
                v = t + k * d
                if np.any(v < 0) or np.any(v >= shape):
                    break
                if grid[tuple(v)] == UNKNOWN:
                    out[a] += 1
                    break
                if grid[tuple(v)] == OCCUPIED:
                    break
    return out


@pytest.mark.parametrize("robots", [3, 40])  # the serial and the parallel kernel
def test_view_gains_follow_their_definition(robots: int) -> None:
    rng = np.random.default_rng(robots)
    shapes = np.array([[9, 7, 5], [6, 6, 4]])
    world = rng.integers(0, 2, robots)
    belief = np.zeros((robots, 9 * 7 * 5), dtype=np.uint8)
    pos = np.zeros((robots, 3), dtype=np.int64)
    for e in range(robots):
        size = int(np.prod(shapes[world[e]]))
        codes = rng.choice([UNKNOWN, FREE, OCCUPIED], size=size, p=[0.3, 0.6, 0.1])
        belief[e, :size] = codes | (rng.integers(0, 8, size) << 2)  # visit bits are ignored
        pos[e] = [rng.integers(n) for n in shapes[world[e]]]
    active = rng.random(robots) < 0.8
    out = np.full((robots, NUM_ACTIONS), -7.0)
    view_gains(belief, world, pos, shapes, 3, active, out)
    for e in range(robots):
        if active[e]:
            expected = _reference(belief[e], tuple(shapes[world[e]]), pos[e], 3)
            np.testing.assert_array_equal(out[e], expected)
        else:
            assert np.all(out[e] == -7.0)  # inactive rows are left alone


def test_the_gain_term_breaks_ties_towards_moves_that_see_more() -> None:
    q = np.zeros((1, NUM_ACTIONS))
    obs = np.zeros((1, OBS_SIZE), dtype=np.float32)
    mask = np.ones((1, NUM_ACTIONS), dtype=np.int8)
    gain = np.zeros((1, NUM_ACTIONS))
    gain[0, 5] = 3.0
    assert choose(q.copy(), obs, mask, 0.0, view_gain=gain, gain_weight=0.5)[0] == 5
    assert choose(q.copy(), obs, mask, 0.0, view_gain=gain, gain_weight=0.0)[0] == 0
    mask[0, 5] = 0  # a known-blocked move stays out, whatever it would show
    assert choose(q.copy(), obs, mask, 0.0, view_gain=gain, gain_weight=0.5)[0] != 5


def test_the_agent_with_the_gain_stays_collision_free_and_deterministic() -> None:
    world = world_suite(1, family="floors", size="paper", seed=5)[0]
    pool = WorldPool.from_worlds([world])
    agent = load_generalist("default")
    agent.settings["gain_weight"] = 0.5
    runs = []
    for _ in range(2):
        r = agent.evaluate(pool, max_steps=500)
        runs.append((r.reached.copy(), r.steps.copy(), r.cost.copy()))
        assert r.collisions[0] == 0 and r.reached[0]
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    # The gain reads only belief rows: its robots' decisions use no true map.
    robots = _Robots(pool, 1, "stay", 10, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    moves = agent.decide(robots, BeliefPlan(1, 20))
    assert moves.shape == (1,) and 0 <= moves[0] < NUM_ACTIONS


def _walk(occ: np.ndarray, start: tuple[int, int, int], goal: tuple[int, int, int],
          actions: np.ndarray) -> tuple[BeliefPlan, float]:
    """Fly ``actions`` (collisions stay) with the plan updated each step; returns the
    plan and ``cost flown + Cb(end) − Cb(start) − Σ_t Δ_t(a_t)`` (its detours from the
    optimistic route at the time), the rise of the route its own moves do not explain."""
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", len(actions) + 1, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    plan = BeliefPlan(1, 20)
    first = own = flown = 0.0
    for t, a in enumerate(actions):
        delta = plan.update(robots.state, pool.arrays.shape)[0].copy()
        cb = plan.values(0, occ.shape)
        p = robots.state.pos[0].copy()
        if t == 0:
            first = float(cb[tuple(p)])
        robots.step(np.array([a]))
        if not np.array_equal(robots.state.pos[0], p):
            flown += float(np.linalg.norm(MOVES[a]))
            own += float(delta[a])  # c(a) + Cb_t(s_{t+1}) − Cb_t(s_t)
    plan.update(robots.state, pool.arrays.shape)
    last = float(plan.values(0, occ.shape)[tuple(robots.state.pos[0])])
    return plan, flown + last - first - own


def test_the_surprise_is_the_rise_of_the_route_the_robots_moves_do_not_explain() -> None:
    occ = np.zeros((30, 20, 6), dtype=bool)
    occ[15, 2:20, :] = True  # a wall across, open only at y < 2
    start, goal = (3, 10, 2), (27, 10, 2)
    rng = np.random.default_rng(3)
    toward = int(np.flatnonzero((MOVES == (1, 0, 0)).all(axis=1))[0])
    actions = np.concatenate([np.full(10, toward), rng.integers(0, NUM_ACTIONS, 30)])
    plan, unexplained = _walk(occ, start, goal, actions)
    assert plan.route[0, 1] > 2.0  # the wall made the route longer
    np.testing.assert_allclose(plan.route[0, 1], unexplained, atol=1e-9)
    np.testing.assert_allclose(plan.surprise()[0], plan.route[0, 1] / plan.route[0, 0])
    plan, unexplained = _walk(np.zeros_like(occ), start, goal, actions)
    assert plan.route[0, 1] == 0.0 and plan.surprise()[0] == 0.0  # as open as assumed
    assert abs(unexplained) < 1e-9


def test_the_gain_waits_for_the_surprise_with_its_onset() -> None:
    world = world_suite(1, family="random", size="paper", seed=2)[0]
    pool = WorldPool.from_worlds([world])
    agent = load_generalist("default")
    assert agent.setting("gain_onset") == 0.2
    decided = {}
    for onset, nu in [(0.2, 0.5), (0.0, 0.0), (0.0, 0.5)]:
        agent.settings.update(gain_onset=onset, gain_weight=nu)
        robots = _Robots(pool, 1, "stay", 10, 20, 100.0)
        robots.reset(0, np.random.default_rng(0), {"world": 0})
        decided[onset, nu] = agent.decide(robots, BeliefPlan(1, 20))[0]
    # Nothing learned yet: with its onset the gain counts for nothing, as with ν = 0.
    assert decided[0.2, 0.5] == decided[0.0, 0.0] != decided[0.0, 0.5]
