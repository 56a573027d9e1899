"""Flight sandbox: fly any planned path through RotorPy and judge it (docs/design.md, "Flight").

A path becomes sparse waypoints (line of sight in the inflated grid), a
minimum-snap trajectory, and a simulated flight of the Crazyflie under SE(3)
control, judged for collisions with the robot radius and for stopping at the
goal. See :func:`fly_path`.
"""

from quadnav.flight.judge import FlightResult, collision_points, judge
from quadnav.flight.sandbox import fly_path, fly_waypoints
from quadnav.flight.simulate import FlightData, FlightSettings, hover_state, simulate_flight
from quadnav.flight.trajectory import SafeTrajectory, block_distances, min_snap, safe_trajectory
from quadnav.flight.waypoints import (
    InvalidPathError,
    prune_waypoints,
    segment_is_free,
    segment_voxels,
    validate_path,
)

__all__ = [
    "FlightData",
    "FlightResult",
    "FlightSettings",
    "InvalidPathError",
    "SafeTrajectory",
    "block_distances",
    "collision_points",
    "fly_path",
    "fly_waypoints",
    "hover_state",
    "judge",
    "min_snap",
    "prune_waypoints",
    "safe_trajectory",
    "segment_is_free",
    "segment_voxels",
    "simulate_flight",
    "validate_path",
]
