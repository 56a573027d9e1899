"""The generalist's belief plan: equal to ``cost_to_go`` on the belief map with unknown
voxels free, exact where the decision reads it, blind to what the rays have not seen;
and the decision rule's known-free moves."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from quadnav.agents.generalist import GeneralistAgent, GeneralistNet, load_generalist
from quadnav.agents.generalist.agent import choose
from quadnav.agents.generalist.planning import BeliefPlan, belief_cost_to_go
from quadnav.envs.belief import FREE, MOVES, NUM_ACTIONS, OBS_SIZE, OCCUPIED, UNKNOWN
from quadnav.envs.multiworld import _Robots
from quadnav.envs.pool import WorldPool
from quadnav.grid import VoxelGrid
from quadnav.planners import cost_to_go
from quadnav.worldgen.families import world_suite


def _random_map(rng: np.random.Generator, shape: tuple[int, int, int], density: float
                ) -> tuple[np.ndarray, tuple[int, int, int]]:
    occ = rng.random(shape) < density
    goal = tuple(int(rng.integers(n)) for n in shape)
    occ[goal] = False
    return occ, goal  # type: ignore[return-value]


@pytest.mark.parametrize("seed", range(6))
def test_on_a_fully_known_map_it_is_cost_to_go(seed: int) -> None:
    rng = np.random.default_rng(seed)
    occ, goal = _random_map(rng, (9, 7, 4), 0.3)
    row = np.where(occ, OCCUPIED, FREE).astype(np.uint8).ravel()
    np.testing.assert_array_equal(belief_cost_to_go(row, occ.shape, goal), cost_to_go(occ, goal))


@pytest.mark.parametrize("seed", range(6))
def test_unknown_voxels_count_as_free(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    occ, goal = _random_map(rng, (10, 8, 5), 0.35)
    known = rng.random(occ.shape) < 0.5
    row = np.where(known, np.where(occ, OCCUPIED, FREE), UNKNOWN).astype(np.uint8)
    row |= (rng.integers(0, 4, occ.shape) << 2).astype(np.uint8)  # visit counts are ignored
    expected = cost_to_go(occ & known, goal)
    assert np.isfinite(expected).sum() > np.isfinite(cost_to_go(occ, goal)).sum()
    np.testing.assert_array_equal(belief_cost_to_go(row.ravel(), occ.shape, goal), expected)


def _episode_deltas(occ: np.ndarray, start: tuple[int, int, int], goal: tuple[int, int, int],
                    actions: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], BeliefPlan]:
    """Fly ``actions`` (collisions stay); per step the lazy plan's Δ and a full rerun's."""
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", len(actions) + 1, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    plan = BeliefPlan(1, pool.max_voxels, 20)
    lazy, full = [], []
    for a in actions:
        lazy.append(plan.update(robots.state, pool.arrays.shape)[0].copy())
        cb = belief_cost_to_go(robots.state.belief[0, : occ.size], occ.shape, goal)
        p = robots.state.pos[0]
        delta = np.full(NUM_ACTIONS, np.inf)
        for m, d in enumerate(MOVES):
            t = p + d
            if np.all(t >= 0) and np.all(t < occ.shape):
                delta[m] = np.linalg.norm(d) + cb[tuple(t)] - cb[tuple(p)]
        full.append(delta)
        robots.step(np.array([a]))
    return lazy, full, plan


def test_the_lazy_plan_equals_a_full_rerun_where_the_decision_reads_it() -> None:
    world = world_suite(1, family="maze", size="paper", seed=77)[0]
    grid = VoxelGrid.from_world(world)
    start, goal = (grid.check_free_point(world.start, "start"),
                   grid.check_free_point(world.goal, "goal"))
    actions = np.random.default_rng(3).integers(0, NUM_ACTIONS, 150)
    lazy, full, plan = _episode_deltas(grid.occupied, start, goal, actions)
    for a, b in zip(lazy, full, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9)
    assert 1 <= plan.runs[0] < len(actions)  # most updates reuse the last run


def test_no_true_map_leaks_into_the_plan() -> None:
    occ = np.zeros((24, 20, 8), dtype=bool)
    occ[8:10, 4:16, 0:6] = True
    start, goal = (2, 10, 2), (21, 10, 2)
    actions = np.array([int(np.flatnonzero((MOVES == m).all(axis=1))[0])
                        for m in [(1, 0, 0)] * 4 + [(0, 1, 0)] * 3 + [(0, 0, 1)] * 2])
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", 50, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    for a in actions:
        robots.step(np.array([a]))
    unseen = (robots.state.belief[0, : occ.size] & 3).reshape(occ.shape) == UNKNOWN
    assert unseen.sum() > 100
    changed = occ | unseen  # every voxel the rays never crossed made an obstacle
    changed[start], changed[goal] = False, False
    lazy, _, _ = _episode_deltas(occ, start, goal, actions)
    replay, _, _ = _episode_deltas(changed, start, goal, actions)
    for a, b in zip(lazy, replay, strict=True):
        np.testing.assert_array_equal(a, b)
    # The control: a hole in the wall where a ray sees it changes the plan.
    flipped = occ.copy()
    flipped[8:10, 10, 2] = False
    control, _, _ = _episode_deltas(flipped, start, goal, actions)
    assert any(not np.array_equal(a, b) for a, b in zip(lazy, control, strict=True))


def test_known_free_moves_mask_unknown_targets_only_when_a_known_free_one_exists() -> None:
    q = np.zeros((2, NUM_ACTIONS))
    q[:, 5] = 1.0  # the network's favourite, into an unknown voxel
    obs = np.zeros((2, OBS_SIZE), dtype=np.float32)
    mask = np.ones((2, NUM_ACTIONS), dtype=np.int8)
    known_free = np.zeros((2, NUM_ACTIONS), dtype=bool)
    known_free[0, 9] = True  # robot 0 has one known-free move, robot 1 none
    moves = choose(q.copy(), obs, mask, 0.0, known_free=known_free)
    assert moves.tolist() == [9, 5]
    assert choose(q.copy(), obs, mask, 0.0).tolist() == [5, 5]


def test_the_plan_term_steers_towards_the_optimistic_route() -> None:
    q = np.zeros((1, NUM_ACTIONS))
    q[0, 3] = 0.5
    delta = np.full((1, NUM_ACTIONS), 2.0)
    delta[0, 7] = 0.0
    obs = np.zeros((1, OBS_SIZE), dtype=np.float32)
    mask = np.ones((1, NUM_ACTIONS), dtype=np.int8)
    assert choose(q.copy(), obs, mask, 0.0, plan_delta=delta, plan_weight=0.1)[0] == 3
    assert choose(q.copy(), obs, mask, 0.0, plan_delta=delta, plan_weight=1.0)[0] == 7


def test_the_agent_with_the_plan_is_deterministic_and_collision_free_on_a_maze() -> None:
    torch.manual_seed(0)
    agent = GeneralistAgent(GeneralistNet(16), {"plan_weight": 5.0, "known_free_moves": True,
                                                "revisit_penalty": 0.0})
    world = world_suite(1, family="maze", size="paper", seed=78)[0]
    from quadnav.navigation import NavigationTask

    task = NavigationTask.from_world(world)
    a, b = agent.run_episode(task, 500), agent.run_episode(task, 500)
    np.testing.assert_array_equal(a.voxel_path, b.voxel_path)
    # Untrained weights, but the plan term dominates them: the optimistic route wins.
    assert a.reached_goal and a.collisions == 0



def test_the_shipped_agent_stores_its_decision_settings() -> None:
    agent = load_generalist("default")
    assert {"plan_weight", "known_free_moves", "revisit_penalty", "gain_weight"} <= set(
        agent.settings)
    assert agent.setting("gain_weight") == 0.5
