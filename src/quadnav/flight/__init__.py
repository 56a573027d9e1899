"""Flight sandbox: fly any planned path through RotorPy and judge it (docs/design.md, "Flight").

A path becomes sparse waypoints (line of sight in the inflated grid), a
minimum-snap trajectory, and a simulated flight of a RotorPy vehicle (the
Crazyflie or the Hummingbird, :mod:`~quadnav.flight.vehicles`) under SE(3)
control, in still air or one of RotorPy's winds (:mod:`~quadnav.flight.wind`),
judged for collisions with the vehicle's robot radius and for stopping at the
goal. See :func:`fly_path`.
"""

from quadnav.flight.judge import FlightResult, collision_points, judge
from quadnav.flight.sandbox import fly_path, fly_waypoints
from quadnav.flight.simulate import FlightData, FlightSettings, hover_state, simulate_flight
from quadnav.flight.trajectory import (
    SafeTrajectory,
    TrajectoryError,
    block_distances,
    min_snap,
    safe_trajectory,
)
from quadnav.flight.vehicles import VEHICLES, UnknownVehicleError, Vehicle, get_vehicle
from quadnav.flight.waypoints import (
    InvalidPathError,
    prune_waypoints,
    segment_is_free,
    segment_voxels,
    validate_path,
)
from quadnav.flight.wind import InvalidWindError, WindSpec, make_wind, parse_wind

__all__ = [
    "VEHICLES",
    "FlightData",
    "FlightResult",
    "FlightSettings",
    "InvalidPathError",
    "InvalidWindError",
    "SafeTrajectory",
    "TrajectoryError",
    "UnknownVehicleError",
    "Vehicle",
    "WindSpec",
    "block_distances",
    "collision_points",
    "fly_path",
    "fly_waypoints",
    "get_vehicle",
    "hover_state",
    "judge",
    "make_wind",
    "min_snap",
    "parse_wind",
    "prune_waypoints",
    "safe_trajectory",
    "segment_is_free",
    "segment_voxels",
    "simulate_flight",
    "validate_path",
]
