"""Voxel grid: the box-distance rule, conversions and the 27 actions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from oracles import naive_occupancy
from quadnav.errors import InvalidPointError, QuadnavWarning
from quadnav.grid import (
    ACTION_COSTS,
    ACTIONS,
    NULL_ACTION,
    VoxelGrid,
    action_set,
    with_free_endpoints,
)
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


def _wall_world(*blocks: tuple[float, ...]) -> World:
    return World((0, 4, 0, 2, 0, 1), tuple(Block(b) for b in blocks),
                 start=(1.05, 1.1, 0.6), goal=(3.5, 1.0, 0.5))


def test_an_endpoint_within_the_margin_moves_to_the_nearest_free_voxel_in_sight():
    # A wall at x 1.1-1.3: the start 0.05 m before it lies in inflated voxels x = 3 and 4.
    world = _wall_world((1.1, 1.3, 0, 2, 0, 1))
    grid = VoxelGrid.from_world(world)
    assert grid.occupied[tuple(grid.point_to_index(world.start))]
    point, distance = grid.free_endpoint(world, world.start, "start")
    # The free voxels nearest to it: x = 2 (box 0.5-0.75 m, 0.35 m from the wall).
    assert point == (0.625, 1.125, 0.625)
    assert distance == pytest.approx(np.linalg.norm(np.subtract(point, world.start)))
    index = grid.point_to_index(point)
    assert not grid.occupied[tuple(index)]
    free = np.argwhere(~grid.occupied)
    nearest = np.linalg.norm(grid.index_to_point(free) - world.start, axis=1).min()
    assert distance == pytest.approx(nearest)
    # A free voxel's point stays where it is.
    assert grid.free_endpoint(world, world.goal, "goal") == (world.goal, 0.0)
    with pytest.warns(QuadnavWarning, match=r"start \[1.05, 1.1, 0.6\] m lies within the 0.2 m "
                                              r"margin of an obstacle; moved 0.4\d+ m to "
                                              r"\[0.625, 1.125, 0.625\] m"):
        moved = with_free_endpoints(world, grid)
    assert (moved.start, moved.goal) == (point, world.goal)
    assert with_free_endpoints(moved, grid) is moved  # nothing left to move
    # Every command's task and the env's pool take the same voxel.
    from quadnav.envs.pool import WorldPool
    from quadnav.navigation import NavigationTask

    with pytest.warns(QuadnavWarning, match="world 'world': start"):
        assert NavigationTask.from_world(world).start == tuple(index)
    with pytest.warns(QuadnavWarning, match="world 'world': start"):
        assert WorldPool.from_worlds([world]).arrays.start[0].tolist() == index.tolist()


def test_an_endpoint_is_never_moved_through_a_block_nor_out_of_one():
    # A 3 cm plate at x 1.0-1.03 and a wall 0.27 m beyond it: every voxel between is
    # inflated, and the free voxels nearest to the start lie behind the plate.
    world = _wall_world((1.0, 1.03, 0, 2, 0, 1), (1.3, 2.0, 0, 2, 0, 1))
    grid = VoxelGrid.from_world(world)
    free = np.argwhere(~grid.occupied)
    assert np.linalg.norm(grid.index_to_point(free) - world.start, axis=1).min() < 0.7
    with pytest.raises(InvalidPointError, match=r"start \[1.05, 1.1, 0.6\] m lies within the "
                                                r"0.2 m margin of an obstacle, and no free "
                                                r"voxel's centre within 0.7 m of it is in plain "
                                                r"sight; move it or lower --margin"):
        grid.free_endpoint(world, world.start, "start")
    with pytest.raises(InvalidPointError, match=r"goal \[1.5, 1.0, 0.5\] m lies inside an "
                                                "obstacle$"):
        grid.free_endpoint(world, (1.5, 1.0, 0.5), "goal")
    with pytest.raises(InvalidPointError, match="outside the grid"):
        grid.free_endpoint(world, (5.0, 1.0, 0.5), "goal")


def test_bad_resolution(paper):
    with pytest.raises(InvalidPointError, match="resolution"):
        VoxelGrid.from_world(paper, resolution=0)
