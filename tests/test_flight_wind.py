"""RotorPy vehicles and wind: each vehicle flies the paper map, wind pushes the flight off its
track and is recorded, wind specs parse into RotorPy's own wind objects, bad specs are one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rotorpy.wind.default_winds import ConstantWind, NoWind, SinusoidWind
from rotorpy.wind.dryden_winds import DrydenGust

from quadnav.cli import main
from quadnav.errors import QuadnavError
from quadnav.flight import (
    VEHICLES,
    FlightResult,
    FlightSettings,
    InvalidWindError,
    UnknownVehicleError,
    fly_path,
    fly_waypoints,
    get_vehicle,
    hover_state,
    make_wind,
    parse_wind,
)
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worlds import paper_world

WORLD = paper_world()


@pytest.fixture(scope="module")
def paper_path() -> np.ndarray:
    grid = VoxelGrid.from_world(WORLD)
    plan = astar(grid, grid.point_to_index(WORLD.start), grid.point_to_index(WORLD.goal),
                 start_point=WORLD.start, goal_point=WORLD.goal)
    return plan.metric_path


def _fly(path: np.ndarray, **settings: object) -> FlightResult:
    return fly_path(WORLD, VoxelGrid.from_world(WORLD), path, FlightSettings(**settings))


@pytest.fixture(scope="module")
def still_crazyflie(paper_path: np.ndarray) -> FlightResult:
    return _fly(paper_path)


@pytest.fixture(scope="module")
def windy_crazyflie(paper_path: np.ndarray) -> FlightResult:
    return _fly(paper_path, wind="constant:2,0,0")


# ------------------------------------------------------------------ vehicles
@pytest.mark.parametrize("vehicle", sorted(VEHICLES))
def test_each_vehicle_flies_the_paper_astar_path_cleanly(
    vehicle: str, paper_path: np.ndarray, still_crazyflie: FlightResult
) -> None:
    r = still_crazyflie if vehicle == "crazyflie" else _fly(paper_path, vehicle=vehicle)
    assert r.success and not r.collided and r.exit_status == "COMPLETE", r.verdict()
    radius = VEHICLES[vehicle].robot_radius_m
    assert r.settings.collision_radius_m == radius
    assert r.min_clearance_m >= radius  # judged with the vehicle's own radius
    assert r.goal_error_m <= 0.05
    np.testing.assert_array_equal(r.data.wind_m_s, 0.0)
    assert 0.0 < r.mean_tracking_error_m < r.max_tracking_error_m < 0.2
    # Flown with that vehicle's own dynamics: its rotors hover near its hover speed.
    hover = get_vehicle(vehicle).hover_rotor_speed_rad_s()
    np.testing.assert_allclose(r.data.rotor_speeds_rad_s[0], hover)
    assert np.median(r.data.rotor_speeds_rad_s) == pytest.approx(hover, rel=0.1)


def test_vehicles_differ_where_rotorpy_says() -> None:
    cf, hb = get_vehicle("crazyflie"), get_vehicle("hummingbird")
    assert (cf.params["mass"], hb.params["mass"]) == (0.03, 0.5)
    assert cf.arm_m == pytest.approx(0.043) and hb.arm_m == pytest.approx(0.17)
    # The radius is the course's 0.25 m or the vehicle's reach, whichever is larger.
    for v in (cf, hb):
        assert v.robot_radius_m == max(0.25, v.reach_m)
    # Hover: the rotors hold the weight.
    for name in VEHICLES:
        p = get_vehicle(name).params
        speeds = hover_state((0.0, 0.0, 1.0), name)["rotor_speeds"]
        assert p["k_eta"] * np.sum(speeds**2) == pytest.approx(p["mass"] * 9.81)


def test_robot_radius_follows_the_vehicle_unless_given() -> None:
    assert FlightSettings().collision_radius_m == 0.25
    assert FlightSettings(vehicle="hummingbird").collision_radius_m == 0.27
    assert FlightSettings(vehicle="hummingbird", robot_radius_m=0.4).collision_radius_m == 0.4
    record = FlightSettings(vehicle="hummingbird", wind="dryden:1,0,0").to_dict()
    assert record["vehicle"] == "hummingbird" and record["robot_radius_m"] == 0.27
    assert record["wind"] == "dryden:1,0,0:1,1,1" and record["wind_seed"] == 0
    json.dumps(record)  # JSON-ready


# ---------------------------------------------------------------------- wind
def test_strong_constant_wind_pushes_the_flight_off_its_track(
    still_crazyflie: FlightResult, windy_crazyflie: FlightResult
) -> None:
    still, windy = still_crazyflie, windy_crazyflie
    np.testing.assert_array_equal(windy.data.wind_m_s, [[2.0, 0.0, 0.0]] * len(windy.data))
    assert windy.mean_tracking_error_m > 1.5 * still.mean_tracking_error_m
    # The desired trajectory is the same; the flown one is not.
    n = min(len(still.data), len(windy.data))
    np.testing.assert_allclose(windy.data.desired_position_m[:n], still.data.desired_position_m[:n])
    assert np.abs(windy.data.position_m[:n] - still.data.position_m[:n]).max() > 0.05
    # SE(3) control has no integral term: it holds the goal downwind, too far for 0.05 m.
    assert not windy.success and not windy.collided and not windy.at_goal
    offset = windy.data.position_m[-1] - np.asarray(WORLD.goal)
    assert offset[0] > 0.05 and abs(offset[0]) > 3 * max(abs(offset[1]), abs(offset[2]))


def test_gusts_are_the_same_for_a_seed_and_differ_for_another() -> None:
    line = [WORLD.start, (-1.5, -1.5, 1.0)]
    common = {"wind": "dryden:0,0,0:200,200,200", "settle_time_s": 0.5}
    a = fly_waypoints(WORLD, line, FlightSettings(wind_seed=1, **common))
    b = fly_waypoints(WORLD, line, FlightSettings(wind_seed=1, **common))
    c = fly_waypoints(WORLD, line, FlightSettings(wind_seed=2, **common))
    np.testing.assert_array_equal(a.data.position_m, b.data.position_m)
    np.testing.assert_array_equal(a.data.wind_m_s, b.data.wind_m_s)
    assert np.abs(a.data.wind_m_s - c.data.wind_m_s).max() > 0.1
    assert not np.array_equal(a.data.position_m, c.data.position_m)


def test_wind_specs_become_rotorpy_wind_objects() -> None:
    origin = np.zeros(3)
    assert isinstance(make_wind("none", dt_s=0.01), NoWind)
    steady = make_wind("constant:3,-1,0.5", dt_s=0.01)
    assert isinstance(steady, ConstantWind)
    assert steady.update(7.0, origin).tolist() == [3.0, -1.0, 0.5]
    wave = make_wind("sinusoid:2,0,1:0.25,1,1:1,0,0", dt_s=0.01)
    assert isinstance(wave, SinusoidWind)
    # A sin(2π f (t + p)): x at t = 0 is 2 sin(2π·0.25·1) = 2; z at t = 0.25 is sin(π/2) = 1.
    np.testing.assert_allclose(wave.update(0.0, origin), [2.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(wave.update(0.25, origin)[2], 1.0)
    gusts = make_wind("dryden:4,0,0:1,1,1", dt_s=0.01, seed=3)
    assert isinstance(gusts._wind, DrydenGust)
    series = np.array([gusts.update(0.01 * k, origin) for k in range(500)])
    assert np.abs(series.mean(axis=0) - [4.0, 0.0, 0.0]).max() < 0.05
    assert series.std(axis=0).min() > 0.0


def test_gusts_leave_the_global_random_state_alone() -> None:
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    wind = make_wind("dryden:0,0,0:1,1,1", dt_s=0.01, seed=0)
    first = [wind.update(0.01 * k, np.zeros(3)) for k in range(50)]
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    again = make_wind("dryden:0,0,0:1,1,1", dt_s=0.01, seed=0)
    np.random.seed(12345)  # noqa: NPY002  (a caller reseeding changes nothing)
    np.testing.assert_array_equal(first, [again.update(0.01 * k, np.zeros(3)) for k in range(50)])


@pytest.mark.parametrize(
    ("spec", "canonical"),
    [
        ("none", "none"),
        (" None ", "none"),
        ("constant:1,2,3", "constant:1,2,3"),
        ("constant:-0.5,0,0", "constant:-0.5,0,0"),
        ("sinusoid:1,0,0", "sinusoid:1,0,0:1,1,1:0,0,0"),
        ("sinusoid:1,1,0:0.5,0.5,0.5", "sinusoid:1,1,0:0.5,0.5,0.5:0,0,0"),
        ("dryden:2,0,0", "dryden:2,0,0:1,1,1"),
        ("dryden:2,0,0:0,0.5,0", "dryden:2,0,0:0,0.5,0"),
    ],
)
def test_wind_specs_parse(spec: str, canonical: str) -> None:
    parsed = parse_wind(spec)
    assert str(parsed) == canonical and parse_wind(str(parsed)) == parsed


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("gale", "unknown wind 'gale'; expected none, constant:VX,VY,VZ"),
        ("", "unknown wind ''"),
        ("constant", "wind 'constant': expected constant:VX,VY,VZ"),
        ("constant:1,2", "expected three finite numbers VX,VY,VZ, got '1,2'"),
        ("constant:1,2,3,4", "got '1,2,3,4'"),
        ("constant:a,b,c", "got 'a,b,c'"),
        ("constant:nan,0,0", "got 'nan,0,0'"),
        ("constant:inf,0,0", "got 'inf,0,0'"),
        ("constant:1e9,0,0", "wind speed 1e+09 out of range; expected -30 to 30"),
        ("constant:1,0,0:1,1,1", "expected constant:VX,VY,VZ"),
        ("none:1,2,3", "wind 'none:1,2,3': expected none"),
        ("sinusoid:-1,0,0", "amplitude -1 out of range"),
        ("sinusoid:1,0,0:100,1,1", "frequency 100 out of range; expected 0 to 50"),
        ("sinusoid:1,0,0:1,1,1:0,0,0:1,1,1", "expected sinusoid:AX,AY,AZ:FX,FY,FZ:PX,PY,PZ"),
        ("dryden:0,0,0:-1,1,1", "turbulence intensity -1 out of range"),
        ("dryden:0,0", "expected three finite numbers MX,MY,MZ, got '0,0'"),
        ("dryden:", "expected dryden:MX,MY,MZ:SX,SY,SZ (the first 1 required)"),
    ],
)
def test_bad_wind_specs_are_refused(spec: str, message: str) -> None:
    with pytest.raises(InvalidWindError) as info:
        parse_wind(spec)
    text = str(info.value)
    assert message in text and "\n" not in text
    with pytest.raises(QuadnavError):
        FlightSettings(wind=spec)


def test_bad_vehicle_and_seed_are_refused() -> None:
    with pytest.raises(UnknownVehicleError, match="unknown vehicle 'blimp'; expected one of "
                                                  "crazyflie, hummingbird"):
        FlightSettings(vehicle="blimp")
    for seed in (-1, 2**32, 1.5, True):
        with pytest.raises(QuadnavError, match="wind_seed must be an integer"):
            FlightSettings(wind_seed=seed)


# ----------------------------------------------------------------------- CLI
def test_cli_records_vehicle_and_wind(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    code = main(["fly", "fixed", "--planner", "astar", "--wind", "constant:2,0,0",
                 "--no-progress", "-o", str(out)])
    assert code == 1  # pushed off the goal
    assert "missed the goal" in capsys.readouterr().out
    summary = json.loads((out / "flight.json").read_text())
    settings = summary["settings"]
    assert (settings["vehicle"], settings["wind"], settings["robot_radius_m"]) == (
        "crazyflie", "constant:2,0,0", 0.25)
    assert summary["result"]["mean_tracking_error_m"] > 0.05
    header = (out / "flight.csv").read_text().splitlines()[0].split(",")
    table = np.loadtxt(out / "flight.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, header.index("wind_x_m_s")], 2.0)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--wind", "gale:9"], "unknown wind 'gale:9'"),
        (["--wind", "constant:1,2"], "wind 'constant:1,2': expected three finite numbers"),
        (["--wind", "constant:99,0,0"], "wind speed 99 out of range"),
        (["--wind", "dryden:0,0,0:x,1,1"], "got 'x,1,1'"),
        (["--vehicle", "blimp"], "unknown vehicle 'blimp'"),
        (["--wind-seed", "-1"], "wind_seed must be an integer in [0, 2**32), got -1"),
        (["--wind-seed", "x"], "invalid int value: 'x'"),
        (["--robot-radius-m", "-1"], "robot_radius_m must be a number >= 0, got -1.0"),
    ],
)
def test_cli_bad_vehicle_or_wind_exits_2_with_one_line(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    try:
        code = main(["fly", "fixed", "--planner", "astar", "--output-dir", str(out), *argv])
    except SystemExit as exit_:  # argparse's own type errors
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "Traceback" not in err
    assert not out.exists()
