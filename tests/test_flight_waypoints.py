"""Line of sight in the inflated grid, waypoint pruning and path validation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadnav.flight import InvalidPathError, prune_waypoints, segment_is_free, validate_path
from quadnav.flight.waypoints import segment_voxels
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import random_block
from quadnav.worlds import paper_world


def _grid(occupied: list[tuple[int, int, int]], shape: tuple[int, int, int] = (3, 3, 1)):
    occ = np.zeros(shape, dtype=bool)
    for index in occupied:
        occ[index] = True
    return VoxelGrid(occupied=occ, origin=np.zeros(3), resolution=1.0)


# ---------------------------------------------------------------- exact cases
def test_segment_through_the_occupied_centre_is_blocked() -> None:
    grid = _grid([(1, 1, 0)])
    assert not segment_is_free(grid, (0.5, 0.5, 0.5), (2.5, 2.5, 0.5))
    assert segment_is_free(grid, (0.5, 0.5, 0.5), (2.5, 0.5, 0.5))


def test_thin_corner_clip_is_caught() -> None:
    # From (0.5, 0.5) to (2.5, 1.02): crosses y = 1 at x ≈ 2.42, entering voxel (2, 1)
    # for its last 0.08 m.
    grid = _grid([(2, 1, 0)])
    assert not segment_is_free(grid, (0.5, 0.5, 0.5), (2.5, 1.02, 0.5))
    # The same segment stopping just short of y = 1 stays in row 0.
    assert segment_is_free(grid, (0.5, 0.5, 0.5), (2.5, 0.99, 0.5))
    # A line grazing the corner (2, 1) by 1e-6 m: sampling every cm would miss it.
    grid = _grid([(1, 1, 0)])
    a, b = np.array([0.0, 0.5, 0.5]), np.array([2.0, 1.5 + 1e-6, 0.5])
    # y(x) = 0.5 + x (0.5 + 5e-7): at x = 1 it is 1.0000005 > 1, inside voxel (1, 1).
    assert not segment_is_free(grid, a, b)


def test_diagonal_step_through_a_shared_corner_is_free() -> None:
    # Voxels (1, 0) and (0, 1) are occupied; the centre-to-centre diagonal from (0, 0)
    # to (1, 1) touches them only at the shared corner point, which is in free voxels.
    grid = _grid([(1, 0, 0), (0, 1, 0)])
    assert segment_is_free(grid, (0.5, 0.5, 0.5), (1.5, 1.5, 0.5))


def test_segment_lying_in_a_voxel_plane_may_use_either_side() -> None:
    grid = _grid([(0, 1, 0), (1, 1, 0)])  # row y in [1, 2) occupied for x < 2
    assert segment_is_free(grid, (0.2, 1.0, 0.5), (1.8, 1.0, 0.5))  # along y = 1: row 0 free
    grid = _grid([(0, 1, 0), (1, 1, 0), (0, 0, 0)])  # now both sides at x < 1 occupied
    assert not segment_is_free(grid, (0.2, 1.0, 0.5), (1.8, 1.0, 0.5))


def test_segment_leaving_the_grid_is_not_free() -> None:
    grid = _grid([])
    assert not segment_is_free(grid, (0.5, 0.5, 0.5), (3.5, 0.5, 0.5))
    assert segment_is_free(grid, (0.5, 0.5, 0.5), (2.9, 2.9, 0.9))


def test_segment_voxels_in_order() -> None:
    grid = _grid([], shape=(4, 4, 1))
    cells = segment_voxels(grid, (0.5, 0.5, 0.5), (3.5, 2.5, 0.5))
    assert cells.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0], [2, 2, 0], [3, 2, 0]]


# ------------------------------------------- random oracle: slab intersection
def _slab_free(grid: VoxelGrid, a: np.ndarray, b: np.ndarray) -> bool:
    """Independent oracle: the segment is inside the grid's box and overlaps no
    occupied voxel's box over a positive length (the slab method, per voxel)."""
    upper = grid.origin + np.array(grid.shape) * grid.resolution
    if np.any(np.minimum(a, b) < grid.origin) or np.any(np.maximum(a, b) > upper):
        return False
    lo = grid.origin + np.argwhere(grid.occupied) * grid.resolution
    hi = lo + grid.resolution
    d = b - a
    t1, t2 = (lo - a) / d, (hi - a) / d
    enter = np.maximum(np.minimum(t1, t2).max(axis=1), 0.0)
    leave = np.minimum(np.maximum(t1, t2).min(axis=1), 1.0)
    return not np.any(leave - enter > 1e-12)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.3))
def test_segment_is_free_agrees_with_the_slab_oracle(seed: int, density: float) -> None:
    rng = np.random.default_rng(seed)
    grid = VoxelGrid(occupied=rng.random((6, 5, 3)) < density,
                     origin=np.array([-1.0, 0.5, 0.0]), resolution=0.5)
    upper = grid.origin + np.array(grid.shape) * grid.resolution
    # Random segments, some sticking out of the grid (random floats never lie in a plane).
    a = rng.uniform(grid.origin - 0.1, upper + 0.1)
    b = a + rng.normal(scale=0.7, size=3)
    assert segment_is_free(grid, a, b) == _slab_free(grid, a, b)


# --------------------------------------------------------------- pruning
def test_paper_path_prunes_to_six_waypoints() -> None:
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    plan = astar(grid, (2, 2, 2), (16, 8, 6), start_point=world.start, goal_point=world.goal)
    keep = prune_waypoints(grid, plan.metric_path)
    assert len(plan.metric_path) == 17
    assert len(keep) == 6 and keep[0] == 0 and keep[-1] == 16


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_pruning_keeps_every_segment_free(seed: int) -> None:
    world = random_block(seed=seed)
    grid = VoxelGrid.from_world(world)
    start, goal = grid.point_to_index(world.start), grid.point_to_index(world.goal)
    planned = astar(grid, start, goal, start_point=world.start, goal_point=world.goal)
    path = validate_path(grid, world, planned.metric_path)  # a planned path is valid
    assert len(planned.metric_path) <= len(path) <= len(planned.metric_path) + 2
    assert all(segment_is_free(grid, a, b) for a, b in itertools.pairwise(path))
    keep = prune_waypoints(grid, path)
    assert keep[0] == 0 and keep[-1] == len(path) - 1
    assert np.all(np.diff(keep) > 0)
    kept = path[keep]
    assert all(segment_is_free(grid, a, b) for a, b in itertools.pairwise(kept))
    # Nothing more could be dropped by the rule: each kept interior waypoint is
    # there because the previous kept one does not see the point after it.
    for prev, here in itertools.pairwise(keep[:-1]):
        assert not segment_is_free(grid, path[prev], path[here + 1])


def test_pruning_short_paths() -> None:
    grid = _grid([])
    assert prune_waypoints(grid, np.zeros((0, 3))).tolist() == []
    assert prune_waypoints(grid, np.array([[0.5, 0.5, 0.5]])).tolist() == [0]
    line = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [2.5, 0.5, 0.5], [2.5, 1.5, 0.5]])
    assert prune_waypoints(grid, line).tolist() == [0, 3]


# ------------------------------------------------------------ validation
@pytest.fixture(scope="module")
def paper() -> tuple:
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    plan = astar(grid, (2, 2, 2), (16, 8, 6), start_point=world.start, goal_point=world.goal)
    return world, grid, plan.metric_path


def test_validate_accepts_the_planned_path(paper: tuple) -> None:
    world, grid, path = paper
    points = validate_path(grid, world, path.tolist())
    np.testing.assert_array_equal(points, path)


def test_validate_adds_exact_ends_and_merges_repeats(paper: tuple) -> None:
    world, grid, path = paper
    centres = grid.index_to_point(grid.point_to_index(path))
    stalled = np.vstack([centres[:3], centres[2:3], centres[3:]])  # a null move
    points = validate_path(grid, world, stalled)
    assert len(points) == len(path) + 2
    np.testing.assert_array_equal(points[0], world.start)
    np.testing.assert_array_equal(points[-1], world.goal)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda p: [], "the path is empty"),
        (lambda p: p[:, :2], "list of [x, y, z] points"),
        (lambda p: np.vstack([p[:1], [[np.nan, 0, 1]], p[1:]]), "is not finite"),
        (lambda p: np.vstack([p[:1], [[-2.5, -1.5, 0.5]], p]), "leaves the world bounds"),
        (lambda p: np.vstack([p[:1], p[-1:]]), "crosses an obstacle inflated by 0.2 m"),
        (lambda p: p[1:], "the path starts at"),
        (lambda p: p[:-2], "the path ends at"),
    ],
)
def test_validate_rejects_bad_paths(paper: tuple, mutate, message: str) -> None:
    world, grid, path = paper
    with pytest.raises(InvalidPathError, match=message.replace("[", r"\[").replace("]", r"\]")):
        validate_path(grid, world, mutate(path))


def test_validate_routes_an_off_centre_goal_through_its_voxel_centre() -> None:
    world = random_block(seed=1658)  # the exact goal does not see the last voxel centre
    grid = VoxelGrid.from_world(world)
    start, goal = grid.point_to_index(world.start), grid.point_to_index(world.goal)
    planned = astar(grid, start, goal, start_point=world.start, goal_point=world.goal)
    assert not segment_is_free(grid, *planned.metric_path[-2:])
    points = validate_path(grid, world, planned.metric_path)
    assert len(points) == len(planned.metric_path) + 1
    np.testing.assert_array_equal(points[-2], grid.index_to_point(goal))


def test_validate_names_the_mismatched_world(paper: tuple) -> None:
    world, grid, path = paper
    other = world.with_endpoints((-1.5, 1.5, 0.5), world.goal)
    with pytest.raises(InvalidPathError, match=r"world's start is \[-1.5, 1.5, 0.5\] m"):
        validate_path(grid, other, path)
