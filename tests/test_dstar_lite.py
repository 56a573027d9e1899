"""D* Lite: exact runs on hand-made maps, optimality with full knowledge, replans checked
against from-scratch searches, random-grid properties and the oscillation regressions."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from oracles import grid_graph
from quadnav.errors import InvalidPointError, NoPathError, QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import (
    DStarLite,
    SensorModel,
    astar,
    dstar_lite,
    path_cost,
    search_occupancy,
)
from quadnav.worldgen import world_suite
from quadnav.worlds import paper_world

SQRT2 = math.sqrt(2.0)


def _grid(occupied: np.ndarray) -> VoxelGrid:
    return VoxelGrid(np.asarray(occupied, dtype=bool), np.zeros(3), 1.0)


def _reachable(occupied: np.ndarray, a, b) -> bool:
    # Independent oracle: 26-connected components of the free voxels.
    labels, _ = ndimage.label(~occupied, structure=np.ones((3, 3, 3)))
    return labels[tuple(a)] == labels[tuple(b)]


def _has_abab(path: np.ndarray) -> bool:
    rows = [tuple(p) for p in path]
    return any(rows[i] == rows[i + 2] and rows[i + 1] == rows[i + 3]
               for i in range(len(rows) - 3))


def _check_travel(grid: VoxelGrid, result, start, goal) -> None:
    path = result.voxel_path
    assert tuple(path[0]) == tuple(start) and tuple(path[-1]) == tuple(goal)
    assert not grid.occupied[tuple(path.T)].any(), "the robot entered an occupied voxel"
    steps = np.abs(np.diff(path, axis=0))
    assert np.all(steps.max(axis=1) == 1), "every move is one of the 26 neighbours"
    assert result.cost == pytest.approx(path_cost(path))
    assert result.cost >= result.optimal_cost - 1e-9


# ------------------------------------------------------------- exact small maps
def test_free_corridor_goes_straight_without_replanning():
    grid = _grid(np.zeros((6, 1, 1)))
    result = dstar_lite(grid, (0, 0, 0), (5, 0, 0), sensor="rays14")
    assert result.voxel_path.tolist() == [[i, 0, 0] for i in range(6)]
    assert (result.cost, result.replans, result.collisions) == (5.0, 0, 0)
    assert result.reached_goal and result.cost_ratio == 1.0


def test_rays14_collides_on_an_unseen_face_diagonal_then_detours():
    # (1, 1, 0) lies on a face diagonal, which none of the 14 rays covers: the robot
    # tries the diagonal, bumps into it, stays, learns it and goes round (the first
    # of the two equal detours in offset order).
    occupied = np.zeros((3, 3, 1), dtype=bool)
    occupied[1, 1, 0] = True
    result = dstar_lite(_grid(occupied), (0, 0, 0), (2, 2, 0), sensor="rays14")
    assert result.voxel_path.tolist() == [[0, 0, 0], [0, 1, 0], [1, 2, 0], [2, 2, 0]]
    assert result.collisions == 1 and result.replans == 1
    assert result.cost == pytest.approx(2 + SQRT2)
    assert result.optimal_cost == pytest.approx(2 + SQRT2)
    # The sphere sensor sees the voxel before moving: no collision, same cost.
    sphere = dstar_lite(_grid(occupied), (0, 0, 0), (2, 2, 0), sensor="sphere", sensor_range=2)
    assert sphere.collisions == 0 and sphere.cost == pytest.approx(2 + SQRT2)


def test_start_equals_goal():
    result = dstar_lite(_grid(np.zeros((2, 2, 2))), (1, 1, 1), (1, 1, 1))
    assert result.voxel_path.tolist() == [[1, 1, 1]] and result.cost == 0.0
    assert result.cost_ratio == 1.0 and result.reached_goal


@pytest.mark.parametrize("sensor", ["rays14", "sphere", "full"])
def test_walled_in_goal_is_reported_unreachable(sensor):
    occupied = np.zeros((5, 5, 1), dtype=bool)
    occupied[3, 3:, 0] = occupied[3:, 3, 0] = True
    with pytest.raises(NoPathError, match=r"unreachable.*rhs\(s_start\) = inf"):
        dstar_lite(_grid(occupied), (0, 0, 0), (4, 4, 0), sensor=sensor, max_steps=500)


# ------------------------------------------------------ optimality, full knowledge
WORLDS = [
    paper_world(), *world_suite(4, size="paper", seed=11), *world_suite(1, size="medium", seed=2)
]


@pytest.mark.parametrize("heuristic", ["euclidean", "octile"])
@pytest.mark.parametrize("world", WORLDS, ids=lambda w: w.name)
def test_full_knowledge_travels_the_astar_optimum(world, heuristic):
    grid = VoxelGrid.from_world(world)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    result = dstar_lite(grid, start, goal, sensor="full", heuristic=heuristic,
                        start_point=world.start, goal_point=world.goal)
    reference = astar(grid, start, goal)
    assert result.cost == pytest.approx(reference.cost, rel=1e-12)
    assert result.cost_ratio == pytest.approx(1.0, rel=1e-12)
    assert result.replans == 0 and result.collisions == 0
    _check_travel(grid, result, start, goal)
    assert result.metric_path[0].tolist() == list(world.start)
    assert result.metric_path[-1].tolist() == list(world.goal)


def test_full_knowledge_matches_networkx_on_the_paper_map():
    grid = VoxelGrid.from_world(paper_world())
    result = dstar_lite(grid, (2, 2, 2), (16, 8, 6), sensor="full")
    oracle = nx.dijkstra_path_length(grid_graph(grid.occupied), (2, 2, 2), (16, 8, 6))
    assert result.cost == pytest.approx(oracle, rel=1e-12)


@pytest.mark.parametrize("sensor", ["rays14", "sphere"])
def test_every_replan_is_optimal_on_the_known_map(sensor):
    # After each search rhs(s_start) is the shortest distance to the goal on the map
    # the robot knows (independent oracle: networkx Dijkstra from the goal).
    grid = VoxelGrid.from_world(paper_world())
    free_graph = grid_graph(np.zeros(grid.shape, dtype=bool))
    distances: list[tuple[float, float]] = []

    def check(known, voxel, rhs_start):
        view = nx.subgraph_view(free_graph, filter_node=lambda v: not known[v])
        oracle = nx.single_source_dijkstra_path_length(view, (16, 8, 6)).get(voxel, math.inf)
        distances.append((rhs_start, oracle))

    result = dstar_lite(grid, (2, 2, 2), (16, 8, 6), sensor=sensor, sensor_range=6,
                        on_replan=check)
    assert len(distances) == result.replans + 1 > 5
    for rhs_start, oracle in distances:
        assert rhs_start == pytest.approx(oracle, rel=1e-12)


# ---------------------------------------------------------- random-grid properties
@st.composite
def random_grids(draw):
    shape = (draw(st.integers(2, 8)), draw(st.integers(2, 8)), draw(st.integers(1, 4)))
    density = draw(st.floats(0.0, 0.5))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    occupied = rng.random(shape) < density
    free = np.argwhere(~occupied)
    if len(free) == 0:
        occupied[0, 0, 0] = False
        free = np.argwhere(~occupied)
    start = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    goal = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    return occupied, start, goal


@settings(max_examples=300, deadline=None)
@given(case=random_grids(), sensor=st.sampled_from(["rays14", "sphere", "full"]),
       sensor_range=st.integers(1, 5), heuristic=st.sampled_from(["euclidean", "octile"]))
def test_random_grids_reach_every_reachable_goal(case, sensor, sensor_range, heuristic):
    occupied, start, goal = case
    grid = _grid(occupied)
    replans: list[tuple[float, float]] = []

    def scratch(known, voxel, rhs_start):
        replans.append((rhs_start, search_occupancy(known, voxel, goal)[1]))

    # A correct D* Lite needs far fewer attempts; an oscillating one would hit the cap.
    cap = 27 * occupied.size + 27
    if not _reachable(occupied, start, goal):
        with pytest.raises(NoPathError):
            dstar_lite(grid, start, goal, sensor=sensor, sensor_range=sensor_range,
                       heuristic=heuristic, max_steps=cap)
        return
    result = dstar_lite(grid, start, goal, sensor=sensor, sensor_range=sensor_range,
                        heuristic=heuristic, max_steps=cap, on_replan=scratch)
    assert result.reached_goal
    _check_travel(grid, result, start, goal)
    if sensor == "full":
        assert result.cost == pytest.approx(result.optimal_cost, rel=1e-12)
    for rhs_start, from_scratch in replans:
        assert rhs_start == pytest.approx(from_scratch, rel=1e-12)


@pytest.mark.parametrize("sensor", ["rays14", "sphere"])
def test_suite_worlds_never_enter_an_occupied_voxel(sensor):
    for world in [*world_suite(3, size="paper", seed=5), *world_suite(1, size="medium", seed=7)]:
        grid = VoxelGrid.from_world(world)
        start = grid.check_free_point(world.start, "start")
        goal = grid.check_free_point(world.goal, "goal")
        result = dstar_lite(grid, start, goal, sensor=sensor)
        assert result.reached_goal and result.cost_ratio >= 1.0 - 1e-12
        _check_travel(grid, result, start, goal)


def test_same_inputs_same_run():
    world = world_suite(1, size="medium", seed=3)[0]
    grid = VoxelGrid.from_world(world)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    a, b = (dstar_lite(grid, start, goal, sensor="rays14") for _ in range(2))
    assert np.array_equal(a.voxel_path, b.voxel_path)
    assert (a.replans, a.collisions, a.nodes_expanded) == (b.replans, b.collisions,
                                                           b.nodes_expanded)


# ---------------------------------------------- regression: oscillating robots
def _u_trap() -> tuple[np.ndarray, tuple[int, int, int], tuple[int, int, int]]:
    # A cup open towards -x, the robot at its bottom, the goal behind it at +x; a
    # single layer, so only the 4 in-plane axis rays see anything: the walls come
    # in late, one voxel at a time.
    occupied = np.zeros((16, 13, 1), dtype=bool)
    occupied[9, 2:11, 0] = True      # bottom of the cup
    occupied[3:10, 2, 0] = True      # sides
    occupied[3:10, 10, 0] = True
    return occupied, (8, 6, 0), (14, 6, 0)


def _serpentine() -> tuple[np.ndarray, tuple[int, int, int], tuple[int, int, int]]:
    # A winding hallway one voxel wide: walls at every odd x, gaps alternating ends.
    occupied = np.zeros((11, 9, 1), dtype=bool)
    for i, x in enumerate(range(1, 11, 2)):
        occupied[x, :, 0] = True
        occupied[x, 8 if i % 2 == 0 else 0, 0] = False
    return occupied, (0, 0, 0), (10, 0, 0)


@pytest.mark.parametrize("make", [_u_trap, _serpentine], ids=["u-trap", "serpentine"])
@pytest.mark.parametrize("sensor", ["rays14", "sphere"])
def test_no_back_and_forth_in_traps(make, sensor):
    # Public implementations have been reported to shuttle forever between two
    # voxels when walls are discovered late, e.g. in a winding 1-wide hallway
    # (mdeyo/d-star-lite#2) or around an enclosure (Sollimann/Dstar-lite-pathplanner#13).
    occupied, start, goal = make()
    grid = _grid(occupied)
    result = dstar_lite(grid, start, goal, sensor=sensor, sensor_range=3, max_steps=2000)
    assert result.reached_goal, "the robot did not get out"
    assert not _has_abab(result.voxel_path), "the robot shuttled A-B-A-B"
    _check_travel(grid, result, start, goal)
    assert result.replans > 0


def test_enclosed_goal_discovered_late_terminates_with_no_path():
    # The goal sits in a closed 3x3x3 shell the robot can only learn voxel by voxel;
    # the shuttling implementations never give up here.
    occupied = np.zeros((9, 9, 5), dtype=bool)
    occupied[5:8, 5:8, 1:4] = True
    occupied[6, 6, 2] = False
    with pytest.raises(NoPathError):
        dstar_lite(_grid(occupied), (0, 0, 0), (6, 6, 2), sensor="rays14", max_steps=5000)


# ------------------------------------------------------------- the planner state
def test_learning_updates_km_only_for_new_voxels():
    planner = DStarLite((5, 5, 1), (0, 0, 0), (4, 4, 0))
    planner.compute_shortest_path()
    assert planner.rhs_start == pytest.approx(4 * SQRT2)
    planner.move_to((1, 1, 0))
    assert planner.learn_occupied(np.array([[2, 2, 0], [2, 2, 0]])) == 1
    assert planner.km == pytest.approx(SQRT2) and planner.s_last == planner.s_start
    assert planner.learn_occupied(np.array([[2, 2, 0]])) == 0  # known: nothing changes
    assert planner.km == pytest.approx(SQRT2)
    planner.compute_shortest_path()
    assert planner.rhs_start == pytest.approx(2 + 2 * SQRT2)  # round (2, 2, 0)
    assert planner.next_voxel() in {(1, 2, 0), (2, 1, 0)}


def test_replan_is_learning_then_searching():
    wall = np.array([[2, y, 0] for y in range(4)])
    one, two = (DStarLite((5, 5, 1), (0, 0, 0), (4, 4, 0)) for _ in range(2))
    one.compute_shortest_path()
    two.compute_shortest_path()
    one.move_to((1, 1, 0))
    two.move_to((1, 1, 0))
    learned = one.learn_occupied(wall)
    expanded = one.compute_shortest_path()
    assert two.replan(wall) == (learned, expanded) == (4, expanded) and expanded > 0
    assert np.array_equal(one.g, two.g) and np.array_equal(one.rhs, two.rhs)
    assert one.km == two.km and one.next_voxel() == two.next_voxel()
    assert two.known_occupied[2, :4, 0].all() and two.known_occupied.sum() == 4


def test_replan_in_its_parallel_loop_equals_the_plain_kernel_and_keeps_the_threads():
    import numba

    from quadnav.planners import _dstar_core as core

    rng = np.random.default_rng(3)
    cells = np.argwhere(rng.random((30, 20, 6)) < 0.15)
    cells = cells[(cells != [0, 0, 0]).any(axis=1) & (cells != [29, 19, 5]).any(axis=1)]
    one, two = (DStarLite((30, 20, 6), (0, 0, 0), (29, 19, 5)) for _ in range(2))
    threads = numba.get_num_threads()
    for step, batch in enumerate(np.array_split(cells, 4)):
        one.move_to((step, step, 0))
        two.move_to((step, step, 0))
        counts = core.replan(one._state, batch)
        assert two.replan(batch) == (int(counts[0]), int(counts[1]))
        assert np.array_equal(one.g, two.g) and np.array_equal(one.rhs, two.rhs)
        assert one.km == two.km and numba.get_num_threads() == threads


@pytest.mark.parametrize("voxels", [[[5, 0, 0]], [[0, -1, 0]], [[1.5, 2.0, 0.0]], [[1, 2]]])
def test_learning_refuses_voxels_outside_the_grid_or_not_integer(voxels):
    planner = DStarLite((5, 5, 1), (0, 0, 0), (4, 4, 0))
    before = planner.known_occupied.copy()
    for learn in (planner.learn_occupied, planner.replan):
        with pytest.raises(QuadnavError, match="voxel"):
            learn(np.array(voxels))
    assert np.array_equal(planner.known_occupied, before)


def test_next_voxel_is_none_when_boxed_in():
    planner = DStarLite((3, 3, 1), (0, 0, 0), (2, 2, 0))
    planner.learn_occupied(np.array([[1, 0, 0], [0, 1, 0], [1, 1, 0]]))
    planner.compute_shortest_path()
    assert planner.rhs_start == math.inf and planner.next_voxel() is None


def test_sphere_sensor_sees_exactly_the_ball():
    occupied = np.zeros((9, 9, 9), dtype=bool)
    occupied[4 + 2, 4, 4] = occupied[4 + 2, 4 + 2, 4] = occupied[4 + 3, 4 + 3, 4] = True
    seen = SensorModel(_grid(occupied), "sphere", 3).occupied_seen((4, 4, 4))
    # Distances 2 and 2√2 ≈ 2.83 are within R = 3; 3√2 ≈ 4.24 is not.
    assert sorted(map(tuple, seen.tolist())) == [(6, 4, 4), (6, 6, 4)]


# ------------------------------------------------------------------- bad input
@pytest.mark.parametrize(("start", "goal", "match"), [
    ((9, 0, 0), (0, 0, 0), "start voxel .* outside the grid"),
    ((0, 0, 0), (1, 1, 0), "goal voxel .* inside an obstacle"),
])
def test_invalid_points(start, goal, match):
    occupied = np.zeros((3, 3, 1), dtype=bool)
    occupied[1, 1, 0] = True
    with pytest.raises(InvalidPointError, match=match):
        dstar_lite(_grid(occupied), start, goal)


@pytest.mark.parametrize(("options", "match"), [
    ({"sensor": "lidar"}, "unknown sensor 'lidar'"),
    ({"sensor_range": 0}, "sensor range must be an integer in 1..255"),
    ({"sensor": "sphere", "sensor_range": 256}, "sensor range"),
    ({"max_steps": -1}, "max_steps must be >= 0"),
    ({"heuristic": "manhattan"}, "unknown heuristic 'manhattan'"),
])
def test_bad_options(options, match):
    with pytest.raises(QuadnavError, match=match):
        dstar_lite(_grid(np.zeros((3, 3, 1))), (0, 0, 0), (2, 2, 0), **options)


def test_max_steps_stops_the_robot_early():
    result = dstar_lite(_grid(np.zeros((6, 1, 1))), (0, 0, 0), (5, 0, 0), max_steps=2)
    assert not result.reached_goal and result.num_steps == 2
    assert math.isnan(result.cost_ratio) and result.optimal_cost == 5.0


def test_exact_heuristic_ties_do_not_stop_the_search_early():
    # With the octile heuristic, k1 of every vertex on a shortest path equals
    # k1(s_start) in exact arithmetic; before h was scaled below 1, an ulp of rounding
    # stopped ComputeShortestPath with a stale rhs(s_start) on this 200k-voxel world.
    world = world_suite(1, size="large", seed=0)[0]
    grid = VoxelGrid.from_world(world)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    mismatches = []

    def scratch(known, voxel, rhs_start):
        cost = search_occupancy(known, voxel, goal, heuristic="octile")[1]
        if not rhs_start == pytest.approx(cost, rel=1e-12):
            mismatches.append((voxel, rhs_start, cost))

    result = dstar_lite(grid, start, goal, sensor="sphere", heuristic="octile",
                        on_replan=scratch)
    assert result.reached_goal and result.replans > 50
    assert mismatches == []
