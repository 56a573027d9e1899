"""safe_trajectory's result describes the trajectory it returns, whatever round it stops in."""

from __future__ import annotations

import numpy as np
import pytest

from quadnav.flight import SafeTrajectory, block_distances, prune_waypoints, safe_trajectory
from quadnav.flight.trajectory import SAMPLE_DT_S, duration_s
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worlds import paper_world

WORLD = paper_world()
CLEARANCE_M = 0.30


@pytest.fixture(scope="module")
def paper_path() -> tuple[np.ndarray, np.ndarray]:
    grid = VoxelGrid.from_world(WORLD)
    plan = astar(grid, (2, 2, 2), (16, 8, 6), start_point=WORLD.start, goal_point=WORLD.goal)
    return plan.metric_path, prune_waypoints(grid, plan.metric_path)


def _along(path: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The points at positions ``keep`` along ``path`` (``i + 0.5``: a segment's midpoint)."""
    low = np.floor(keep).astype(np.int64)
    half = keep != low
    points = path[low].copy()
    points[half] = 0.5 * (path[low[half]] + path[low[half] + 1])
    return points


def _assert_self_consistent(path: np.ndarray, result: SafeTrajectory) -> None:
    _assert_self_consistent_at(path, result, CLEARANCE_M)


def _assert_self_consistent_at(path: np.ndarray, result: SafeTrajectory, clearance_m: float
                               ) -> None:
    """Speed, waypoints and figures are those of ``result.trajectory`` itself."""
    trajectory = result.trajectory
    np.testing.assert_array_equal(result.waypoints, _along(path, result.keep))
    np.testing.assert_allclose(trajectory.points, result.waypoints)  # type: ignore[attr-defined]
    lengths = np.linalg.norm(np.diff(result.waypoints, axis=0), axis=1)
    assert duration_s(trajectory) == pytest.approx(lengths.sum() / result.speed_m_s)
    times = np.append(np.arange(0.0, duration_s(trajectory), SAMPLE_DT_S),
                      duration_s(trajectory))
    flats = [trajectory.update(t) for t in times]  # type: ignore[attr-defined]
    points = np.array([f["x"] for f in flats])
    clearance = float(block_distances(WORLD, points).min())
    peak = max(float(np.linalg.norm(f["x_ddot"])) for f in flats)
    jerk = max(float(np.linalg.norm(f["x_dddot"])) for f in flats)
    assert result.min_clearance_m == pytest.approx(clearance)
    assert result.peak_acceleration_m_s2 == pytest.approx(peak)
    assert result.peak_jerk_m_s3 == pytest.approx(jerk)
    inside = np.all((points >= WORLD.lower) & (points <= WORLD.upper), axis=1).all()
    assert result.safe == bool(inside and clearance >= clearance_m)


@pytest.mark.parametrize("max_rounds", [1, 2, 3, 4, 6])
def test_result_describes_its_trajectory_when_the_rounds_run_out(paper_path, max_rounds) -> None:
    # With few rounds the refinement stops mid-way: after restoring waypoints, or after
    # slowing a safe trajectory down to the acceleration limit.
    path, keep = paper_path
    result = safe_trajectory(WORLD, path, keep, 1.0, CLEARANCE_M, max_acceleration_m_s2=3.0,
                             max_rounds=max_rounds)
    _assert_self_consistent(path, result)


def test_enough_rounds_give_a_safe_trajectory_within_the_limit(paper_path) -> None:
    path, keep = paper_path
    result = safe_trajectory(WORLD, path, keep, 1.0, CLEARANCE_M, max_acceleration_m_s2=3.0)
    _assert_self_consistent(path, result)
    assert result.safe and result.speed_m_s < 1.0
    assert result.peak_acceleration_m_s2 <= 3.0


def test_segment_midpoints_keep_a_clearance_the_path_points_alone_could_not(paper_path) -> None:
    # The Hummingbird's 0.27 m + 0.05 m: restoring every path point leaves pieces
    # between neighbouring voxel centres that bow nearer the pillars than 0.32 m; their
    # segments' midpoints pin them to the path's straight lines, 0.354 m from a block.
    path, keep = paper_path
    result = safe_trajectory(WORLD, path, keep, 1.0, 0.32, max_acceleration_m_s2=3.0)
    _assert_self_consistent_at(path, result, 0.32)
    assert result.safe and result.min_clearance_m >= 0.32
    assert np.any(result.keep % 1 == 0.5)
    points = _along(path, np.arange(len(path), dtype=float))
    assert result.waypoints.shape[0] <= 2 * len(points) - 1


def test_a_clearance_the_path_cannot_keep_is_still_slowed_to_the_limit(paper_path) -> None:
    # The A* path's own straight segments come within 0.354 m of a pillar, so no
    # waypoint can keep 0.36 m; the acceleration limit still holds.
    path, keep = paper_path
    result = safe_trajectory(WORLD, path, keep, 1.0, 0.36, max_acceleration_m_s2=3.0)
    assert not result.safe and result.min_clearance_m < 0.36
    assert result.speed_m_s < 1.0 and result.peak_acceleration_m_s2 <= 3.0
    unlimited = safe_trajectory(WORLD, path, keep, 1.0, 0.36)
    assert unlimited.speed_m_s == 1.0 and unlimited.peak_acceleration_m_s2 > 3.0
    np.testing.assert_array_equal(unlimited.keep, result.keep)  # the same curve, slower


@pytest.mark.parametrize(("offset_m", "keeps_margin"), [(0.055, False), (0.065, True)])
def test_the_bounds_margin_is_part_of_the_safety_check(offset_m: float, keeps_margin: bool
                                                       ) -> None:
    # An L-shaped path along two walls of an empty box, offset_m inside them; min-snap
    # overshoots the corner outwards by about 0.012 m. The judge counts a flown point
    # out of bounds, so a safe trajectory keeps the tracking margin inside them.
    from quadnav.worlds import World

    world = World(bounds=(0.0, 4.0, 0.0, 4.0, 0.0, 2.0))
    leg = np.linspace(offset_m, 4.0 - offset_m, 17)
    wall = np.full(17, 4.0 - offset_m)
    path = np.concatenate([np.stack([leg, wall, np.ones(17)], axis=1),
                           np.stack([wall[1:], leg[-2::-1], np.ones(16)], axis=1)])
    keep = np.array([0, 16, len(path) - 1])
    margin = 0.05

    def inside(result: SafeTrajectory) -> float:
        end = duration_s(result.trajectory)
        times = np.append(np.arange(0.0, end, SAMPLE_DT_S), end)
        p = np.array([result.trajectory.update(t)["x"] for t in times])  # type: ignore[attr-defined]
        return float(np.min(np.minimum(p - world.lower, world.upper - p)))

    loose = safe_trajectory(world, path, keep, 1.0, 0.0)
    kept = safe_trajectory(world, path, keep, 1.0, 0.0, bounds_margin_m=margin)
    assert loose.safe and 0.0 < inside(loose) < offset_m
    assert kept.safe == keeps_margin == (inside(kept) >= margin)


def test_a_path_that_loops_back_is_split_at_a_point_rotorpy_keeps() -> None:
    # The piece from A to B passes 0.25 m over a block (0.3 m asked). Halfway by index
    # the path is back at A: restoring that point would be merged away (RotorPy drops
    # a waypoint within 0.1 m of the previous one) and the rounds would stall on it,
    # never reaching the acceleration limit. The nearest point RotorPy keeps splits it.
    from quadnav.worlds import World
    from quadnav.worlds.world import Block

    world = World(bounds=(0.0, 4.0, 0.0, 2.0, 0.0, 3.0),
                  blocks=(Block((1.8, 2.2, 0.5, 1.5, 0.2, 0.75)),))
    a, b = [1.0, 1.0, 1.0], [3.0, 1.0, 1.0]
    path = np.array([a, [1.5, 1.0, 2.0], a, [2.5, 1.0, 2.0], b])
    result = safe_trajectory(world, path, np.array([0, 4]), 1.0, 0.3, 1.5)
    assert result.safe and result.min_clearance_m >= 0.3
    assert result.speed_m_s < 1.0 and result.peak_acceleration_m_s2 <= 1.5
    assert 2.0 not in result.keep.tolist()
    np.testing.assert_array_equal(result.waypoints, _along(path, result.keep))


def test_split_points() -> None:
    from quadnav.flight.trajectory import _split_point

    line = np.stack([np.arange(9) * 0.125, np.zeros(9), np.zeros(9)], axis=1)  # 0.125 m apart
    assert _split_point(line, 0, 8) == 4  # the path point halfway by index
    assert _split_point(line, 0, 2) == 1  # neighbours: their segment's midpoint
    assert _split_point(line, 0, 1) == -1  # a midpoint piece
    short = line / 2.0  # halves of 0.031 m: RotorPy would drop the midpoint
    assert _split_point(short, 0, 2) == -1
    back = line.copy()
    back[4] = back[0]  # the halfway point is the piece's start
    assert _split_point(back, 0, 8) in (2, 6)


@pytest.mark.parametrize("max_jerk", [3.0, 1.0])
def test_the_jerk_limit_slows_the_same_curve(paper_path, max_jerk: float) -> None:
    path, keep = paper_path
    loose = safe_trajectory(WORLD, path, keep, 1.0, CLEARANCE_M, max_acceleration_m_s2=1.5)
    limited = safe_trajectory(WORLD, path, keep, 1.0, CLEARANCE_M, max_acceleration_m_s2=1.5,
                              max_jerk_m_s3=max_jerk)
    _assert_self_consistent(path, limited)
    assert loose.peak_jerk_m_s3 > max_jerk  # the limit binds
    assert limited.peak_jerk_m_s3 <= max_jerk and limited.peak_acceleration_m_s2 <= 1.5
    assert limited.speed_m_s < loose.speed_m_s
    np.testing.assert_array_equal(limited.keep, loose.keep)  # the same waypoints, slower


def test_a_piece_that_cannot_be_split_has_its_neighbours_split() -> None:
    # A generalist's path in a paper-size maze (maze:paper:50 world 34): a short
    # diagonal first step, then 0.5 m pieces. The piece from the first midpoint to
    # the next path point cannot be split, and the long piece beside it pulled it
    # to 0.249 m of a block (a collision for the Crazyflie's 0.25 m); the straight
    # path keeps 0.407 m.
    from quadnav.flight import FlightSettings, validate_path
    from quadnav.worldgen.families import world_suite

    world = world_suite(35, family="maze", size="paper", seed=0)[34]
    flown = [[-0.837, 0.774, 0.6], [-0.625, 1.125, 0.875], [-0.375, 1.125, 0.875],
             [-0.125, 1.125, 0.875], [0.125, 1.125, 0.875], [0.375, 1.125, 0.875],
             [0.625, 1.375, 1.125], [0.875, 1.375, 1.125], [1.125, 1.375, 1.125],
             [1.344, 1.343, 1.403]]
    grid = VoxelGrid.from_world(world)
    path = validate_path(grid, world, flown)  # as quadnav.flight.fly_path prepares it
    keep = prune_waypoints(grid, path)
    assert float(block_distances(world, path).min()) > 0.4
    settings = FlightSettings()
    clearance = settings.collision_radius_m + settings.tracking_margin_m
    result = safe_trajectory(world, path, keep, settings.speed_m_s, clearance,
                             settings.max_acceleration_m_s2,
                             bounds_margin_m=settings.tracking_margin_m,
                             max_jerk_m_s3=settings.max_jerk_m_s3)
    assert result.safe and result.min_clearance_m >= clearance
