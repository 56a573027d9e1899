"""Benchmark: how clean flights fall as the wind grows, for each RotorPy vehicle.

On ``world_suite(n, family, "paper", seed)`` for a few families, each world's
A* path (the paper grid: 0.25 m voxels, 0.2 m margin) is flown by every vehicle
(``--vehicles``) in a constant wind of each speed (``--speeds``, m/s) blowing
in one random horizontal direction per world (seeded by ``--seed``, the same
direction for every speed and vehicle), with ``quadnav.flight``'s defaults
otherwise. ``--gusts SIGMA`` adds a series per vehicle in RotorPy's Dryden
model, the same mean wind plus gusts of parameter σ = SIGMA m/s.

Printed per vehicle and wind speed: flights, **clean-flight rate** (no
collision, stopped within 0.05 m of the goal), collisions, missed goals, and the
mean and worst tracking error (distance from the flown to the desired
position, averaged over each flight's steps, then over the flights) and the
median distance from the goal where the flight ended (flights that did not
collide). The figure
(``--figure``, default ``docs/figures/flight_wind.png``) draws the clean-flight
rate and the mean tracking error against the wind speed, one line per vehicle.

Run: ``python benchmarks/bench_flight_wind.py [--families random,walls,forest]
[--worlds 3] [--speeds 0,0.5,1,1.5,2,3,4] [--vehicles crazyflie,hummingbird] [--seed 0]
[--jobs 1] [--gusts SIGMA] [--figure PATH] [--csv PATH]``.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from dataclasses import astuple, dataclass, fields
from pathlib import Path

import numpy as np

from quadnav.flight import FlightSettings, fly_path
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import world_suite
from quadnav.worlds import World


@dataclass(frozen=True)
class Flight:
    """One judged flight of the benchmark."""

    world: str
    vehicle: str
    series: str
    wind_speed_m_s: float
    clean: bool
    collided: bool
    at_goal: bool
    mean_tracking_error_m: float
    max_tracking_error_m: float
    goal_error_m: float
    wall_s: float
    cpu_s: float


def _fly(task: tuple[World, np.ndarray, str, str, float, str]) -> Flight:
    world, path, vehicle, series, speed, wind = task
    grid = VoxelGrid.from_world(world)
    began, cpu = time.perf_counter(), time.process_time()
    result = fly_path(world, grid, path, FlightSettings(vehicle=vehicle, wind=wind))
    return Flight(world.name, vehicle, series, speed, result.success, result.collided,
                  result.at_goal, result.mean_tracking_error_m, result.max_tracking_error_m,
                  result.goal_error_m, time.perf_counter() - began, time.process_time() - cpu)


def _tasks(families: list[str], n: int, seed: int, speeds: list[float], vehicles: list[str],
           gusts: float | None) -> list[tuple[World, np.ndarray, str, str, float, str]]:
    tasks = []
    for f, family in enumerate(families):
        for i, world in enumerate(world_suite(n, family, "paper", seed)):
            grid = VoxelGrid.from_world(world)
            start, goal = world.endpoints()
            plan = astar(grid, grid.point_to_index(start), grid.point_to_index(goal),
                         start_point=start, goal_point=goal)
            heading = np.random.default_rng([seed, f, i]).uniform(0.0, 2.0 * math.pi)
            direction = np.array([math.cos(heading), math.sin(heading)])
            for vehicle in vehicles:
                for speed in speeds:
                    vx, vy = speed * direction
                    tasks.append((world, plan.metric_path, vehicle, "constant", speed,
                                  f"constant:{vx:.6f},{vy:.6f},0"))
                    if gusts is not None:
                        tasks.append((world, plan.metric_path, vehicle, f"dryden σ={gusts:g}",
                                      speed, f"dryden:{vx:.6f},{vy:.6f},0:{gusts},{gusts},{gusts}"))
    return tasks


def _table(flights: list[Flight]) -> list[tuple[str, str, float, int, float, float, float,
                                                float, float, float]]:
    rows = []
    keys = sorted({(f.vehicle, f.series, f.wind_speed_m_s) for f in flights},
                  key=lambda k: (k[0], k[1] != "constant", k[1], k[2]))
    for vehicle, series, speed in keys:
        group = [f for f in flights if (f.vehicle, f.series, f.wind_speed_m_s)
                 == (vehicle, series, speed)]
        rows.append((vehicle, series, speed, len(group),
                     100.0 * np.mean([f.clean for f in group]),
                     100.0 * np.mean([f.collided for f in group]),
                     100.0 * np.mean([not f.collided and not f.at_goal for f in group]),
                     float(np.mean([f.mean_tracking_error_m for f in group])),
                     float(np.mean([f.max_tracking_error_m for f in group])),
                     float(np.median([f.goal_error_m for f in group if not f.collided]
                                     or [np.nan]))))
    return rows


def _figure(rows: list, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (rate_ax, error_ax) = plt.subplots(1, 2, figsize=(11, 4.2))
    colors = {"crazyflie": "tab:blue", "hummingbird": "tab:orange"}
    for vehicle, series in sorted({(r[0], r[1]) for r in rows}):
        mine = [r for r in rows if (r[0], r[1]) == (vehicle, series)]
        speeds = [r[2] for r in mine]
        style = {"color": colors.get(vehicle), "marker": "o",
                 "ls": "-" if series == "constant" else "--"}
        label = vehicle if series == "constant" else f"{vehicle}, {series}"
        rate_ax.plot(speeds, [r[4] for r in mine], label=f"{label}: clean", **style)
        rate_ax.plot(speeds, [100 - r[5] for r in mine], label=f"{label}: no collision",
                     **{**style, "ls": ":", "marker": "s", "ms": 4})
        error_ax.plot(speeds, [100 * r[7] for r in mine], label=label, **style)
    rate_ax.set_ylabel("flights (%)")
    rate_ax.set_ylim(-3, 103)
    error_ax.set_ylabel("mean tracking error (cm)")
    error_ax.set_ylim(bottom=0)
    for ax in (rate_ax, error_ax):
        ax.set_xlabel("constant wind speed (m/s), random horizontal direction per world")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=9)
    rate_ax.set_title("solid: clean (no collision, stopped within 0.05 m of the goal)\n"
                      "dotted: no collision", fontsize=10)
    error_ax.set_title("distance flown ↔ desired position, mean over the flight", fontsize=10)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", default="random,walls,forest")
    parser.add_argument("--worlds", type=int, default=3, help="worlds per family")
    parser.add_argument("--speeds", default="0,0.5,1,1.5,2,3,4", help="wind speeds, m/s")
    parser.add_argument("--vehicles", default="crazyflie,hummingbird")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--gusts", type=float, default=None, metavar="SIGMA",
                        help="also fly RotorPy's Dryden gusts of parameter SIGMA m/s")
    parser.add_argument("--figure", type=Path, default=Path("docs/figures/flight_wind.png"))
    parser.add_argument("--csv", type=Path, default=None, help="also write every flight here")
    args = parser.parse_args()
    families = args.families.split(",")
    speeds = [float(s) for s in args.speeds.split(",")]
    vehicles = args.vehicles.split(",")

    began = time.perf_counter()
    tasks = _tasks(families, args.worlds, args.seed, speeds, vehicles, args.gusts)
    print(f"{len(tasks)} flights: {len(families)} families ({', '.join(families)}) x "
          f"{args.worlds} paper-size worlds x {len(vehicles)} vehicles x {len(speeds)} wind "
          f"speeds" + ("" if args.gusts is None else " x 2 series") + f", seed {args.seed}")
    flights: list[Flight] = []
    with ProcessPoolExecutor(args.jobs) if args.jobs > 1 else nullcontext() as pool:
        for flight in (pool.map(_fly, tasks, chunksize=1) if pool else map(_fly, tasks)):
            flights.append(flight)
            if len(flights) % 10 == 0:
                print(f"  {len(flights)}/{len(tasks)} flights, "
                      f"{time.perf_counter() - began:.0f} s", file=sys.stderr, flush=True)
    wall = time.perf_counter() - began
    if args.csv is not None:
        with args.csv.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow([field.name for field in fields(Flight)])
            writer.writerows(astuple(flight) for flight in flights)

    rows = _table(flights)
    print()
    print("| vehicle | wind | wind speed (m/s) | flights | clean | collided | missed goal "
          "| tracking error, mean (m) | tracking error, worst per flight, mean (m) "
          "| goal error, median without collisions (m) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for vehicle, series, speed, count, clean, collided, missed, mean_err, max_err, goal in rows:
        print(f"| {vehicle} | {series} | {speed:g} | {count} | {clean:.0f} % | {collided:.0f} % "
              f"| {missed:.0f} % | {mean_err:.3f} | {max_err:.3f} | {goal:.3f} |")
    print(f"\n{len(flights)} flights in {wall:.0f} s wall ({args.jobs} job(s)); per flight "
          f"{np.mean([f.wall_s for f in flights]):.1f} s wall, "
          f"{np.mean([f.cpu_s for f in flights]):.1f} s CPU")
    _figure(rows, args.figure, f"A* paths of {len(families) * args.worlds} paper-size worlds "
                               f"({', '.join(families)}) flown in RotorPy in a constant wind")
    print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
