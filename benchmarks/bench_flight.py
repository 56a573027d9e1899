"""Benchmark: the flight sandbox, stage by stage, and its line-of-sight test.

1. **Line of sight.** ``segment_is_free`` (exact: the segment cut at every voxel
   plane it crosses) against its obvious peer, sampling the segment every 1 cm
   and checking each sample's voxel, on random segments in the inflated grid
   of random worlds. Printed: time per call of both, **ratio = exact ÷
   sampling**, and how often sampling calls a segment free that clips an
   occupied voxel (it misses thin corner clips; the exact test cannot).
2. **Paper map, A* path**: wall time of each stage (validate, prune, safe
   min-snap trajectory, RotorPy simulation, judge, plots, mp4), the flight
   figures, and the simulation's real-time factor (simulated ÷ wall seconds).
3. **Suite**: A* paths of ``world_suite(n, size=size, seed=seed)`` flown at the mean
   speed asked for: clean flights, collisions, misses, smallest clearance.

Run: ``python benchmarks/bench_flight.py [--segments 2000] [--worlds 10]
[--size paper] [--seed 0] [--speed 1.0]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from quadnav.flight import (
    FlightSettings,
    fly_path,
    judge,
    prune_waypoints,
    safe_trajectory,
    segment_is_free,
    simulate_flight,
    validate_path,
)
from quadnav.flight.outputs import save_plots, write_animation, write_csv
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import world_suite
from quadnav.worlds import paper_world


def _sampled_free(grid: VoxelGrid, a: np.ndarray, b: np.ndarray, step_m: float = 0.01) -> bool:
    n = max(int(np.ceil(np.linalg.norm(b - a) / step_m)), 1) + 1
    points = a + (b - a) * np.linspace(0.0, 1.0, n)[:, None]
    index = grid.point_to_index(points)
    if not np.all(grid.in_bounds(index)):
        return False
    return not bool(grid.occupied[tuple(index.T)].any())


def bench_line_of_sight(segments: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    worlds = [paper_world(), *world_suite(3, size="medium", seed=seed)]
    exact_s = sampled_s = 0.0
    free = missed = 0
    for k in range(segments):
        world = worlds[k % len(worlds)]
        grid = VoxelGrid.from_world(world)
        a = rng.uniform(world.lower, world.upper)
        b = np.clip(a + rng.normal(scale=1.5, size=3), world.lower, world.upper - 1e-9)
        tic = time.perf_counter()
        exact = segment_is_free(grid, a, b)
        exact_s += time.perf_counter() - tic
        tic = time.perf_counter()
        sampled = _sampled_free(grid, a, b)
        sampled_s += time.perf_counter() - tic
        free += exact
        missed += sampled and not exact
        assert not (exact and not sampled), "exact test passed a segment with an occupied sample"
    print(f"line of sight, {segments} random segments (paper + 3 medium worlds), "
          f"{free} free:")
    print(f"  exact traversal {exact_s / segments * 1e6:8.1f} µs/segment")
    print(f"  1 cm sampling   {sampled_s / segments * 1e6:8.1f} µs/segment")
    print(f"  ratio exact/sampling = {exact_s / sampled_s:.3f}; sampling called "
          f"{missed} blocked segments free")


def bench_paper_stages(speed: float) -> None:
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    plan = astar(grid, grid.point_to_index(world.start), grid.point_to_index(world.goal),
                 start_point=world.start, goal_point=world.goal)
    settings = FlightSettings(speed_m_s=speed)
    fly_path(world, grid, plan.metric_path, settings)  # warm-up: imports, caches
    times: dict[str, float] = {}

    def timed(name: str, fn, *args, **kwargs):  # type: ignore[no-untyped-def]
        tic = time.perf_counter()
        out = fn(*args, **kwargs)
        times[name] = time.perf_counter() - tic
        return out

    points = timed("validate", validate_path, grid, world, plan.metric_path)
    keep = timed("prune", prune_waypoints, grid, points)
    safe = timed("trajectory", safe_trajectory, world, points, keep, settings.speed_m_s,
                 settings.collision_radius_m + settings.tracking_margin_m,
                 settings.max_acceleration_m_s2)
    data = timed("simulate", simulate_flight, world, safe.trajectory, settings)
    result = timed("judge", judge, world, data, path=points, waypoints=safe.waypoints,
                   settings=settings, planning_time_s=0.0,
                   trajectory_speed_m_s=safe.speed_m_s)
    with tempfile.TemporaryDirectory() as folder:
        timed("csv", write_csv, data, Path(folder) / "flight.csv")
        timed("plots", save_plots, world, result, folder)
        frames = timed("mp4", write_animation, world, result, Path(folder) / "flight.mp4")
    print(f"paper map, A* path ({plan.cost_m:.3f} m, {len(plan.metric_path)} points), "
          f"asked {speed:g} m/s:")
    print("  " + result.verdict())
    print("  stages (s): " + ", ".join(f"{k} {v:.3f}" for k, v in times.items()))
    print(f"  simulation: {result.flight_time_s:.2f} s simulated in {times['simulate']:.2f} s "
          f"wall = {result.flight_time_s / times['simulate']:.2f}× real time; mp4 "
          f"{frames} frames at {frames / times['mp4']:.1f} frames/s")


def bench_suite(count: int, size: str, seed: int, speed: float) -> None:
    settings = FlightSettings(speed_m_s=speed)
    clean = collided = missed = 0
    clearances, wall = [], 0.0
    for world in world_suite(count, size=size, seed=seed):
        grid = VoxelGrid.from_world(world)
        plan = astar(grid, grid.point_to_index(world.start), grid.point_to_index(world.goal),
                     start_point=world.start, goal_point=world.goal)
        tic = time.perf_counter()
        result = fly_path(world, grid, plan.metric_path, settings)
        wall += time.perf_counter() - tic
        clean += result.success
        collided += result.collided
        missed += not result.at_goal
        clearances.append(result.min_clearance_m)
        if not result.success:
            print(f"  {world.name}: {result.verdict()}")
    print(f"suite {size} × {count} (seed {seed}), A* paths at {speed:g} m/s asked: "
          f"{clean}/{count} clean, {collided} collided, {missed} missed the goal, "
          f"smallest clearance {min(clearances):.3f} m, {wall / count:.2f} s wall per flight")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, default=2000)
    parser.add_argument("--worlds", type=int, default=10)
    parser.add_argument("--size", default="paper")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--speed", type=float, default=1.0)
    args = parser.parse_args()
    bench_line_of_sight(args.segments, args.seed)
    bench_paper_stages(args.speed)
    bench_suite(args.worlds, args.size, args.seed, args.speed)


if __name__ == "__main__":
    main()
