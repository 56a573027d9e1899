"""cost_to_go: one Dijkstra from the goal, checked against A* and networkx."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from oracles import grid_graph
from quadnav.errors import InvalidPointError, QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar, cost_to_go, search_occupancy


def test_tiny_map_exact():
    occupied = np.zeros((3, 3, 1), dtype=bool)
    occupied[1, 0:2, 0] = True  # a wall with a gap at y = 2
    cost = cost_to_go(occupied, (0, 0, 0))
    assert cost.dtype == np.float64 and cost.shape == (3, 3, 1)
    assert cost[0, 0, 0] == 0.0
    assert cost[2, 0, 0] == pytest.approx(2 + 2 * math.sqrt(2))
    assert cost[1, 2, 0] == pytest.approx(1 + math.sqrt(2))
    assert np.isinf(cost[occupied]).all()


def test_unreachable_and_grid_input():
    occupied = np.zeros((3, 3, 3), dtype=bool)
    occupied[1] = True
    grid = VoxelGrid(occupied, np.zeros(3), 0.5)
    cost = cost_to_go(grid, (0, 1, 2))
    assert np.isinf(cost[1:]).all() and np.isfinite(cost[0]).all()
    assert cost[0, 0, 0] == pytest.approx(math.sqrt(2) + 1)


def test_equals_astar_from_random_voxels():
    rng = np.random.default_rng(7)
    occupied = rng.random((24, 20, 8)) < 0.3
    free = np.argwhere(~occupied)
    goal = tuple(int(v) for v in free[rng.integers(len(free))])
    cost = cost_to_go(occupied, goal)
    for index in rng.choice(len(free), 60, replace=False):
        start = tuple(int(v) for v in free[index])
        _, expected, _ = search_occupancy(occupied, start, goal)
        assert cost[start] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        if math.isfinite(expected):
            assert cost[start] == pytest.approx(astar(VoxelGrid(occupied, np.zeros(3), 1.0),
                                                      start, goal).cost, rel=1e-12)


def test_equals_scikit_image_mcp():
    from skimage.graph import MCP_Geometric

    rng = np.random.default_rng(3)
    for _ in range(5):
        occupied = rng.random((12, 10, 6)) < 0.25
        free = np.argwhere(~occupied)
        goal = tuple(int(v) for v in free[rng.integers(len(free))])
        # MCP_Geometric charges a move the mean of the two voxels' costs times its
        # length, so unit cost in free voxels gives the step lengths 1, √2, √3.
        mcp = MCP_Geometric(np.where(occupied, np.inf, 1.0), fully_connected=True)
        expected, _ = mcp.find_costs([goal])
        np.testing.assert_allclose(cost_to_go(occupied, goal), expected, rtol=1e-12)


@given(
    occupied=arrays(np.bool_, st.tuples(st.integers(1, 6), st.integers(1, 6), st.integers(1, 4)),
                    elements=st.booleans() | st.just(False)),
    data=st.data(),
)
def test_equals_networkx(occupied, data):
    free = np.argwhere(~occupied)
    assume(len(free) >= 1)
    goal = tuple(int(v) for v in free[data.draw(st.integers(0, len(free) - 1))])
    lengths = nx.single_source_dijkstra_path_length(grid_graph(occupied), goal)
    expected = np.full(occupied.shape, np.inf)
    for node, length in lengths.items():
        expected[node] = length
    np.testing.assert_allclose(cost_to_go(occupied, goal), expected, rtol=1e-12, atol=1e-12)


def test_bad_goal_and_input():
    occupied = np.zeros((2, 2, 2), dtype=bool)
    occupied[1, 1, 1] = True
    with pytest.raises(InvalidPointError, match=r"goal voxel \[1, 1, 1\].*inside an obstacle"):
        cost_to_go(occupied, (1, 1, 1))
    with pytest.raises(InvalidPointError, match=r"goal voxel \[2, 0, 0\] lies outside"):
        cost_to_go(occupied, (2, 0, 0))
    with pytest.raises(QuadnavError, match="occupancy must be a 3-D bool array"):
        cost_to_go(np.zeros((2, 2)), (0, 0))
