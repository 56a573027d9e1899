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


def _assert_self_consistent(path: np.ndarray, result: SafeTrajectory) -> None:
    """Speed, waypoints and figures are those of ``result.trajectory`` itself."""
    trajectory = result.trajectory
    np.testing.assert_array_equal(result.waypoints, path[result.keep])
    np.testing.assert_allclose(trajectory.points, result.waypoints)  # type: ignore[attr-defined]
    lengths = np.linalg.norm(np.diff(result.waypoints, axis=0), axis=1)
    assert duration_s(trajectory) == pytest.approx(lengths.sum() / result.speed_m_s)
    times = np.append(np.arange(0.0, duration_s(trajectory), SAMPLE_DT_S),
                      duration_s(trajectory))
    flats = [trajectory.update(t) for t in times]  # type: ignore[attr-defined]
    points = np.array([f["x"] for f in flats])
    clearance = float(block_distances(WORLD, points).min())
    peak = max(float(np.linalg.norm(f["x_ddot"])) for f in flats)
    assert result.min_clearance_m == pytest.approx(clearance)
    assert result.peak_acceleration_m_s2 == pytest.approx(peak)
    inside = np.all((points >= WORLD.lower) & (points <= WORLD.upper), axis=1).all()
    assert result.safe == bool(inside and clearance >= CLEARANCE_M)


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


def test_a_clearance_the_path_cannot_keep_is_still_slowed_to_the_limit(paper_path) -> None:
    # The Hummingbird's 0.27 m + 0.05 m: the paper grid's A* path passes nearer the
    # pillars than 0.32 m, so no waypoint can fix it; the acceleration limit still holds.
    path, keep = paper_path
    result = safe_trajectory(WORLD, path, keep, 1.0, 0.32, max_acceleration_m_s2=3.0)
    assert not result.safe and result.min_clearance_m < 0.32
    assert result.speed_m_s < 1.0 and result.peak_acceleration_m_s2 <= 3.0
    unlimited = safe_trajectory(WORLD, path, keep, 1.0, 0.32)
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
