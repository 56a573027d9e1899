"""A* and Dijkstra: exact answers on tiny maps, networkx as an oracle, errors."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from oracles import grid_graph
from quadnav.errors import InvalidPointError, NoPathError, QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar, dijkstra, path_cost, search_occupancy
from quadnav.worlds import World


def _grid(occupied):
    return VoxelGrid(np.asarray(occupied, dtype=bool), np.zeros(3), 1.0)


def test_straight_corridor():
    result = astar(_grid(np.zeros((4, 1, 1))), (0, 0, 0), (3, 0, 0))
    assert result.voxel_path.tolist() == [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]
    assert result.cost == 3.0
    assert result.metric_path.tolist() == [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5],
                                           [2.5, 0.5, 0.5], [3.5, 0.5, 0.5]]


def test_space_diagonal_is_taken():
    result = astar(_grid(np.zeros((3, 3, 3))), (0, 0, 0), (2, 2, 2))
    assert result.voxel_path.tolist() == [[0, 0, 0], [1, 1, 1], [2, 2, 2]]
    assert result.cost == pytest.approx(2 * math.sqrt(3))


def test_wall_forces_a_unique_detour():
    # A 3x3 slab with the middle column blocked except at y = 2.
    occupied = np.zeros((3, 3, 1), dtype=bool)
    occupied[1, 0:2, 0] = True
    for planner in (astar, dijkstra):
        result = planner(_grid(occupied), (0, 0, 0), (2, 0, 0))
        assert result.voxel_path.tolist() == [[0, 0, 0], [0, 1, 0], [1, 2, 0], [2, 1, 0],
                                              [2, 0, 0]]
        assert result.cost == pytest.approx(2 + 2 * math.sqrt(2))


def test_paper_map_optimum(paper):
    grid = VoxelGrid.from_world(paper)
    result = astar(grid, (2, 2, 2), (16, 8, 6), start_point=paper.start, goal_point=paper.goal)
    assert result.cost == pytest.approx(12 + 4 * math.sqrt(3) - 0 * math.sqrt(2))
    assert result.cost == pytest.approx(dijkstra(grid, (2, 2, 2), (16, 8, 6)).cost)
    assert result.metric_path[0].tolist() == list(paper.start)
    assert result.metric_path[-1].tolist() == list(paper.goal)
    assert result.cost == pytest.approx(path_cost(result.voxel_path))
    assert not grid.occupied[tuple(result.voxel_path.T)].any()
    # The original code reported 17.93 voxels as the optimum; that is the optimum to the
    # voxel one short of the goal in x, (15, 8, 6) (docs/design.md, "Departures").
    assert astar(grid, (2, 2, 2), (15, 8, 6)).cost == pytest.approx(17.928, abs=1e-3)


def test_astar_expands_fewer_nodes_than_dijkstra(paper):
    grid = VoxelGrid.from_world(paper)
    assert (astar(grid, (2, 2, 2), (16, 8, 6)).nodes_expanded
            < dijkstra(grid, (2, 2, 2), (16, 8, 6)).nodes_expanded)


@given(
    occupied=arrays(np.bool_, st.tuples(st.integers(1, 7), st.integers(1, 7), st.integers(1, 4)),
                    elements=st.booleans() | st.just(False)),
    data=st.data(),
)
def test_cost_equals_networkx_and_dijkstra(occupied, data):
    free = np.argwhere(~occupied)
    assume(len(free) >= 2)
    start = tuple(free[data.draw(st.integers(0, len(free) - 1))])
    goal = tuple(free[data.draw(st.integers(0, len(free) - 1))])
    graph = grid_graph(occupied)
    try:
        expected = nx.dijkstra_path_length(graph, start, goal)
    except nx.NetworkXNoPath:
        with pytest.raises(NoPathError):
            astar(_grid(occupied), start, goal)
        return
    octile = astar(_grid(occupied), start, goal)  # the default heuristic
    euclid = astar(_grid(occupied), start, goal, heuristic="euclidean")  # the paper's
    d = dijkstra(_grid(occupied), start, goal)
    for plan in (octile, euclid, d):
        assert plan.cost == pytest.approx(expected, abs=1e-9), plan.planner
        assert path_cost(plan.voxel_path) == pytest.approx(plan.cost)
        steps = np.abs(np.diff(plan.voxel_path, axis=0))
        assert steps.max(initial=1) == 1 and (steps.sum(axis=1) > 0).all()
        assert not occupied[tuple(plan.voxel_path.T)].any()
        assert plan.voxel_path[0].tolist() == list(start)
        assert plan.voxel_path[-1].tolist() == list(goal)
    # A tighter consistent heuristic never expands more voxels (ties aside, which go
    # to the deeper node in both).
    assert octile.nodes_expanded <= d.nodes_expanded
    assert euclid.nodes_expanded <= d.nodes_expanded


def test_octile_heuristic_is_exact_on_an_empty_grid():
    grid = _grid(np.zeros((9, 7, 5)))
    result = astar(grid, (0, 0, 0), (8, 6, 4), heuristic="octile")
    assert result.cost == pytest.approx(4 * math.sqrt(3) + 2 * math.sqrt(2) + 2)
    # With an exact heuristic and ties to the deeper node, only the path is expanded.
    assert result.nodes_expanded == len(result.voxel_path)
    with pytest.raises(QuadnavError, match="unknown heuristic 'manhattan'"):
        astar(grid, (0, 0, 0), (1, 1, 1), heuristic="manhattan")


def test_start_equals_goal():
    result = astar(_grid(np.zeros((2, 2, 2))), (1, 1, 1), (1, 1, 1))
    assert result.cost == 0 and result.voxel_path.tolist() == [[1, 1, 1]]


def test_errors():
    occupied = np.zeros((5, 1, 1), dtype=bool)
    occupied[2] = True
    grid = _grid(occupied)
    with pytest.raises(NoPathError, match=r"no collision-free path from voxel \[0, 0, 0\]"):
        astar(grid, (0, 0, 0), (4, 0, 0))
    with pytest.raises(InvalidPointError, match=r"start voxel \[2, 0, 0\].*inside an obstacle"):
        astar(grid, (2, 0, 0), (4, 0, 0))
    with pytest.raises(InvalidPointError, match=r"goal voxel \[9, 0, 0\] lies outside"):
        dijkstra(grid, (0, 0, 0), (9, 0, 0))


def test_low_level_search_reports_unreachable():
    occupied = np.zeros((3, 3, 3), dtype=bool)
    occupied[1] = True
    path, cost, expanded = search_occupancy(occupied, (0, 0, 0), (2, 2, 2))
    assert path.shape == (0, 3) and math.isinf(cost) and expanded == 9


def test_world_plan_on_unit_world():
    world = World((0, 2, 0, 1, 0, 1), start=(0.1, 0.1, 0.1), goal=(1.9, 0.9, 0.9))
    grid = VoxelGrid.from_world(world, 0.5, 0.0)
    result = astar(grid, grid.point_to_index(world.start), grid.point_to_index(world.goal),
                   start_point=world.start, goal_point=world.goal)
    assert result.cost == pytest.approx(math.sqrt(3) + 2)
