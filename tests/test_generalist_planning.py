"""The generalist's belief plan: equal to ``cost_to_go`` on the belief map with unknown
voxels free, exact where the decision reads it, blind to what the rays have not seen;
and the decision rule's known-free moves."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from oracles import reference_choose
from quadnav.agents.generalist import GeneralistAgent, GeneralistNet, load_generalist
from quadnav.agents.generalist.agent import choose, known_free_moves
from quadnav.agents.generalist.planning import BeliefPlan, belief_cost_to_go
from quadnav.agents.generalist.settings import TrainingError
from quadnav.envs.belief import (
    FREE,
    MOVES,
    NUM_ACTIONS,
    OBS_SIZE,
    OCCUPIED,
    OWN_VISITS,
    UNKNOWN,
    VISIT_OF_MOVE,
    WINDOW,
    BatchState,
)
from quadnav.envs.multiworld import _Robots
from quadnav.envs.pool import WorldPool
from quadnav.grid import VoxelGrid
from quadnav.planners import cost_to_go
from quadnav.worldgen import FAMILIES
from quadnav.worldgen.families import world_suite
from quadnav.worlds import World


def _move(offset: tuple[int, int, int]) -> int:
    """The index of the move ``offset``."""
    return int(np.flatnonzero(np.all(MOVES == offset, axis=1))[0])


def _looping_world() -> World:
    """The validation world (base seed 5000, never an evaluation world) whose robot the
    known-free rule held in a loop until the loop guard: its plan's route runs through
    an edge diagonal no ray of the voxels nearby ever crosses."""
    return world_suite(20, family="clutter", size="paper", seed=5000)[19]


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


def _entry_penalties(row: np.ndarray, shape: tuple[int, ...], goal: tuple[int, ...],
                     rho: float, radius: int = 1) -> np.ndarray:
    """What entering each voxel costs on top of the step: ``rho`` for an unknown voxel
    (not the goal) with a known-occupied one at most ``radius`` voxels away along an
    axis (numpy, not the kernels)."""
    belief = (np.asarray(row).reshape(shape) & 3)
    r = radius
    blocked = np.pad(belief == OCCUPIED, r)  # np.roll wraps round: only into the padding
    inner = (slice(r, -r),) * 3
    near = sum(np.roll(blocked, sign * d, axis)[inner]
               for axis in range(3) for sign in (1, -1) for d in range(1, r + 1))
    penalty = np.where((belief == UNKNOWN) & (near > 0), rho, 0.0)
    penalty[goal] = 0.0
    return penalty


def _assert_deltas_of(cb: np.ndarray, p: np.ndarray, delta: np.ndarray,
                      penalty: np.ndarray | None = None) -> None:
    """``delta`` is ``c(a) + Cb(s′) − Cb(s)`` of the full plan ``cb`` for every move from
    ``p`` that stays inside the grid (``c(a)`` with the target's ``penalty``)."""
    for m, d in enumerate(MOVES):
        t = p + d
        if np.all(t >= 0) and np.all(t < cb.shape):
            extra = 0.0 if penalty is None else penalty[tuple(t)]
            np.testing.assert_allclose(
                delta[m], np.linalg.norm(d) + extra + cb[tuple(t)] - cb[tuple(p)], atol=1e-9)


def _episode_deltas(occ: np.ndarray, start: tuple[int, int, int], goal: tuple[int, int, int],
                    actions: np.ndarray, rho: float = 0.0, radius: int = 1
                    ) -> tuple[list[np.ndarray], list[np.ndarray], BeliefPlan]:
    """Fly ``actions`` (collisions stay); per step the lazy plan's Δ and a full rerun's,
    with the unknown voxels' penalty ``rho`` reaching ``radius``."""
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", len(actions) + 1, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    plan = BeliefPlan(1, 20)
    lazy, full = [], []
    for a in actions:
        lazy.append(plan.update(robots.state, pool.arrays.shape, unknown_penalty=rho,
                                penalty_radius=radius)[0].copy())
        row = robots.state.belief[0, : occ.size]
        cb = belief_cost_to_go(row, occ.shape, goal, rho, radius)
        penalty = _entry_penalties(row, occ.shape, goal, rho, radius)
        p = robots.state.pos[0]
        delta = np.full(NUM_ACTIONS, np.inf)
        for m, d in enumerate(MOVES):
            t = p + d
            if np.all(t >= 0) and np.all(t < occ.shape):
                delta[m] = np.linalg.norm(d) + penalty[tuple(t)] + cb[tuple(t)] - cb[tuple(p)]
        full.append(delta)
        robots.step(np.array([a]))
    return lazy, full, plan


@pytest.mark.parametrize(("rho", "radius"), [(0.0, 1), (3.0, 1), (3.0, 3)])
@pytest.mark.parametrize(("family", "size", "seed"), [
    ("maze", "paper", 77), ("floors", "paper", 5), ("walls", "medium", 3), ("traps", "medium", 8),
    ("clutter", "paper", 11), ("random", "medium", 2)])
def test_the_incremental_plan_equals_a_full_rerun_where_the_decision_reads_it(
        family: str, size: str, seed: int, rho: float, radius: int) -> None:
    # With rho > 0 the penalties of unknown voxels rise as voxels near them (radius)
    # are seen occupied and fall to 0 when the rays see them free: the repairs keep them.
    world = world_suite(1, family=family, size=size, seed=seed)[0]
    grid = VoxelGrid.from_world(world)
    start, goal = (grid.check_free_point(world.start, "start"),
                   grid.check_free_point(world.goal, "goal"))
    actions = np.random.default_rng(seed).integers(0, NUM_ACTIONS, 150)
    lazy, full, plan = _episode_deltas(grid.occupied, start, goal, actions, rho, radius)
    assert sum(np.isfinite(d).sum() for d in full) > 150  # the robot saw routes
    for a, b in zip(lazy, full, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9)
    assert plan.runs[0] == 1  # one search from scratch, then only repairs
    assert 0 < plan.expanded[0] < 150 * grid.occupied.size // 4


def test_the_plan_starts_afresh_on_another_world_or_goal() -> None:
    worlds = [world_suite(1, family="maze", size="paper", seed=77)[0],
              world_suite(1, family="walls", size="medium", seed=3)[0]]
    grids = [VoxelGrid.from_world(w) for w in worlds]
    starts = [g.check_free_point(w.start, "start") for g, w in zip(grids, worlds, strict=True)]
    goals = [g.check_free_point(w.goal, "goal") for g, w in zip(grids, worlds, strict=True)]
    pool = WorldPool.from_grids([g.occupied for g in grids], starts, goals)
    robots = _Robots(pool, 1, "stay", 100, 20, 100.0)
    plan = BeliefPlan(1, 20)
    rng = np.random.default_rng(0)
    # The small world first, then the larger one (the slabs grow), then the small one
    # again with another goal (the search restarts in the same slab).
    for world, goal in [(0, goals[0]), (1, goals[1]), (0, starts[0])]:
        robots.reset(0, rng, {"world": world, "start": starts[world] if goal != starts[world]
                              else goals[world], "goal": goal})
        occ = grids[world].occupied
        for a in rng.integers(0, NUM_ACTIONS, 20):
            delta = plan.update(robots.state, pool.arrays.shape)[0]
            cb = belief_cost_to_go(robots.state.belief[0, : occ.size], occ.shape, goal)
            _assert_deltas_of(cb, robots.state.pos[0], delta)
            robots.step(np.array([a]))
    assert plan.runs[0] == 3


def test_no_true_map_leaks_into_the_plan() -> None:
    occ = np.zeros((24, 20, 8), dtype=bool)
    occ[8:10, 4:16, 0:6] = True
    start, goal = (2, 10, 2), (21, 10, 2)
    actions = np.array([_move(m) for m in [(1, 0, 0)] * 4 + [(0, 1, 0)] * 3 + [(0, 0, 1)] * 2])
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


@pytest.mark.parametrize("revisit_penalty", [0.0, 2.0, 0.3])
def test_the_fused_rule_equals_the_whole_array_rule(revisit_penalty: float) -> None:
    rng = np.random.default_rng(int(10 * revisit_penalty))
    n = 256
    q = rng.normal(size=(n, NUM_ACTIONS)).astype(np.float32)
    q[:, :6] = np.round(q[:, :6], 1)  # ties
    obs = rng.choice([-1.0, 0.0, 1.0, 0.25, 0.5], size=(n, OBS_SIZE)).astype(np.float32)
    mask = (rng.random((n, NUM_ACTIONS)) < 0.7).astype(np.int8)
    mask[:4] = 0  # robots with no allowed move
    delta = rng.choice([0.0, 0.414, 1.0, np.inf, -np.inf, np.nan, 2000.0, 0.5],
                       size=(n, NUM_ACTIONS))
    gain = rng.integers(0, 15, (n, NUM_ACTIONS)).astype(float)
    free = rng.random((n, NUM_ACTIONS)) < 0.5
    for kw in [{}, {"plan_delta": delta, "plan_weight": 2.0}, {"known_free": free},
               {"view_gain": gain, "gain_weight": 0.5},
               {"plan_delta": delta, "plan_weight": 2.0, "known_free": free,
                "view_gain": gain, "gain_weight": 0.5},
               {"plan_delta": delta, "plan_weight": 2.0, "known_free": free, "loop_visits": 8},
               {"plan_delta": delta, "plan_weight": 2.0, "known_free": free,
                "view_gain": gain, "gain_weight": 0.5, "loop_visits": 4}]:
        before = q.copy()
        np.testing.assert_array_equal(choose(q, obs, mask, revisit_penalty, **kw),
                                      reference_choose(q, obs, mask, revisit_penalty, **kw))
        np.testing.assert_array_equal(q, before)
    # The loop guard acts on these rows (own visits 8 or 16 of 16 in a third of them).
    guarded = choose(q, obs, mask, revisit_penalty, plan_delta=delta, plan_weight=2.0,
                     known_free=free, loop_visits=8)
    plain = choose(q, obs, mask, revisit_penalty, plan_delta=delta, plan_weight=2.0,
                   known_free=free)
    assert 10 < np.count_nonzero(guarded != plain) < n // 2
    pos = rng.integers(0, 5, (n, 3))
    goal = pos + MOVES[rng.integers(0, NUM_ACTIONS, n)]
    goal[::2] += 3
    belief_of_move = VISIT_OF_MOVE - int(np.prod(WINDOW))
    expected = (obs[:, belief_of_move] > 0.5) | np.all((goal - pos)[:, None] == MOVES, axis=2)
    np.testing.assert_array_equal(known_free_moves(obs, pos, goal), expected)


@pytest.mark.parametrize("change", [{}, {"plan_weight": 0.0}, {"gain_weight": 0.0},
                                    {"known_free_moves": False, "edge_inference": False},
                                    {"certified_route": False, "gain_onset": 0.0},
                                    {"revisit_penalty": 0.5, "unknown_penalty": 0.0},
                                    {"penalty_radius": 1}, {"loop_visits": 1}])
def test_a_lone_robot_s_decision_is_the_batch_rule_s(change: dict[str, object]) -> None:
    # A lone robot's decide() runs the rule after the plan in one compiled call; a
    # batch of one (``active`` given) goes through the batch path's kernels.
    agent = load_generalist("default")
    agent.settings.update(change)
    worlds = [world_suite(1, family=f, size="paper", seed=3)[0]
              for f in ("maze", "floors", "clutter")]
    for world in worlds:
        pool = WorldPool.from_worlds([world])
        robots = _Robots(pool, 1, "stay", 120, 20, 100.0)
        robots.reset(0, np.random.default_rng(0), {"world": 0})
        lone, batch = BeliefPlan(1, 20), BeliefPlan(1, 20)
        for _ in range(120):
            move = agent.decide(robots, lone)
            assert move.tolist() == agent.decide(robots, batch, np.ones(1, bool)).tolist()
            robots.step(move)
            if robots.reached[0]:
                break
        if agent.setting("plan_weight"):  # both paths plan with the stored reach
            assert lone.penalty_radius == batch.penalty_radius == agent.setting(
                "penalty_radius")


@pytest.mark.parametrize("change", [{}, {"certified_route": False},
                                    {"gain_onset": 0.0, "revisit_penalty": 0.5},
                                    {"known_free_moves": False, "edge_inference": False},
                                    {"unknown_penalty": 0.0, "gain_weight": 0.0},
                                    {"loop_visits": 1}])
def test_the_compiled_decision_is_the_rule_by_its_parts(change: dict[str, object]) -> None:
    # decide() settles only the neighbours its rule needs; the rule by its parts
    # (every target settled, then choose) must make the same move at every step of a
    # batch over every family, and the compiled pass must have searched less.
    from oracles import reference_decide

    agent = load_generalist("default")
    agent.settings.update(change)
    worlds = [w for f in sorted(FAMILIES) for w in world_suite(2, family=f, size="paper",
                                                                seed=11)]
    pool = WorldPool.from_worlds(worlds)
    n = len(worlds)
    robots = _Robots(pool, n, "stay", 200, 20, 100.0)
    for e in range(n):
        robots.reset(e, np.random.default_rng(0), {"world": e})
    compiled, parts = BeliefPlan(n, 20), BeliefPlan(n, 20)
    decided, arrived = 0, np.zeros(n, dtype=bool)
    for _ in range(200):
        active = ~arrived
        if not active.any():
            break
        moves = agent.decide(robots, compiled, active)
        expected = reference_decide(agent, robots, parts, active)
        np.testing.assert_array_equal(moves[active], expected[active])
        np.testing.assert_array_equal(compiled.cut_off()[active], parts.cut_off()[active])
        decided += int(active.sum())
        robots.step(expected)
        arrived |= robots.reached
    assert decided > 250 and arrived.sum() >= n - 1
    assert compiled.expanded.sum() < 0.8 * parts.expanded.sum()


def test_the_compiled_loop_guard_is_the_rule_by_its_parts() -> None:
    # The world where the guard frees the robot (the test below): the compiled pass,
    # which takes the plan's wish among the targets it settled, and the rule by its
    # parts, every target settled, make the same move at every step, out of the loop.
    from oracles import reference_decide

    agent = load_generalist("default")
    pool = WorldPool.from_worlds([_looping_world()])
    robots = _Robots(pool, 1, "stay", 500, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    compiled, parts = BeliefPlan(1, 20), BeliefPlan(1, 20)
    one = np.ones(1, dtype=bool)
    for _ in range(400):
        move = agent.decide(robots, compiled, one)
        assert move.tolist() == reference_decide(agent, robots, parts, one).tolist()
        robots.step(move)
        if robots.reached[0]:
            break
    assert robots.reached[0]


def test_a_lone_robot_s_decision_follows_settings_changed_between_decisions() -> None:
    # The lone path resolves the settings once and keeps them until they change: a
    # change in place between two decisions must reach the next one, and a bad value
    # is refused there as the batch path refuses it.
    agent = load_generalist("default")
    pool = WorldPool.from_worlds([world_suite(1, family="maze", size="paper", seed=3)[0]])
    robots = _Robots(pool, 1, "stay", 120, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    lone, batch = BeliefPlan(1, 20), BeliefPlan(1, 20)
    changes = [{}, {"plan_weight": 0.0}, {"plan_weight": 3.0, "penalty_radius": 1},
               {"revisit_penalty": 2.0, "certified_route": False}]
    for step in range(40):
        agent.settings.update(changes[step // 10])
        move = agent.decide(robots, lone)
        assert move.tolist() == agent.decide(robots, batch, np.ones(1, bool)).tolist()
        assert lone.penalty_radius == agent.setting("penalty_radius")
        robots.step(move)
    agent.settings["unknown_penalty"] = -1.0
    with pytest.raises(ValueError, match="unknown_penalty must be a number in"):
        agent.decide(robots, lone)
    agent.settings.update({"unknown_penalty": 40.0, "loop_visits": -1})
    with pytest.raises(TrainingError, match="loop_visits = -1; expected an integer from 0"):
        agent.decide(robots, lone)


def _faces_of_edge_move(m: np.ndarray) -> list[tuple[int, int, int]]:
    # Written from the geometry, not from the module's table: the voxels that share a
    # face with the target p + m and lie in the robot's 3 × 3 × 3 cube.
    faces = []
    for axis in range(3):
        for step in ((0,) if m[axis] else (-1, 1)):
            f = m.copy()
            f[axis] = step
            faces.append(tuple(int(c) for c in f))
    return faces


def test_edge_inference_frees_only_unknown_edge_diagonals_with_four_known_free_faces() -> None:
    rng = np.random.default_rng(3)
    n = 400
    obs = rng.choice([-1.0, 0.0, 1.0], size=(n, OBS_SIZE), p=[0.1, 0.3, 0.6]).astype(np.float32)
    pos = rng.integers(0, 5, (n, 3))
    goal = pos + 5  # never a neighbour
    belief_of_move = VISIT_OF_MOVE - int(np.prod(WINDOW))
    index = {tuple(int(c) for c in m): a for a, m in enumerate(MOVES)}
    plain = known_free_moves(obs, pos, goal)
    inferred = known_free_moves(obs, pos, goal, edge_inference=True)
    for e in range(n):
        for a, m in enumerate(MOVES):
            belief = obs[e, belief_of_move[a]]
            edge = int(np.abs(m).sum()) == 2
            faces_free = edge and all(obs[e, belief_of_move[index[f]]] > 0.5
                                      for f in _faces_of_edge_move(m))
            assert inferred[e, a] == (belief > 0.5 or (belief == 0 and faces_free))
            assert plain[e, a] == (belief > 0.5)
    assert (inferred & ~plain).sum() > 50  # the case is exercised


def _fooled_voxels(occupied: np.ndarray) -> int:
    """Voxels an edge inference from a free neighbour would wrongly call free: occupied
    edge-diagonal targets whose four faces around that neighbour are free (the rays
    having seen them as they are)."""
    n = np.array(occupied.shape)

    def shifted(o: np.ndarray) -> np.ndarray:
        return occupied[tuple(slice(1 + o[i], n[i] - 1 + o[i]) for i in range(3))]

    index = {tuple(int(c) for c in m): a for a, m in enumerate(MOVES)}
    fooled = np.zeros(tuple(n - 2), dtype=bool)
    for m in MOVES:
        if int(np.abs(m).sum()) != 2:
            continue
        case = ~shifted(np.zeros(3, dtype=int)) & shifted(m)
        for f in _faces_of_edge_move(m):
            case &= ~shifted(MOVES[index[f]])
        fooled |= case
    return int(fooled.sum())


@pytest.mark.parametrize(("resolution", "margin"), [(0.25, 0.2), (0.5, 0.0), (0.1, 0.3)])
def test_edge_inference_is_never_fooled_by_blocks_a_voxel_thick(resolution: float,
                                                                margin: float) -> None:
    # docs/design.md, the decision rule: under the grid's occupancy rule only a block
    # thinner than a voxel along the axis the move keeps can fool the inference.
    rng = np.random.default_rng(7)
    for _ in range(300):
        size = rng.uniform(resolution, 1.2, 3)
        lo = rng.uniform(0.75, 1.25, 3)
        world = World.from_dict({"bounds": {"extents": [0, 3, 0, 3, 0, 3]}, "blocks": [
            {"extents": [lo[0], lo[0] + size[0], lo[1], lo[1] + size[1], lo[2],
                         lo[2] + size[2]]}]})
        assert _fooled_voxels(VoxelGrid.from_world(world, resolution, margin).occupied) == 0


def test_edge_inference_can_be_fooled_by_a_plate_thinner_than_a_voxel() -> None:
    # The rule's blind spot, kept visible: a 3 cm plate inside one voxel layer.
    world = World.from_dict({"bounds": {"extents": [0, 3, 0, 3, 0, 3]}, "blocks": [
        {"extents": [1.076, 1.108, 0.887, 1.338, 1.101, 1.214]}]})
    assert _fooled_voxels(VoxelGrid.from_world(world, 0.25, 0.2).occupied) > 0


def test_the_shipped_rule_with_edge_inference_never_collides_on_any_family() -> None:
    agent = load_generalist("default")
    assert agent.setting("edge_inference") is True
    worlds = [w for family in sorted(FAMILIES)
              for w in world_suite(3, family=family, size="paper", seed=4321)]
    result = agent.evaluate(WorldPool.from_worlds(worlds), max_steps=500)
    assert result.collisions.sum() == 0
    assert result.reached.mean() >= 0.9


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


def test_the_loop_guard_looks_at_the_plans_unknown_voxel_or_tries_it() -> None:
    # The plan's wish (Δ = 0) is the unknown edge diagonal (−1, 0, −1); the known-free
    # rule forbids it. Robot 0 can step to (0, 0, −1), whose face ray meets the wish's
    # target; robot 1's only known-free move is (1, 0, 0), from which no ray meets it;
    # robot 2 has stood on its voxel 7 times only.
    wish, look, back = _move((-1, 0, -1)), _move((0, 0, -1)), _move((1, 0, 0))
    q = np.zeros((3, NUM_ACTIONS), dtype=np.float32)
    obs = np.zeros((3, OBS_SIZE), dtype=np.float32)
    obs[:, OWN_VISITS] = [8 / 16, 9 / 16, 7 / 16]
    mask = np.ones((3, NUM_ACTIONS), dtype=np.int8)
    delta = np.full((3, NUM_ACTIONS), 2.0)
    delta[:, wish] = 0.0
    delta[:, look] = 3.0
    free = np.zeros((3, NUM_ACTIONS), dtype=bool)
    free[:, back] = True
    free[0, look] = True
    free[2, look] = True
    kw = {"plan_delta": delta, "plan_weight": 3.0, "known_free": free}
    assert choose(q, obs, mask, 0.0, **kw).tolist() == [back, back, back]
    guarded = choose(q, obs, mask, 0.0, loop_visits=8, **kw)
    assert guarded.tolist() == [look, wish, back]
    np.testing.assert_array_equal(guarded, reference_choose(q, obs, mask, 0.0, loop_visits=8,
                                                            **kw))
    # Where the wish's target is known free, the guard has nothing to do.
    free[:, wish] = True
    assert choose(q, obs, mask, 0.0, loop_visits=8, **kw).tolist() == [wish, wish, wish]


def test_the_loop_guard_frees_a_robot_the_known_free_rule_held_in_a_loop() -> None:
    # Without the guard the robot steps back and forth until its budget runs out.
    from quadnav.bench.problem import Problem, step_budget

    problem = Problem.from_world(_looping_world(), 0.25, 0.2)
    assert problem.optimal is not None
    budget = step_budget(problem.optimal.num_steps)
    agent = load_generalist("default")
    assert agent.setting("loop_visits") == 12
    guarded = agent.run_episode(problem.task, budget)
    agent.settings["loop_visits"] = 0
    held = agent.run_episode(problem.task, budget)
    assert not held.reached_goal and held.steps == budget
    visits = np.unique(held.voxel_path, axis=0, return_counts=True)[1]
    assert visits.max() > budget // 4  # a loop, not a search
    assert guarded.reached_goal and guarded.steps < budget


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
    assert agent.setting("edge_inference") is True  # from DECISION_DEFAULTS
    assert agent.setting("gain_weight") == 1.0
    assert agent.setting("penalty_radius") == 3 and agent.setting("unknown_penalty") == 40.0


@pytest.mark.parametrize(("rho", "radius"), [(0.0, 1), (2.0, 1), (2.0, 3)])
def test_the_parallel_batch_update_equals_full_reruns_and_keeps_its_searches(
        rho: float, radius: int) -> None:
    worlds = world_suite(20, family="walls", size="paper", seed=21)
    pool = WorldPool.from_worlds(worlds)
    n = len(worlds)  # at least the robots from which the update runs in parallel
    robots = _Robots(pool, n, "stay", 100, 20, 100.0)
    rng = np.random.default_rng(1)
    for e in range(n):
        robots.reset(e, rng, {"world": e})
    plan = BeliefPlan(n, 20)
    shapes = pool.arrays.shape
    for _ in range(12):
        delta = plan.update(robots.state, shapes, unknown_penalty=rho, penalty_radius=radius)
        for e in range(n):
            shape = tuple(int(c) for c in shapes[e])
            row = robots.state.belief[e, : int(np.prod(shape))]
            goal = tuple(int(c) for c in robots.state.goal[e])
            _assert_deltas_of(belief_cost_to_go(row, shape, goal, rho, radius),
                              robots.state.pos[e], delta[e],
                              _entry_penalties(row, shape, goal, rho, radius))
        robots.step(rng.integers(0, NUM_ACTIONS, n))
    assert plan.runs.tolist() == [1] * n  # each robot's search was repaired, never restarted


@pytest.mark.parametrize("goal", [(0, 0, 0), (6, 2, 3), (3, 4, 1)])
def test_the_open_start_is_the_empty_maps_dijkstra(goal: tuple[int, int, int]) -> None:
    from quadnav.planners._dstar_core import initialize_open, make_state
    from quadnav.planners.astar import NEIGHBOR_OFFSETS

    shape = (7, 5, 4)
    st = make_state(shape, NEIGHBOR_OFFSETS, 1)
    py, pz = shape[1] + 2, shape[2] + 2
    s_goal = ((goal[0] + 1) * py + goal[1] + 1) * pz + goal[2] + 1
    initialize_open(st, s_goal, s_goal)
    g = st.g.reshape(shape[0] + 2, py, pz)
    assert np.isinf(g[0]).all() and np.isinf(g[:, :, -1]).all()  # the padding
    expected = cost_to_go(np.zeros(shape, dtype=bool), goal)
    np.testing.assert_allclose(g[1:-1, 1:-1, 1:-1], expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(st.rhs, st.g)
    assert st.heap_size[0] == 0


@pytest.mark.parametrize("rho", [0.0, 2.5])
@pytest.mark.parametrize("share", [0.005, 0.05])
def test_a_search_started_on_a_known_map_is_exact_either_way(share: float, rho: float) -> None:
    # Below 1/64 of the voxels known occupied the search starts from the empty map's
    # octile values and repairs them; above, from a full Dijkstra. Both are exact.
    rng = np.random.default_rng(int(share * 1000))
    occ, goal = _random_map(rng, (16, 14, 6), 0.3)
    start = (0, 0, 0)
    occ[start] = False
    known = rng.random(occ.shape) < share / 0.3
    row = np.where(known, np.where(occ, OCCUPIED, FREE), UNKNOWN).astype(np.uint8)
    assert (occ & known).mean() < 1 / 64 if share < 1 / 64 else (occ & known).mean() > 1 / 64
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", 50, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    plan = BeliefPlan(1, 20)
    for a in rng.integers(0, NUM_ACTIONS, 8):
        robots.state.belief[0, : occ.size] = row.ravel()  # what the rays saw is replaced
        plan.reset()
        delta = plan.update(robots.state, pool.arrays.shape, unknown_penalty=rho)[0]
        _assert_deltas_of(belief_cost_to_go(row.ravel(), occ.shape, goal, rho),
                          robots.state.pos[0], delta,
                          _entry_penalties(row.ravel(), occ.shape, goal, rho))
        robots.step(np.array([a]))


def _certified_steps(family: str, size: str, seed: int, certified: bool
                     ) -> tuple[int, float, bool]:
    """Fly the shipped rule (``certified_route`` on or off) on one world, checking every
    certified move against Dijkstra over the known-free voxels; returns the moves that
    were certified, the cost flown and whether the goal was reached."""
    agent = load_generalist("default")
    agent.settings["certified_route"] = certified
    world = world_suite(1, family=family, size=size, seed=seed)[0]
    grid = VoxelGrid.from_world(world)
    occ = grid.occupied
    start, goal = grid.check_free_point(world.start, "start"), grid.check_free_point(
        world.goal, "goal")
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", 500, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    plan = BeliefPlan(1, 20)
    certified_moves, cost = 0, 0.0
    for _ in range(500):
        moves = agent.decide(robots, plan)
        a = int(plan.certain[0])
        if a >= 0:
            certified_moves += 1
            p = robots.state.pos[0]
            belief = (robots.state.belief[0, : occ.size] & 3).reshape(occ.shape)
            sure = belief != FREE  # unknown counts as blocked
            sure[goal] = False
            pessimistic = cost_to_go(sure, goal)
            optimistic = plan.values(0, occ.shape)[tuple(p)]
            step = np.linalg.norm(MOVES[a])
            assert pessimistic[tuple(p)] == pytest.approx(optimistic, abs=1e-9)
            assert step + pessimistic[tuple(p + MOVES[a])] == pytest.approx(optimistic, abs=1e-9)
            if certified:
                assert moves[0] == a
        cost += float(np.linalg.norm(MOVES[moves[0]]))
        robots.step(moves)
        if robots.reached[0]:
            return certified_moves, cost, True
    return certified_moves, cost, False


@pytest.mark.parametrize(("family", "size", "seed"), [
    ("forest", "paper", 9), ("random", "paper", 3), ("maze", "paper", 4), ("walls", "paper", 2)])
def test_a_certified_move_starts_a_known_free_route_as_short_as_the_optimistic_one(
        family: str, size: str, seed: int) -> None:
    # Known-free voxels are truly free and Cb is a lower bound of the true cost-to-go,
    # so the certified route is optimal on the true map: taking it can only shorten.
    n_on, cost_on, reached_on = _certified_steps(family, size, seed, certified=True)
    _, cost_off, reached_off = _certified_steps(family, size, seed, certified=False)
    assert n_on > 0 and reached_on
    assert cost_on <= cost_off + 1e-9 or not reached_off


def test_episodes_that_reuse_an_earlier_episode_s_plan_fly_as_a_fresh_agent_does() -> None:
    from quadnav.navigation import NavigationTask

    worlds = [world_suite(1, family="walls", size="medium", seed=3)[0],
              world_suite(1, family="maze", size="paper", seed=77)[0],
              world_suite(1, family="floors", size="paper", seed=5)[0]]
    tasks = [NavigationTask.from_world(w) for w in worlds]
    reused = load_generalist("default")
    # Larger world first, then smaller ones in its slabs, then the larger one again.
    for task in (*tasks, tasks[0]):
        a = reused.run_episode(task, 300)
        b = load_generalist("default").run_episode(task, 300)
        np.testing.assert_array_equal(a.voxel_path, b.voxel_path)
        assert (a.reached_goal, a.collisions) == (b.reached_goal, b.collisions)
    assert len(reused._spare_plans) == 1


@pytest.mark.parametrize("radius", [1, 2])
@pytest.mark.parametrize("seed", range(4))
def test_the_penalised_cost_to_go_is_networkx_s_dijkstra(seed: int, radius: int) -> None:
    # The reference the searches are held against, against networkx: a directed graph
    # whose edge into v costs the step plus v's penalty.
    import networkx as nx

    rng = np.random.default_rng(300 + seed)
    occ, goal = _random_map(rng, (7, 6, 4), 0.3)
    row = np.where(rng.random(occ.shape) < 0.5, np.where(occ, OCCUPIED, FREE),
                   UNKNOWN).astype(np.uint8)  # half of it seen
    rho = 1.5
    penalty = _entry_penalties(row.ravel(), occ.shape, goal, rho, radius)
    assert penalty.max() > 0
    graph = nx.DiGraph()
    free = [tuple(int(c) for c in v) for v in np.argwhere(row != OCCUPIED)]
    for u in free:
        for d in MOVES:
            v = tuple(int(c) for c in np.add(u, d))
            if all(0 <= v[i] < occ.shape[i] for i in range(3)) and row[v] != OCCUPIED:
                graph.add_edge(u, v, weight=float(np.linalg.norm(d)) + penalty[v])
    lengths = nx.single_source_dijkstra_path_length(graph.reverse(), goal)
    expected = np.full(occ.shape, np.inf)
    for v, length in lengths.items():
        expected[v] = length
    np.testing.assert_allclose(belief_cost_to_go(row.ravel(), occ.shape, goal, rho, radius),
                               expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize(("radius", "penalised"), [(1, False), (2, True), (3, True)])
def test_the_penalty_reaches_radius_voxels_along_the_axes(radius: int, penalised: bool
                                                          ) -> None:
    # A 7 × 3 corridor, all unknown but one voxel seen occupied at (3, 2): the column
    # x = 3 can only be crossed at (3, 1), a face away from it (penalised from radius
    # 1 on), or at (3, 0), two voxels away along y (from radius 2 on). (2, 1) and
    # (4, 1) are diagonal to it and never penalised.
    shape = (7, 3, 1)
    occ = np.zeros(shape, dtype=bool)
    occ[3, 2, 0] = True
    row = np.full(shape, UNKNOWN, dtype=np.uint8)
    row[3, 2, 0] = OCCUPIED
    start, goal = (6, 0, 0), (0, 0, 0)
    rho = 10.0
    expected = 6.0 + (rho if penalised else 0.0)
    penalty = _entry_penalties(row.ravel(), shape, goal, rho, radius)
    assert penalty[3, 0, 0] == (rho if penalised else 0.0) and penalty[3, 1, 0] == rho
    assert penalty[2, 1, 0] == penalty[4, 1, 0] == 0.0
    cb = belief_cost_to_go(row.ravel(), shape, goal, rho, radius)
    assert cb[start] == pytest.approx(expected)
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", 5, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    robots.state.belief[0, : occ.size] = row.ravel()
    robots.state.rays[0] = 0  # nothing read here: the row above is all the plan knows
    plan = BeliefPlan(1, 20)
    plan.update(robots.state, pool.arrays.shape, unknown_penalty=rho, penalty_radius=radius)
    assert plan.values(0, shape)[start] == pytest.approx(expected, abs=1e-9)
    # Another reach starts the search afresh, with the other costs.
    other = 1 if radius > 1 else 2
    plan.update(robots.state, pool.arrays.shape, unknown_penalty=rho, penalty_radius=other)
    assert plan.runs[0] == 2
    assert plan.values(0, shape)[start] == pytest.approx(6.0 + (rho if other > 1 else 0.0),
                                                         abs=1e-9)


@pytest.mark.parametrize("radius", [0, 9, 1.5, True, "2"])
def test_a_penalty_radius_outside_one_to_eight_is_refused(radius: object) -> None:
    plan = BeliefPlan(1, 20)
    state = BatchState(np.zeros(1, np.int64), np.zeros((1, 3), np.int64),
                       np.zeros((1, 3), np.int64), np.zeros(1, np.int64),
                       np.zeros((1, 8), np.uint8), np.zeros((1, 3), np.uint8),
                       np.zeros((1, 14), np.int64))
    with pytest.raises(ValueError, match=r"penalty_radius must be an integer in \[1, 8\], got"):
        plan.update(state, np.array([[2, 2, 2]]), unknown_penalty=1.0,
                    penalty_radius=radius)  # type: ignore[arg-type]


def test_the_unknown_penalty_prefers_the_opening_the_rays_saw() -> None:
    # A slab seen occupied but for one voxel seen free, far off the straight line, and
    # one voxel of it not seen yet right under the robot (beside voxels of the slab
    # seen occupied): without the penalty the plan goes straight down into the unseen
    # voxel, with it through the opening.
    shape = (12, 3, 5)
    occ = np.zeros(shape, dtype=bool)
    occ[:, :, 2] = True
    occ[0, 1, 2] = False                   # the opening
    row = np.where(occ, OCCUPIED, FREE).astype(np.uint8)
    row[10, 1, 2] = UNKNOWN                # under the robot: not seen yet
    start, goal = (10, 1, 4), (10, 1, 0)
    through_opening = cost_to_go(occ, goal)[start]
    assert through_opening > 4.0 + 6.0
    assert belief_cost_to_go(row.ravel(), shape, goal)[start] == pytest.approx(4.0)
    assert belief_cost_to_go(row.ravel(), shape, goal, 1.0)[start] == pytest.approx(5.0)
    assert belief_cost_to_go(row.ravel(), shape, goal, 20.0)[start] == pytest.approx(
        through_opening)
    # The incremental search agrees, and its first move heads for the opening.
    pool = WorldPool.from_grids([occ], [start], [goal])
    robots = _Robots(pool, 1, "stay", 5, 20, 100.0)
    robots.reset(0, np.random.default_rng(0), {"world": 0})
    robots.state.belief[0, : occ.size] = row.ravel()
    plan = BeliefPlan(1, 20)
    delta = plan.update(robots.state, pool.arrays.shape, unknown_penalty=20.0)[0]
    assert plan.values(0, shape)[start] == pytest.approx(through_opening, abs=1e-9)
    best = MOVES[int(np.argmin(delta))]
    assert best[0] == -1 and best[2] <= 0
    plan.update(robots.state, pool.arrays.shape, unknown_penalty=0.0)  # another rho: afresh
    assert plan.runs[0] == 2
    assert plan.values(0, shape)[start] == pytest.approx(4.0, abs=1e-9)
