"""Flying a trajectory in RotorPy: SE(3) control of a RotorPy vehicle, in still air or wind.

This module is glue around RotorPy's own pieces: its :func:`rotorpy.simulate.simulate`
loop (fixed step, its hover-at-the-end exit and its collision stop), the
:class:`~rotorpy.vehicles.multirotor.Multirotor` with a vehicle's parameters
(:mod:`quadnav.flight.vehicles`: the Crazyflie 2.0 by default, or the AscTec
Hummingbird), the geometric controller :class:`~rotorpy.controllers.quadrotor_control.SE3Control`
(Lee, Leok & McClamroch 2010), a wind model (:mod:`quadnav.flight.wind`) and its
:class:`~rotorpy.world.World` built from the same JSON document as
:class:`quadnav.worlds.World`.

The flight is deterministic: the controller reads the true state, RotorPy's IMU
and motion-capture models are given zero noise (their readings are not used),
and random wind is drawn from ``wind_seed``, so every recorded array is the same
from run to run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from quadnav.errors import QuadnavError
from quadnav.flight.trajectory import duration_s
from quadnav.flight.vehicles import Vehicle, get_vehicle
from quadnav.flight.wind import WindSpec, make_wind, parse_wind
from quadnav.worlds import World

__all__ = ["FlightData", "FlightSettings", "hover_state", "simulate_flight"]


def _help(text: str) -> dict[str, str]:
    return {"help": text}


@dataclass(frozen=True)
class FlightSettings:
    """How a path is flown and judged (defaults: the MEAM-620 course, docs/design.md "Flight")."""

    speed_m_s: float = field(default=1.0, metadata=_help("mean speed of the trajectory, m/s"))
    """Mean speed of the min-snap trajectory, m/s (RotorPy's ``v_avg``)."""
    vehicle: str = field(default="crazyflie", metadata=_help(
        "RotorPy vehicle: crazyflie or hummingbird"))
    """The RotorPy parameter set flown (:data:`quadnav.flight.vehicles.VEHICLES`)."""
    robot_radius_m: float | None = field(default=None, metadata=_help(
        "robot radius of the judge, m; unset (None): the vehicle's, crazyflie 0.25, "
        "hummingbird 0.27"))
    """A flown position closer than this to a block is a collision, m; ``None``: the
    vehicle's own (:attr:`collision_radius_m`)."""
    wind: str = field(default="none", metadata=_help(
        "wind: none, constant:VX,VY,VZ (m/s), sinusoid:AX,AY,AZ[:FX,FY,FZ[:PX,PY,PZ]] "
        "(m/s, Hz, s) or dryden:MX,MY,MZ[:SX,SY,SZ] (mean and gust intensity, m/s)"))
    """A RotorPy wind model (:func:`quadnav.flight.wind.parse_wind`)."""
    wind_seed: int = field(default=0, metadata=_help("seed of random (dryden) wind"))
    """Seed of the Dryden gusts (ignored by the other winds)."""
    goal_tolerance_m: float = field(default=0.05, metadata=_help("goal distance at the end, m"))
    """The flight must end this close to the goal, m."""
    rest_speed_m_s: float = field(default=0.05, metadata=_help("speed counted as at rest, m/s"))
    """...and no faster than this, m/s."""
    tracking_margin_m: float = field(
        default=0.05, metadata=_help("clearance kept beyond the robot radius by the trajectory, m")
    )
    """The desired trajectory keeps ``robot_radius_m + tracking_margin_m`` from the blocks."""
    max_acceleration_m_s2: float = field(
        default=1.5, metadata=_help("desired acceleration limit, m/s²; a trajectory asking "
                                    "more is flown slower (a huge value keeps --speed)")
    )
    """A trajectory asking for more is flown slower (time-scaled), m/s²; inf: never.

    RotorPy's min-snap times each piece by its length alone, so short pieces at
    sharp turns can ask for 6–15 m/s²; the Crazyflie's SE(3) tracking then lags
    by 0.2–0.4 m, more than the 0.05 m between the grid's margin and the robot
    radius. At 3 m/s² the lag stays near 0.1 m, mostly along the track, and of
    the successful paths of A*, D* Lite and the generalist on the 350 paper-size
    benchmark worlds 92–94 % flew clean; at 1.5 m/s² 96–97 %, none of them worse
    (0.75 m/s²: 97–98 %, for half as much again of simulated time;
    ``benchmarks/refly_bench_paths.py``)."""
    max_jerk_m_s3: float = field(
        default=3.0, metadata=_help("desired jerk limit, m/s³; a trajectory asking more is "
                                    "flown slower (a huge value keeps --speed)")
    )
    """A trajectory asking for more jerk is flown slower (time-scaled), m/s³; inf: never.

    With the acceleration limit alone, 4 of the 1,049 successful paths of A*, D* Lite
    and the generalist on the 350 paper-size benchmark worlds still strayed 6–7 cm
    off their desired trajectories (0.05 m kept) in their first two seconds, which
    asked for 3.9–6.1 m/s³; the Crazyflie's thrust direction must turn as fast as
    the desired acceleration does. At 3 m/s³ three of them flew clean and none
    of the others became unclean; the fourth is a path that itself passes nearer
    a block than radius + margin (``benchmarks/refly_bench_paths.py``)."""
    sim_rate_hz: float = field(default=100.0, metadata=_help("simulation rate, Hz"))
    """Steps per second of RotorPy's fixed-step loop, Hz."""
    settle_time_s: float = field(
        default=5.0, metadata=_help("time allowed after the trajectory ends to settle, s")
    )
    """The simulation gives up this long after the trajectory ends if not yet settled, s."""

    def __post_init__(self) -> None:
        get_vehicle(self.vehicle)
        parse_wind(self.wind)
        if isinstance(self.wind_seed, bool) or not isinstance(self.wind_seed, int) or not (
                0 <= self.wind_seed < 2**32):
            raise QuadnavError(
                f"wind_seed must be an integer in [0, 2**32), got {self.wind_seed!r}")
        limits = ("max_acceleration_m_s2", "max_jerk_m_s3")
        for name in ("speed_m_s", "sim_rate_hz", *limits):
            value = getattr(self, name)
            if not (value > 0 and (math.isfinite(value) or name in limits)):
                raise QuadnavError(f"{name} must be a positive number, got {value!r}")
        for name in ("robot_radius_m", "goal_tolerance_m", "rest_speed_m_s",
                     "tracking_margin_m", "settle_time_s"):
            value = getattr(self, name)
            if value is None and name == "robot_radius_m":
                continue
            if not (math.isfinite(value) and value >= 0):
                raise QuadnavError(f"{name} must be a number >= 0, got {value!r}")

    @property
    def vehicle_model(self) -> Vehicle:
        """The vehicle flown (:class:`~quadnav.flight.vehicles.Vehicle`)."""
        return get_vehicle(self.vehicle)

    @property
    def collision_radius_m(self) -> float:
        """The robot radius in force: ``robot_radius_m``, or else the vehicle's, m."""
        if self.robot_radius_m is None:
            return self.vehicle_model.robot_radius_m
        return float(self.robot_radius_m)

    @property
    def wind_spec(self) -> WindSpec:
        """The parsed wind (:class:`~quadnav.flight.wind.WindSpec`)."""
        return parse_wind(self.wind)

    def to_dict(self) -> dict[str, Any]:
        """The settings as flown, for the record: the robot radius resolved, the wind spelt
        out in full (defaults filled in)."""
        record = {f.name: getattr(self, f.name) for f in fields(self)}
        record["robot_radius_m"] = self.collision_radius_m
        record["wind"] = str(self.wind_spec)
        return record


@dataclass(frozen=True, eq=False)
class FlightData:
    """What RotorPy recorded at each of its ``N`` steps (SI units, world frame).

    Attributes
    ----------
    time_s
        ``(N,)`` simulation time, s.
    position_m, velocity_m_s
        ``(N, 3)`` actual position and velocity.
    quaternion
        ``(N, 4)`` attitude ``[qx, qy, qz, qw]`` (body to world).
    angular_velocity_rad_s
        ``(N, 3)`` body rates.
    rotor_speeds_rad_s
        ``(N, 4)`` actual motor speeds.
    desired_position_m, desired_velocity_m_s
        ``(N, 3)`` the trajectory's flat outputs at the same times.
    cmd_motor_speeds_rad_s
        ``(N, 4)`` commanded motor speeds.
    cmd_thrust_n
        ``(N,)`` commanded collective thrust, N.
    cmd_moment_n_m
        ``(N, 3)`` commanded body moment, N·m.
    wind_m_s
        ``(N, 3)`` wind velocity, m/s.
    exit_status
        RotorPy's reason for stopping (``ExitStatus`` name, e.g. ``"COMPLETE"``).
    """

    time_s: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    quaternion: np.ndarray
    angular_velocity_rad_s: np.ndarray
    rotor_speeds_rad_s: np.ndarray
    desired_position_m: np.ndarray
    desired_velocity_m_s: np.ndarray
    cmd_motor_speeds_rad_s: np.ndarray
    cmd_thrust_n: np.ndarray
    cmd_moment_n_m: np.ndarray
    wind_m_s: np.ndarray
    exit_status: str

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def tracking_error_m(self) -> np.ndarray:
        """``(N,)`` distance from the flown to the desired position at each step, m."""
        error: np.ndarray = np.linalg.norm(self.position_m - self.desired_position_m, axis=1)
        return error


def hover_state(
    point: np.ndarray | tuple[float, float, float], vehicle: str = "crazyflie"
) -> dict[str, np.ndarray]:
    """RotorPy initial state hovering at ``point`` (m): level, at rest, rotors at hover speed.

    >>> state = hover_state((0.0, 0.0, 1.0))
    >>> state["rotor_speeds"].round(1).tolist()  # sqrt(m g / (4 k_eta)) for the Crazyflie
    [1788.6, 1788.6, 1788.6, 1788.6]
    >>> hover_state((0.0, 0.0, 1.0), "hummingbird")["rotor_speeds"].round(1).tolist()
    [469.2, 469.2, 469.2, 469.2]
    """
    model = get_vehicle(vehicle)
    return {
        "x": np.array(point, dtype=float),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(model.params["num_rotors"], model.hover_rotor_speed_rad_s()),
    }


class _ProgressTrajectory:
    """A trajectory that advances a progress bar with the simulation time it is asked for."""

    def __init__(self, trajectory: Any, bar: Any) -> None:
        self._trajectory = trajectory
        self._bar = bar

    def update(self, t: float) -> dict[str, Any]:
        # RotorPy also asks for t = inf (the end point): that is not progress.
        step = min(t, self._bar.total) - self._bar.n if math.isfinite(t) else 0.0
        if step > 0:
            self._bar.update(step)
        out: dict[str, Any] = self._trajectory.update(t)
        return out


def simulate_flight(
    world: World,
    trajectory: Any,
    settings: FlightSettings | None = None,
    *,
    progress: bool = False,
) -> FlightData:
    """Fly a RotorPy trajectory from a hover at its start and record the flight.

    The vehicle and the wind are ``settings.vehicle`` and ``settings.wind``
    (a fresh wind object per flight, seeded by ``settings.wind_seed``). The loop
    is RotorPy's: it stops when the vehicle hovers at the trajectory's end
    (``COMPLETE``), when it comes within ``settings.collision_radius_m`` of a
    block or leaves the bounds (``COLLISION``), when it runs away, or
    ``settle_time_s`` after the trajectory's end (``TIMEOUT``). ``progress``
    shows a tqdm bar of simulated time on stderr.
    """
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.estimators.nullestimator import NullEstimator
    from rotorpy.sensors.external_mocap import MotionCapture
    from rotorpy.sensors.imu import Imu
    from rotorpy.simulate import simulate
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.world import World as RotorpyWorld

    settings = settings or FlightSettings()
    params = settings.vehicle_model.params
    start = trajectory.update(0.0)["x"]
    initial = hover_state(start, settings.vehicle)
    vehicle = Multirotor(params, initial_state=initial)
    controller = SE3Control(params)
    wind = make_wind(settings.wind, dt_s=1.0 / settings.sim_rate_hz, seed=settings.wind_seed)
    quiet = {"initial_bias": np.zeros(3), "noise_density": np.zeros(3),
             "random_walk": np.zeros(3)}
    imu = Imu(accelerometer_params=quiet, gyroscope_params=dict(quiet),
              sampling_rate=settings.sim_rate_hz)
    mocap = MotionCapture(
        sampling_rate=settings.sim_rate_hz, with_artifacts=False,
        mocap_params={"pos_noise_density": np.zeros(3), "vel_noise_density": np.zeros(3),
                      "att_noise_density": np.zeros(3), "rate_noise_density": np.zeros(3),
                      "vel_artifact_max": 0.0, "vel_artifact_prob": 0.0,
                      "rate_artifact_max": 0.0, "rate_artifact_prob": 0.0},
    )
    t_final = duration_s(trajectory) + settings.settle_time_s
    bar = None
    followed = trajectory
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=t_final, unit="s", desc="simulating", leave=False, disable=None,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s sim "
                              "[{elapsed}<{remaining}]")
        followed = _ProgressTrajectory(trajectory, bar)
    try:
        time, state, control, flat, *_rest, exit_status, _camera = simulate(
            RotorpyWorld(world.to_dict()), initial, vehicle, controller, followed, wind,
            imu, mocap, NullEstimator(), t_final, 1.0 / settings.sim_rate_hz,
            settings.collision_radius_m, False, terminate=None,
        )
    finally:
        if bar is not None:
            bar.close()
    return FlightData(
        time_s=np.asarray(time, dtype=float),
        position_m=np.asarray(state["x"], dtype=float),
        velocity_m_s=np.asarray(state["v"], dtype=float),
        quaternion=np.asarray(state["q"], dtype=float),
        angular_velocity_rad_s=np.asarray(state["w"], dtype=float),
        rotor_speeds_rad_s=np.asarray(state["rotor_speeds"], dtype=float),
        desired_position_m=np.asarray(flat["x"], dtype=float),
        desired_velocity_m_s=np.asarray(flat["x_dot"], dtype=float),
        cmd_motor_speeds_rad_s=np.asarray(control["cmd_motor_speeds"], dtype=float),
        cmd_thrust_n=np.asarray(control["cmd_thrust"], dtype=float).reshape(-1),
        cmd_moment_n_m=np.asarray(control["cmd_moment"], dtype=float),
        wind_m_s=np.asarray(state["wind"], dtype=float),
        exit_status=exit_status.name,
    )
