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
