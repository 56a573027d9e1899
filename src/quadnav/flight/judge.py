"""The verdict on a flight, as the MEAM-620 course judged it (docs/design.md, "Flight").

A flight collides when any point of the flown trajectory — sampled every
millimetre between RotorPy's steps, by RotorPy's own ``World.path_collisions`` —
comes closer than the robot radius to a block or leaves the bounds. It reaches
the goal when it ends within the goal tolerance of the goal, nearly at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from quadnav.flight.simulate import FlightData, FlightSettings
from quadnav.flight.trajectory import block_distances
from quadnav.worlds import World

__all__ = ["FlightResult", "collision_points", "judge"]


@dataclass(frozen=True, eq=False)
class FlightResult:
    """A judged flight.

    Attributes
    ----------
    collided
        Whether the flown trajectory came within the robot radius
        (:attr:`FlightSettings.collision_radius_m`) of a block
        (or left the bounds).
    first_collision_m
        The first colliding flown point, m, or ``None``.
    at_goal
        Whether the flight ended within ``goal_tolerance_m`` of the goal and
        slower than ``rest_speed_m_s``.
    goal_error_m
        Distance from the last flown position to the goal, m.
    final_speed_m_s
        Speed at the end, m/s.
    flight_time_s
        Simulated time until RotorPy stopped, s.
    flight_distance_m
        Length of the flown trajectory, m.
    planning_time_s
        Wall time of the path search (when known) plus waypoints and trajectory, s.
    trajectory_speed_m_s
        Mean speed the trajectory was timed with, m/s (the requested one, or
        lower under the acceleration limit).
    path_length_m
        Length of the path that was flown (or of the waypoints when flown directly), m.
    min_clearance_m
        Smallest distance from a flown position to a block, m.
    mean_tracking_error_m, max_tracking_error_m
        Mean and largest distance from the flown to the desired position, m.
    exit_status
        RotorPy's reason for stopping: ``COMPLETE``, ``COLLISION``, ``TIMEOUT``...
    path, waypoints
        ``(n, 3)`` planned path and ``(m, 3)`` waypoints of the trajectory, m.
    data
        The recorded flight.
    settings
        The settings it was flown and judged with.
    trajectory_safe
        Whether the desired trajectory kept the requested clearance from the blocks
        before it was flown (:attr:`~quadnav.flight.SafeTrajectory.safe`); ``None``
        for waypoints flown as given.
    """

    collided: bool
    first_collision_m: tuple[float, float, float] | None
    at_goal: bool
    goal_error_m: float
    final_speed_m_s: float
    flight_time_s: float
    flight_distance_m: float
    planning_time_s: float
    trajectory_speed_m_s: float
    path_length_m: float
    min_clearance_m: float
    exit_status: str
    path: np.ndarray
    waypoints: np.ndarray
    data: FlightData
    settings: FlightSettings
    trajectory_safe: bool | None = None
    mean_tracking_error_m: float = float("nan")
    max_tracking_error_m: float = float("nan")

    @property
    def success(self) -> bool:
        """No collision and stopped at the goal."""
        return self.at_goal and not self.collided

    def verdict(self) -> str:
        """One line for people: the verdict and the flight figures."""
        outcome = "clean flight" if self.success else (
            "COLLISION" if self.collided else "missed the goal")
        where = ("" if self.first_collision_m is None
                 else f" at {[round(v, 3) for v in self.first_collision_m]} m")
        return (f"{outcome}{where}: collision {'yes' if self.collided else 'no'}, "
                f"at goal {'yes' if self.at_goal else 'no'} (error {self.goal_error_m:.3f} m, "
                f"speed {self.final_speed_m_s:.3f} m/s), flight time {self.flight_time_s:.2f} s, "
                f"distance {self.flight_distance_m:.2f} m, min clearance "
                f"{self.min_clearance_m:.3f} m, tracking error {self.mean_tracking_error_m:.3f} m "
                f"mean, mean speed {self.trajectory_speed_m_s:.2f} m/s, "
                f"planning {self.planning_time_s * 1e3:.1f} ms, "
                f"{len(self.waypoints)} waypoints, RotorPy exit {self.exit_status}"
                + ("" if self.trajectory_safe is not False
                   else "; the desired trajectory itself came closer than the clearance"))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (no per-step data)."""
        return {
            "success": self.success,
            "collided": self.collided,
            "first_collision_m": (None if self.first_collision_m is None
                                  else list(self.first_collision_m)),
            "at_goal": self.at_goal,
            "goal_error_m": self.goal_error_m,
            "final_speed_m_s": self.final_speed_m_s,
            "flight_time_s": self.flight_time_s,
            "flight_distance_m": self.flight_distance_m,
            "planning_time_s": self.planning_time_s,
            "trajectory_speed_m_s": self.trajectory_speed_m_s,
            "path_length_m": self.path_length_m,
            "min_clearance_m": self.min_clearance_m,
            "mean_tracking_error_m": self.mean_tracking_error_m,
            "max_tracking_error_m": self.max_tracking_error_m,
            "exit_status": self.exit_status,
            "trajectory_safe": self.trajectory_safe,
            "num_waypoints": len(self.waypoints),
            "waypoints": self.waypoints.tolist(),
            "path": self.path.tolist(),
        }


def collision_points(world: World, positions: np.ndarray, radius_m: float) -> np.ndarray:
    """Points of the polyline ``positions`` (``(N, 3)``, m), sampled every 1 mm, that lie
    closer than ``radius_m`` to a block or outside the bounds (RotorPy's check).

    >>> from quadnav.worlds import paper_world
    >>> line = np.array([[-1.9, -0.75, 1.0], [-1.2, -0.75, 1.0]])  # into the first pillar
    >>> hits = collision_points(paper_world(), line, 0.25)
    >>> round(float(hits[0, 0]), 3)
    -1.749
    """
    from rotorpy.world import World as RotorpyWorld

    pts = np.asarray(positions, dtype=float)
    hits: np.ndarray = RotorpyWorld(world.to_dict()).path_collisions(pts, radius_m)
    return hits


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) else 0.0


def judge(
    world: World,
    data: FlightData,
    *,
    path: np.ndarray,
    waypoints: np.ndarray,
    settings: FlightSettings,
    planning_time_s: float,
    trajectory_speed_m_s: float | None = None,
    trajectory_safe: bool | None = None,
) -> FlightResult:
    """Judge a recorded flight in ``world`` (see the module docstring)."""
    positions = data.position_m
    hits = collision_points(world, positions, settings.collision_radius_m)
    first = None if len(hits) == 0 else (float(hits[0, 0]), float(hits[0, 1]), float(hits[0, 2]))
    goal_error = float(np.linalg.norm(positions[-1] - np.asarray(world.goal)))
    speed = float(np.linalg.norm(data.velocity_m_s[-1]))
    at_goal = goal_error <= settings.goal_tolerance_m and speed <= settings.rest_speed_m_s
    clearance = block_distances(world, positions).min(initial=np.inf)
    tracking = data.tracking_error_m
    return FlightResult(
        collided=first is not None,
        first_collision_m=first,
        at_goal=bool(at_goal),
        goal_error_m=goal_error,
        final_speed_m_s=speed,
        flight_time_s=float(data.time_s[-1]),
        flight_distance_m=_length(positions),
        planning_time_s=float(planning_time_s),
        trajectory_speed_m_s=float(settings.speed_m_s if trajectory_speed_m_s is None
                                   else trajectory_speed_m_s),
        path_length_m=_length(np.asarray(path, dtype=float)),
        min_clearance_m=float(clearance),
        exit_status=data.exit_status,
        path=np.asarray(path, dtype=float),
        waypoints=np.asarray(waypoints, dtype=float),
        data=data,
        settings=settings,
        trajectory_safe=trajectory_safe,
        mean_tracking_error_m=float(tracking.mean()) if len(tracking) else float("nan"),
        max_tracking_error_m=float(tracking.max()) if len(tracking) else float("nan"),
    )
