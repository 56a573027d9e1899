"""The vehicles a path can be flown with: RotorPy's parameter sets (docs/design.md, "Flight").

Each :class:`Vehicle` is one of RotorPy's ``rotorpy.vehicles.*_params`` tables,
flown by RotorPy's :class:`~rotorpy.vehicles.multirotor.Multirotor` under its
SE(3) controller, with the robot radius the judge uses for it.

The robot radius is the distance from the centre within which a block counts
as hit: the MEAM-620 course's 0.25 m, or the vehicle's own reach (centre to
rotor tip) where that is larger. For the Crazyflie that is the course's 0.25 m,
about four times the 0.066 m its rotor tips reach (0.043 m arm + 0.023 m
rotor): the rest is a budget for tracking error. The Hummingbird's rotor tips
reach 0.27 m (0.17 m arm + 0.10 m rotor), so its radius is 0.27 m: a smaller
one would let a rotor touch a block unjudged, and a larger one leaves no room
on the paper grid (a free voxel centre can be 0.325 m from a block with the
0.2 m margin, and min-snap corners pass nearer; with 0.30 m the paper map's A*
path is flown with 2 mm to spare).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadnav.errors import QuadnavError

__all__ = ["VEHICLES", "UnknownVehicleError", "Vehicle", "get_vehicle"]


class UnknownVehicleError(QuadnavError, ValueError):
    """A vehicle name that is not in :data:`VEHICLES`."""


@dataclass(frozen=True)
class Vehicle:
    """A RotorPy vehicle and the robot radius quadnav judges it with.

    Attributes
    ----------
    name
        The name on the command line (``--vehicle``).
    params_module
        The RotorPy module holding its ``quad_params`` table.
    robot_radius_m
        Default robot radius of the judge, m (see the module docstring).
    reach_m
        Distance from the centre to the rotor tips, m (arm plus rotor radius).
    description
        What it is, for people.
    """

    name: str
    params_module: str
    robot_radius_m: float
    reach_m: float
    description: str

    @property
    def params(self) -> dict[str, Any]:
        """RotorPy's ``quad_params`` dict (mass, inertia, rotor coefficients...)."""
        table: dict[str, Any] = importlib.import_module(self.params_module).quad_params
        return table

    @property
    def arm_m(self) -> float:
        """Distance from the centre to a rotor hub, m."""
        return float(max(np.linalg.norm(p) for p in self.params["rotor_pos"].values()))

    def hover_rotor_speed_rad_s(self) -> float:
        """Rotor speed that holds the vehicle's weight, rad/s: ``sqrt(m g / (n k_eta))``."""
        p = self.params
        return math.sqrt(p["mass"] * 9.81 / (p["num_rotors"] * p["k_eta"]))


VEHICLES: dict[str, Vehicle] = {
    "crazyflie": Vehicle(
        "crazyflie", "rotorpy.vehicles.crazyflie_params", robot_radius_m=0.25, reach_m=0.066,
        description="Bitcraze Crazyflie 2.0, 30 g, 0.043 m arms (the MEAM-620 course's)"),
    "hummingbird": Vehicle(
        "hummingbird", "rotorpy.vehicles.hummingbird_params", robot_radius_m=0.27, reach_m=0.27,
        description="AscTec Hummingbird, 500 g, 0.17 m arms, 0.10 m rotors"),
}
"""The vehicles by name; RotorPy ships their parameters."""


def get_vehicle(name: str) -> Vehicle:
    """The vehicle called ``name``.

    >>> get_vehicle("hummingbird").robot_radius_m
    0.27
    >>> get_vehicle("blimp")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    quadnav.flight.vehicles.UnknownVehicleError: unknown vehicle 'blimp'; expected one of ...
    """
    try:
        return VEHICLES[name]
    except (KeyError, TypeError):
        raise UnknownVehicleError(
            f"unknown vehicle {name!r}; expected one of {', '.join(VEHICLES)}") from None
