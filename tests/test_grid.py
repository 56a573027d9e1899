"""Voxel grid: the box-distance rule, conversions and the 27 actions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from oracles import naive_occupancy
from quadnav.errors import InvalidPointError
from quadnav.grid import ACTION_COSTS, ACTIONS, NULL_ACTION, VoxelGrid, action_set
from quadnav.worldgen import random_block
from quadnav.worlds import Block, World


def test_paper_map_is_20_16_8(paper):
    grid = VoxelGrid.from_world(paper)
    assert grid.shape == (20, 16, 8)
    # Each 0.5 m pillar covers 2x2 voxels, and the margin adds one voxel ring: 4x4 columns.
    assert grid.occupied.sum() == 4 * 4 * 4 * 8


def test_margin_rule_on_a_hand_made_map():
    world = World((0, 1, 0, 1, 0, 0.25), (Block((0.5, 0.75, 0.5, 0.75, 0, 0.25)),))
    zero = VoxelGrid.from_world(world, 0.25, 0.0)
    # Touching voxels are at distance 0, so they count even with no margin.
    assert zero.occupied[..., 0].astype(int).tolist() == [
        [0, 0, 0, 0], [0, 1, 1, 1], [0, 1, 1, 1], [0, 1, 1, 1],
    ]
    wide = VoxelGrid.from_world(world, 0.25, 0.26)
    assert wide.occupied[..., 0].astype(int).tolist() == [
        [0, 1, 1, 1], [1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 1, 1],
    ]
    # The voxel (0, 0) is sqrt(2) * 0.25 = 0.354 m away.
    assert VoxelGrid.from_world(world, 0.25, 0.36).occupied.all()


@given(seed=st.integers(0, 10_000), margin=st.sampled_from([0.0, 0.1, 0.2, 0.3]),
       resolution=st.sampled_from([0.25, 0.3, 0.5]))
def test_vectorised_occupancy_equals_naive_loop(seed, margin, resolution):
    world = random_block(num_blocks=3, seed=seed)
    grid = VoxelGrid.from_world(world, resolution, margin)
    np.testing.assert_array_equal(grid.occupied, naive_occupancy(world, resolution, margin))


def test_voxels_whose_centre_overhangs_the_bounds_are_occupied():
    # RotorPy's World.grid_forest makes worlds like 8.4 x 6.8 m: not multiples of 0.25.
    world = World((0, 8.4, 0, 6.8, 0, 4.0), ())
    grid = VoxelGrid.from_world(world, 0.25, 0.2)
    assert grid.shape == (34, 28, 16)
    # x: the last layer spans 8.25-8.5, centre 8.375 inside; y: 6.75-7.0, centre 6.875 out.
    assert not grid.occupied[33, :27].any() and grid.occupied[:, 27].all()
    assert grid.occupied.sum() == 34 * 16
    free = grid.index_to_point(np.argwhere(~grid.occupied))
    assert (free <= world.upper).all()  # every free voxel's centre lies in the world
    # A centre exactly on the bound is inside: 5 m at 0.4 m voxels ends on 5.0.
    assert not VoxelGrid.from_world(World((0, 5, 0, 5, 0, 5), ()), 0.4, 0.0).occupied.any()


def test_index_point_conversions(paper):
    grid = VoxelGrid.from_world(paper)
    assert grid.point_to_index(paper.start).tolist() == [2, 2, 2]
    assert grid.point_to_index(paper.goal).tolist() == [16, 8, 6]
    assert grid.index_to_point((0, 0, 0)).tolist() == [-1.875, -1.875, 0.125]
    rng = np.random.default_rng(0)
    index = rng.integers(0, grid.shape, size=(100, 3))
    np.testing.assert_array_equal(grid.point_to_index(grid.index_to_point(index)), index)
    assert grid.in_bounds((19, 15, 7)) and not grid.in_bounds((20, 0, 0))
    assert grid.in_bounds(np.array([[0, 0, 0], [-1, 0, 0]])).tolist() == [True, False]


def test_actions():
    assert ACTIONS.shape == (27, 3)
    assert {tuple(a) for a in ACTIONS} == {(x, y, z) for x in (-1, 0, 1) for y in (-1, 0, 1)
                                          for z in (-1, 0, 1)}
    assert ACTIONS[NULL_ACTION].tolist() == [0, 0, 0]
    assert sorted(set(np.round(ACTION_COSTS, 6))) == [0.0, 1.0, 1.414214, 1.732051]
    assert len(action_set()) == 27 and NULL_ACTION not in action_set(include_null=False)
    with pytest.raises(ValueError):
        ACTIONS[0, 0] = 5


def test_check_free_errors(paper):
    grid = VoxelGrid.from_world(paper)
    with pytest.raises(InvalidPointError, match="outside the grid"):
        grid.check_free((20, 0, 0), "start")
    with pytest.raises(InvalidPointError, match=r"goal voxel \[2, 4, 0\].*inside an obstacle"):
        grid.check_free((2, 4, 0), "goal")
    with pytest.raises(InvalidPointError, match="3 integer"):
        grid.check_free((1.5, 0, 0), "start")
    with pytest.raises(InvalidPointError, match="inside an obstacle"):
        grid.check_free_point((-1.25, -0.75, 1.0), "start")
    assert grid.check_free_point(paper.start, "start") == (2, 2, 2)


def test_bad_resolution(paper):
    with pytest.raises(InvalidPointError, match="resolution"):
        VoxelGrid.from_world(paper, resolution=0)
