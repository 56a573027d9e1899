"""The flight sandbox: a planned path in, a judged RotorPy flight out (docs/design.md, "Flight").

:func:`fly_path` is the whole pipeline — check the path in the inflated grid,
keep sparse waypoints, fit a safe min-snap trajectory, fly it and judge it.
:func:`fly_waypoints` flies given waypoints as they are, with no checks: the
way to see what happens to a bad path.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.planners import astar
>>> from quadnav.worlds import paper_world
>>> world = paper_world()
>>> grid = VoxelGrid.from_world(world)
>>> plan = astar(grid, (2, 2, 2), (16, 8, 6), start_point=world.start, goal_point=world.goal)
>>> result = fly_path(world, grid, plan.metric_path)  # doctest: +SKIP
>>> result.success  # doctest: +SKIP
True
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from quadnav.flight.judge import FlightResult, judge
from quadnav.flight.simulate import FlightSettings, simulate_flight
from quadnav.flight.trajectory import min_snap, safe_trajectory
from quadnav.flight.waypoints import prune_waypoints, validate_path
from quadnav.grid import VoxelGrid
from quadnav.worlds import World

__all__ = ["fly_path", "fly_waypoints"]


def fly_path(
    world: World,
    grid: VoxelGrid,
    path: Any,
    settings: FlightSettings | None = None,
    *,
    search_time_s: float = 0.0,
    progress: bool = False,
) -> FlightResult:
    """Fly a planned path through ``world`` and judge the flight.

    The path is checked (:func:`~quadnav.flight.validate_path`), pruned
    (:func:`~quadnav.flight.prune_waypoints`) and turned into a min-snap
    trajectory that keeps the robot radius + ``tracking_margin_m`` from the blocks
    (and ``tracking_margin_m`` inside the bounds)
    and asks for at most ``max_acceleration_m_s2`` and ``max_jerk_m_s3``
    (:func:`~quadnav.flight.safe_trajectory`); RotorPy flies it and
    :func:`~quadnav.flight.judge` gives the verdict.

    Parameters
    ----------
    world
        The world flown in; the judge uses its blocks.
    grid
        The inflated grid the path was planned on; segments are checked in it.
    path
        ``(n, 3)`` metric points (m) from the world's start to its goal.
    settings
        Vehicle, wind, speed, robot radius and tolerances (:class:`FlightSettings`).
    search_time_s
        Wall time the planner took, added to ``planning_time_s``.
    progress
        Show a progress bar of the simulation on stderr.

    Raises
    ------
    InvalidPathError
        When the path is empty, leaves the grid, crosses an obstacle or does not
        join the world's start to its goal.
    """
    settings = settings or FlightSettings()
    points = validate_path(grid, world, path)
    import rotorpy.trajectories.minsnap  # noqa: F401  (a slow first import is not planning time)

    began = time.perf_counter()
    keep = prune_waypoints(grid, points)
    safe = safe_trajectory(world, points, keep, settings.speed_m_s,
                           settings.collision_radius_m + settings.tracking_margin_m,
                           settings.max_acceleration_m_s2,
                           bounds_margin_m=settings.tracking_margin_m,
                           max_jerk_m_s3=settings.max_jerk_m_s3)
    planning_s = search_time_s + time.perf_counter() - began
    data = simulate_flight(world, safe.trajectory, settings, progress=progress)
    return judge(world, data, path=points, waypoints=safe.waypoints, settings=settings,
                 planning_time_s=planning_s, trajectory_speed_m_s=safe.speed_m_s,
                 trajectory_safe=safe.safe)


def fly_waypoints(
    world: World,
    waypoints: Any,
    settings: FlightSettings | None = None,
    *,
    progress: bool = False,
) -> FlightResult:
    """Fly a min-snap trajectory through ``waypoints`` (``(m, 3)``, m) exactly as given.

    Nothing is checked or refined, and the speed is not limited: a trajectory
    through a block is flown into it, and the result reports the collision.
    """
    settings = settings or FlightSettings()
    points = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    import rotorpy.trajectories.minsnap  # noqa: F401

    began = time.perf_counter()
    trajectory = min_snap(points, settings.speed_m_s)
    planning_s = time.perf_counter() - began
    data = simulate_flight(world, trajectory, settings, progress=progress)
    return judge(world, data, path=points, waypoints=points, settings=settings,
                 planning_time_s=planning_s, trajectory_speed_m_s=settings.speed_m_s)
