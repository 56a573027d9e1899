"""RotorPy flights judged: the paper map's A* path, a path cut through a block, outputs."""

from __future__ import annotations

import csv
import dataclasses
import itertools

import imageio.v3 as iio
import numpy as np
import pytest

from quadnav.errors import QuadnavError
from quadnav.flight import (
    FlightResult,
    FlightSettings,
    block_distances,
    collision_points,
    fly_path,
    fly_waypoints,
    hover_state,
    judge,
    min_snap,
    prune_waypoints,
    safe_trajectory,
)
from quadnav.flight.outputs import CSV_COLUMNS, save_plots, write_animation, write_csv
from quadnav.flight.trajectory import merge_close, sample_positions
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worlds import paper_world

WORLD = paper_world()


def _oracle_clearance(positions: np.ndarray) -> float:
    """Smallest distance from any flown point (and the straight pieces between them,
    sampled at 1 mm) to a block, by quadnav's own geometry."""
    fine = [positions[:1]]
    for a, b in itertools.pairwise(positions):
        n = max(int(np.ceil(np.linalg.norm(b - a) / 1e-3)), 1)
        fine.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    points = np.vstack(fine)
    return min(WORLD.distance_to_blocks(p) for p in points[:: max(len(points) // 4000, 1)])


@pytest.fixture(scope="module")
def paper_flight() -> FlightResult:
    grid = VoxelGrid.from_world(WORLD)
    start, goal = grid.point_to_index(WORLD.start), grid.point_to_index(WORLD.goal)
    plan = astar(grid, start, goal, start_point=WORLD.start, goal_point=WORLD.goal)
    return fly_path(WORLD, grid, plan.metric_path, search_time_s=plan.time_s)


@pytest.fixture(scope="module")
def crash() -> FlightResult:
    # Straight through the first pillar [-1.5, -1] × [-1, -0.5]: no validation, no refinement.
    return fly_waypoints(WORLD, [WORLD.start, (-1.25, -0.75, 1.0), WORLD.goal])


# ------------------------------------------------------------------ verdicts
def test_paper_astar_path_flies_clean(paper_flight: FlightResult) -> None:
    r = paper_flight
    assert r.success and not r.collided and r.at_goal
    assert r.first_collision_m is None
    assert r.exit_status == "COMPLETE"
    assert r.goal_error_m <= 0.05 and r.final_speed_m_s <= 0.05
    np.testing.assert_allclose(r.data.position_m[0], WORLD.start)
    # Independent check of the judge with quadnav's box distances.
    assert _oracle_clearance(r.data.position_m) >= 0.25
    assert r.min_clearance_m == pytest.approx(block_distances(WORLD, r.data.position_m).min())
    # Figures: flown farther than the straight line, for several seconds.
    straight = float(np.linalg.norm(np.subtract(WORLD.goal, WORLD.start)))
    assert straight < r.path_length_m <= r.flight_distance_m < 2 * r.path_length_m
    assert 4.0 < r.flight_time_s < 15.0
    assert 0.0 < r.planning_time_s < 5.0
    assert 2 <= len(r.waypoints) < len(r.path)
    assert 0.3 < r.trajectory_speed_m_s < 0.5  # 1 m/s asked, slowed to 1.5 m/s² at most
    assert r.trajectory_safe is True and r.to_dict()["trajectory_safe"] is True


def test_path_cut_through_a_block_is_reported_as_colliding(crash: FlightResult) -> None:
    assert crash.collided and not crash.at_goal and not crash.success
    assert crash.exit_status == "COLLISION"
    assert crash.first_collision_m is not None
    assert WORLD.distance_to_blocks(crash.first_collision_m) < 0.25
    assert _oracle_clearance(crash.data.position_m) < 0.25
    assert "COLLISION" in crash.verdict()
    assert crash.trajectory_safe is None  # flown as given: no trajectory check was made


def test_flights_are_deterministic(crash: FlightResult) -> None:
    again = fly_waypoints(WORLD, [WORLD.start, (-1.25, -0.75, 1.0), WORLD.goal])
    for field in dataclasses.fields(crash.data):
        np.testing.assert_array_equal(getattr(again.data, field.name),
                                      getattr(crash.data, field.name))


def test_collision_points_exact_distances() -> None:
    # A line parallel to the first pillar's face x = -1.5, at 0.24 m and at 0.26 m.
    near = np.array([[-1.74, -2.0, 1.0], [-1.74, 0.5, 1.0]])
    far = np.array([[-1.76, -2.0, 1.0], [-1.76, 0.5, 1.0]])
    assert len(collision_points(WORLD, near, 0.25)) > 0
    assert len(collision_points(WORLD, far, 0.25)) == 0
    # Leaving the bounds is a collision too.
    assert len(collision_points(WORLD, np.array([[-1.9, 1.9, 1.0], [-2.1, 1.9, 1.0]]), 0.25))


def test_judge_needs_goal_and_rest(paper_flight: FlightResult) -> None:
    data = paper_flight.data
    settings = paper_flight.settings

    def judged(shift: float, speed: float) -> FlightResult:
        # The same flight, ending ``shift`` m from the goal along x at ``speed`` m/s.
        position, velocity = data.position_m.copy(), data.velocity_m_s.copy()
        position[-1] = np.add(WORLD.goal, (shift, 0.0, 0.0))
        velocity[-1] = (0.0, speed, 0.0)
        moved = dataclasses.replace(data, position_m=position, velocity_m_s=velocity)
        return judge(WORLD, moved, path=paper_flight.path, waypoints=paper_flight.waypoints,
                     settings=settings, planning_time_s=0.0)

    assert judged(0.0, 0.0).at_goal
    assert not judged(-0.051, 0.0).at_goal  # 5.1 cm short of the goal
    assert judged(-0.049, 0.049).at_goal
    assert not judged(0.0, 0.051).at_goal  # still moving
    assert judged(-0.049, 0.0).goal_error_m == pytest.approx(0.049)


# ---------------------------------------------------------------- pieces
def test_hover_state_balances_weight() -> None:
    from rotorpy.vehicles.crazyflie_params import quad_params

    state = hover_state((1.0, 2.0, 3.0))
    thrust = quad_params["k_eta"] * np.sum(state["rotor_speeds"] ** 2)
    assert thrust == pytest.approx(quad_params["mass"] * 9.81)
    np.testing.assert_array_equal(state["x"], [1.0, 2.0, 3.0])


def test_min_snap_passes_through_waypoints_at_mean_speed() -> None:
    points = np.array([[0.0, 0, 1], [1.0, 0, 1], [1.0, 2.0, 1]])
    traj = min_snap(points, 0.5)
    np.testing.assert_allclose(traj.t_keyframes, [0.0, 2.0, 6.0])
    for t, p in zip(traj.t_keyframes, points, strict=True):
        np.testing.assert_allclose(traj.update(t)["x"], p, atol=1e-6)
    assert merge_close(np.array([[0.0, 0, 0], [0.05, 0, 0], [1.0, 0, 0]])).tolist() == [
        [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]


def test_min_snap_loosens_the_speed_cap_where_the_qp_has_no_solution() -> None:
    # A generalist's path on a benchmark forest: a short last piece after a long one.
    # With the midpoint speed capped at 3 × the mean, RotorPy's QP has no solution.
    from rotorpy.trajectories.minsnap import MinSnap

    points = np.array([[-1.263, 1.203, 0.741], [-0.875, 1.125, 0.625], [1.375, 0.625, 1.125],
                       [2.375, -0.375, 1.125], [2.446, -0.298, 1.197]])
    with pytest.raises(TypeError):
        MinSnap(points, v_avg=1.0, v_max=3.0, verbose=False)
    traj = min_snap(points, 1.0)
    for t, p in zip(traj.t_keyframes, points, strict=True):
        np.testing.assert_allclose(traj.update(t)["x"], p, atol=1e-6)


def test_safe_trajectory_is_clear_and_slowed_to_the_acceleration_limit() -> None:
    grid = VoxelGrid.from_world(WORLD)
    plan = astar(grid, (2, 2, 2), (16, 8, 6), start_point=WORLD.start, goal_point=WORLD.goal)
    path = plan.metric_path
    keep = prune_waypoints(grid, path)
    fast = safe_trajectory(WORLD, path, keep, 1.0, 0.30)
    slow = safe_trajectory(WORLD, path, keep, 1.0, 0.30, max_acceleration_m_s2=3.0)
    assert fast.safe and slow.safe
    assert fast.speed_m_s == 1.0 and fast.peak_acceleration_m_s2 > 3.0
    assert slow.speed_m_s < 1.0 and slow.peak_acceleration_m_s2 <= 3.0
    _, desired = sample_positions(slow.trajectory)
    assert block_distances(WORLD, desired).min() >= 0.30
    # Slowing down is a pure time scaling: the same curve, later.
    np.testing.assert_array_equal(fast.waypoints, slow.waypoints)
    scale = fast.speed_m_s / slow.speed_m_s
    for t in np.linspace(0.0, 6.0, 13):
        np.testing.assert_allclose(slow.trajectory.update(t * scale)["x"],
                                   fast.trajectory.update(t)["x"], atol=1e-4)


@pytest.mark.parametrize("field", ["speed_m_s", "sim_rate_hz", "max_acceleration_m_s2",
                                   "max_jerk_m_s3"])
def test_settings_reject_non_positive(field: str) -> None:
    with pytest.raises(QuadnavError, match=field):
        FlightSettings(**{field: 0.0})
    assert FlightSettings(max_acceleration_m_s2=float("inf")).max_acceleration_m_s2 > 1e300
    with pytest.raises(QuadnavError, match="robot_radius_m"):
        FlightSettings(robot_radius_m=-0.1)


# --------------------------------------------------------------- outputs
def test_csv_round_trip(paper_flight: FlightResult, tmp_path) -> None:
    path = tmp_path / "flight.csv"
    write_csv(paper_flight.data, path)
    with path.open() as f:
        header = next(csv.reader(f))
    assert tuple(header) == CSV_COLUMNS
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    data = paper_flight.data
    assert table.shape == (len(data), len(CSV_COLUMNS))
    np.testing.assert_allclose(table[:, 0], data.time_s, rtol=1e-8)
    np.testing.assert_allclose(table[:, 1:4], data.position_m, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(table[:, CSV_COLUMNS.index("cmd_thrust_n")], data.cmd_thrust_n,
                               rtol=1e-8)
    np.testing.assert_array_equal(table[:, -3:], 0.0)  # still air: the wind columns are zero
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight.csv"]  # no temp files


def test_video_and_gif_decode(paper_flight: FlightResult, tmp_path) -> None:
    mp4 = tmp_path / "flight.mp4"
    count = write_animation(WORLD, paper_flight, mp4, fps=2, max_frames=8, size_px=(320, 240))
    assert count == 8
    frame = iio.imread(mp4, index=3)
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # a picture, not a blank frame
    frames = iio.imread(mp4, index=None)
    assert len(frames) == 8
    assert not np.array_equal(frames[1], frames[6])  # the quadrotor moved
    gif = tmp_path / "flight.gif"
    write_animation(WORLD, paper_flight, gif, fps=2, max_frames=4, size_px=(160, 128))
    assert iio.imread(gif, index=None).shape[:3] == (4, 128, 160)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight.gif", "flight.mp4"]


def test_plots_written(crash: FlightResult, tmp_path) -> None:
    written = save_plots(WORLD, crash, tmp_path)
    assert [p.name for p in written] == ["tracking.png", "flight_3d.png"]
    for p in written:
        image = iio.imread(p)
        assert image.ndim == 3 and image.shape[0] > 300
