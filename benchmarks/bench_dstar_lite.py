"""Benchmark: D* Lite against re-running A* from scratch after every sensor update.

On the large suite (``world_suite(n, size="large", seed=seed)``: 100×100×20 = 200k voxels),
for each world and sensor, in the same process, after a warm-up that compiles the
numba kernels:

1. **D* Lite** navigates from start to goal (``quadnav.planners.dstar_lite``). Its
   planning time is :attr:`DStarLiteResult.time_s` (Initialize, edge repairs, every
   ComputeShortestPath and move choice; sensing excluded), the minimum over repeats.
2. **A* from scratch, same travelled path**: at every point where D* Lite
   searched (the first reading and each map change), ``search_occupancy`` runs A*
   from the robot's voxel to the goal on the map the robot knew then. The travel
   is D* Lite's, so both planners face the same maps at the same voxels; the A*
   cost must equal D* Lite's ``rhs(s_start)`` at every one of them (checked). Its
   time is the sum of those searches, minimum over repeats. **ratio = D* Lite time
   ÷ this time**; the incremental-search claim is ratio ≤ 0.3.
3. **A*-replanning robot**: a robot that follows its own A* path and re-plans from
   scratch after every map change. Its ties between equal-cost paths differ from
   D* Lite's ``argmin c + g``, so it travels a different path; its travelled cost
   and total A* time are printed beside (comparison by travelled COST).

Run: ``python benchmarks/bench_dstar_lite.py [--worlds 5] [--seed 0] [--repeats 3]
[--heuristic euclidean|octile]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from quadnav.errors import NoPathError
from quadnav.grid import VoxelGrid
from quadnav.planners import SensorModel, dstar_lite, path_cost, search_occupancy
from quadnav.worldgen import world_suite
from quadnav.worlds import World, paper_world

TARGET_RATIO = 0.3
Voxel = tuple[int, int, int]


@dataclass(frozen=True)
class Row:
    world: str
    sensor: str
    steps: int
    searches: int
    dstar_s: float
    dstar_expanded: int
    astar_s: float
    astar_expanded: int
    cost: float
    optimal: float
    robot_cost: float
    robot_searches: int
    robot_s: float

    @property
    def ratio(self) -> float:
        return self.dstar_s / self.astar_s


def endpoints(world: World, grid: VoxelGrid) -> tuple[Voxel, Voxel]:
    return grid.check_free_point(world.start, "start"), grid.check_free_point(world.goal, "goal")


def astar_robot(grid: VoxelGrid, start: Voxel, goal: Voxel, model: SensorModel,
                heuristic: str = "euclidean") -> tuple[float, int, float]:
    """The A*-replanning robot: ``(travelled cost, searches, total search time s)``."""
    known = np.zeros(grid.shape, dtype=bool)
    seen = model.occupied_seen(start)
    known[tuple(seen.T)] = True
    searches, total_s = 0, 0.0

    def search(here: Voxel) -> np.ndarray:
        nonlocal searches, total_s
        tic = time.perf_counter()
        plan, _, _ = search_occupancy(known, here, goal, heuristic=heuristic)
        total_s += time.perf_counter() - tic
        searches += 1
        if len(plan) == 0:
            raise NoPathError(f"A* robot: no path from {here}")
        return plan

    here, travelled = start, [start]
    plan, step = search(here), 1
    while here != goal:
        target: Voxel = tuple(int(v) for v in plan[step])  # type: ignore[assignment]
        if grid.occupied[target]:
            seen = np.array([target])  # collision: stay, learn the voxel
        else:
            here, step = target, step + 1
            travelled.append(here)
            seen = model.occupied_seen(here)
            seen = seen[~known[tuple(seen.T)]]
        if len(seen):
            known[tuple(seen.T)] = True
            plan, step = search(here), 1
    return path_cost(np.array(travelled)), searches, total_s


def measure(world: World, sensor: str, sensor_range: int, heuristic: str,
            repeats: int) -> Row:
    grid = VoxelGrid.from_world(world)
    start, goal = endpoints(world, grid)
    points: list[tuple[Voxel, np.ndarray, float]] = []

    def record(known: np.ndarray, voxel: Voxel, rhs_start: float) -> None:
        points.append((voxel, known.copy(), rhs_start))

    result = dstar_lite(grid, start, goal, sensor=sensor, sensor_range=sensor_range,
                        heuristic=heuristic, on_replan=record)
    dstar_s = result.time_s
    for _ in range(repeats - 1):
        again = dstar_lite(grid, start, goal, sensor=sensor, sensor_range=sensor_range,
                           heuristic=heuristic)
        assert np.array_equal(again.voxel_path, result.voxel_path), "D* Lite is not deterministic"
        dstar_s = min(dstar_s, again.time_s)

    astar_s, astar_expanded = float("inf"), 0
    for _ in range(repeats):
        total, astar_expanded = 0.0, 0
        for voxel, known, rhs_start in points:
            tic = time.perf_counter()
            _, cost, expanded = search_occupancy(known, voxel, goal, heuristic=heuristic)
            total += time.perf_counter() - tic
            astar_expanded += expanded
            assert abs(cost - rhs_start) <= 1e-9 * max(1.0, cost), (voxel, cost, rhs_start)
        astar_s = min(astar_s, total)

    model = SensorModel(grid, sensor, sensor_range)
    robot = min((astar_robot(grid, start, goal, model, heuristic) for _ in range(repeats)),
                key=lambda r: r[2])
    return Row(world.name, sensor, result.num_steps, len(points), dstar_s,
               result.nodes_expanded, astar_s, astar_expanded, result.cost,
               result.optimal_cost, *robot)


def warm_up() -> None:
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    start, goal = endpoints(world, grid)
    for sensor in ("rays14", "sphere"):
        for heuristic in ("euclidean", "octile"):
            dstar_lite(grid, start, goal, sensor=sensor, heuristic=heuristic)
            astar_robot(grid, start, goal, SensorModel(grid, sensor), heuristic)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=5, help="large worlds (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="suite seed (default 0)")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats, min kept")
    parser.add_argument("--sensor", choices=["rays14", "sphere", "both"], default="both")
    parser.add_argument("--sensor-range", type=int, default=20, help="R, voxels (default 20)")
    parser.add_argument("--heuristic", choices=["euclidean", "octile"], default="euclidean",
                        help="heuristic of both planners (default: euclidean, the paper's)")
    args = parser.parse_args()
    sensors = ["rays14", "sphere"] if args.sensor == "both" else [args.sensor]

    tic = time.perf_counter()
    warm_up()
    print(f"warm-up (numba compile or cache load, excluded): {time.perf_counter() - tic:.2f} s")
    worlds = world_suite(args.worlds, size="large", seed=args.seed)
    shape = VoxelGrid.from_world(worlds[0]).shape
    print(f"large suite, seed {args.seed}: {len(worlds)} worlds of {shape} = "
          f"{int(np.prod(shape))} voxels; sensor range {args.sensor_range}; "
          f"{args.heuristic} heuristic for both planners; "
          f"min of {args.repeats} repeats\n")
    header = (f"{'world':<12}{'sensor':<8}{'steps':>6}{'srch':>5}"
              f"{'D* ms':>9}{'D* exp':>9}{'D* exp/s':>10}"
              f"{'A* ms':>9}{'A* exp':>10}{'A* exp/s':>10}{'ratio':>7}"
              f"{'cost':>8}{'opt':>7}{'robot':>8}{'r.srch':>7}{'r.A* ms':>9}")
    print(header)
    print("-" * len(header))
    rows = []
    for world in worlds:
        for sensor in sensors:
            row = measure(world, sensor, args.sensor_range, args.heuristic, args.repeats)
            rows.append(row)
            print(f"{row.world:<12}{row.sensor:<8}{row.steps:>6}{row.searches:>5}"
                  f"{row.dstar_s * 1e3:>9.1f}{row.dstar_expanded:>9}"
                  f"{row.dstar_expanded / row.dstar_s:>10.3g}"
                  f"{row.astar_s * 1e3:>9.1f}{row.astar_expanded:>10}"
                  f"{row.astar_expanded / row.astar_s:>10.3g}{row.ratio:>7.3f}"
                  f"{row.cost:>8.2f}{row.optimal:>7.2f}{row.robot_cost:>8.2f}"
                  f"{row.robot_searches:>7}{row.robot_s * 1e3:>9.1f}", flush=True)

    print("\nsrch: searches at the same replan points (the first included); cost: travelled "
          "voxels (identical for D* Lite and the A* peer); robot: the A*-replanning robot's "
          "own travelled cost, searches and A* time.")
    for sensor in sensors:
        mine = [r for r in rows if r.sensor == sensor]
        total = sum(r.dstar_s for r in mine) / sum(r.astar_s for r in mine)
        worst = max(r.ratio for r in mine)
        robot = sum(r.dstar_s for r in mine) / sum(r.robot_s for r in mine)
        cost = sum(r.cost for r in mine) / sum(r.robot_cost for r in mine)
        verdict = "PASS" if worst <= TARGET_RATIO else "FAIL"
        print(f"{sensor}: D* Lite ÷ A* from scratch, same path: {total:.3f} over all worlds, "
              f"worst world {worst:.3f} (target ≤ {TARGET_RATIO}: {verdict}); "
              f"÷ A*-replanning robot's time {robot:.3f}; "
              f"travelled cost D* Lite ÷ A* robot {cost:.3f}")


if __name__ == "__main__":
    main()
