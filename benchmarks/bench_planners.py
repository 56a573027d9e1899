"""Benchmark: quadnav's A* against scikit-image, networkx, dijkstra3d and pathfinding3d.

quadnav's A* runs with its default octile heuristic and with the paper's Euclidean one.

Every planner runs in the same process on the same occupancy grids (64×64×16 and
128×128×32 voxels of block obstacles), between the same start and goal. Each
time is the median of several runs after a warm-up (numba compilation and
graph construction are excluded and reported apart). The script prints each
peer's time, the ratio peer ÷ quadnav, and whether its path cost equals the
optimum; then it times building the grid and the ray table of a 128×128×32
world.

Run: ``python benchmarks/bench_planners.py [--repeats 5] [--skip-slow]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from quadnav.grid import VoxelGrid
from quadnav.planners import astar, dijkstra, path_cost
from quadnav.sensing import RaySensor
from quadnav.worlds import Block, World

RESOLUTION_M = 0.25


@dataclass(frozen=True)
class Row:
    planner: str
    time_s: float
    cost: float
    note: str = ""


def block_world(shape: tuple[int, int, int], num_blocks: int, seed: int) -> World:
    """Random boxes (0.5–2.5 m footprint, up to 90 % of the height) in a world whose
    0.25 m grid has exactly ``shape`` voxels; start and goal near opposite corners."""
    rng = np.random.default_rng(seed)
    upper = np.array(shape, dtype=float) * RESOLUTION_M
    blocks = []
    for _ in range(num_blocks):
        size = np.array([*rng.uniform(0.5, 2.5, 2), rng.uniform(0.3, 0.9) * upper[2]])
        lo = rng.uniform(0, upper - size)
        lo[2] = 0.0 if rng.random() < 0.7 else lo[2]  # most stand on the floor
        hi = lo + size
        blocks.append(Block((lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])))
    start = (0.3, 0.3, 0.3)
    goal = tuple(float(u - 0.3) for u in upper)
    world = World((0.0, upper[0], 0.0, upper[1], 0.0, upper[2]), tuple(blocks),
                  start, goal, name=f"bench{shape}")  # type: ignore[arg-type]
    keep = [b for b in world.blocks
            if b.distance_to_point(start) > 0.6 and b.distance_to_point(goal) > 0.6]
    return World(world.bounds, tuple(keep), world.start, world.goal, name=world.name)


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - began)
    return statistics.median(times), result


def run_case(shape: tuple[int, int, int], num_blocks: int, repeats: int, skip_slow: bool) -> None:
    import dijkstra3d
    import networkx as nx
    from skimage.graph import MCP_Geometric

    world = block_world(shape, num_blocks, seed=1)
    grid = VoxelGrid.from_world(world, RESOLUTION_M, 0.2)
    assert grid.shape == shape, grid.shape
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    print(f"\n## grid {shape[0]}x{shape[1]}x{shape[2]} = {grid.size:,} voxels, "
          f"{grid.occupied.mean():.0%} occupied, {num_blocks} pillars, start {start}, goal {goal}")

    astar(grid, start, goal)  # warm-up: numba loads or compiles the kernel
    t_astar, plan = median_time(lambda: astar(grid, start, goal), repeats)
    optimum = plan.cost  # type: ignore[attr-defined]
    rows = [Row("quadnav astar (octile)", t_astar, optimum,
                f"{plan.nodes_expanded:,} expanded")]  # type: ignore[attr-defined]
    t_euc, eplan = median_time(lambda: astar(grid, start, goal, heuristic="euclidean"), repeats)
    rows.append(Row("quadnav astar (euclidean)", t_euc, eplan.cost,  # type: ignore[attr-defined]
                    f"{eplan.nodes_expanded:,} expanded"))  # type: ignore[attr-defined]
    t_dij, dplan = median_time(lambda: dijkstra(grid, start, goal), repeats)
    rows.append(Row("quadnav dijkstra", t_dij, dplan.cost))  # type: ignore[attr-defined]

    costs = np.where(grid.occupied, np.inf, 1.0)

    def mcp() -> float:
        m = MCP_Geometric(costs, fully_connected=True)
        cumulative, _ = m.find_costs([start], [goal])
        return float(cumulative[goal])

    t_mcp, mcp_cost = median_time(mcp, repeats)
    rows.append(Row("skimage MCP_Geometric", t_mcp, float(mcp_cost)))  # type: ignore[arg-type]

    # dijkstra3d weighs an edge by the voxel entered (times the step length with
    # anisotropy); blocked voxels get an infinite weight.
    field = np.where(grid.occupied, np.inf, 1.0).astype(np.float32)

    def d3d() -> float:
        path = dijkstra3d.dijkstra(field, start, goal, connectivity=26, anisotropy=(1, 1, 1))
        return path_cost(path)

    t_d3d, d3d_cost = median_time(d3d, repeats)
    rows.append(Row("dijkstra3d (C++)", t_d3d, float(d3d_cost)))  # type: ignore[arg-type]

    began = time.perf_counter()
    offsets = [o for o in np.ndindex(3, 3, 3) if o != (1, 1, 1)]
    graph = nx.Graph()
    free = {tuple(int(v) for v in i) for i in np.argwhere(~grid.occupied)}
    for node in free:
        for o in offsets:
            nb = (node[0] + o[0] - 1, node[1] + o[1] - 1, node[2] + o[2] - 1)
            if nb in free:
                graph.add_edge(node, nb, weight=math.dist(node, nb))
    build_s = time.perf_counter() - began

    def nx_astar() -> float:
        path = nx.astar_path(graph, start, goal, heuristic=math.dist, weight="weight")
        return path_cost(np.array(path))

    t_nx, nx_cost = median_time(nx_astar, max(1, repeats // 2))
    rows.append(Row("networkx astar_path", t_nx, float(nx_cost),  # type: ignore[arg-type]
                    f"graph build {build_s:.1f} s not counted"))

    if not skip_slow or grid.size <= 70_000:
        from pathfinding3d.core.diagonal_movement import DiagonalMovement
        from pathfinding3d.core.grid import Grid
        from pathfinding3d.finder.a_star import AStarFinder

        matrix = (~grid.occupied).astype(np.int32)

        def pf3d() -> float:
            pgrid = Grid(matrix=matrix)
            finder = AStarFinder(diagonal_movement=DiagonalMovement.always)
            path, _ = finder.find_path(pgrid.node(*start), pgrid.node(*goal), pgrid)
            return path_cost(np.array([p.identifier for p in path]))

        t_pf, pf_cost = median_time(pf3d, 1)
        rows.append(Row("pathfinding3d AStarFinder", t_pf, float(pf_cost)))  # type: ignore[arg-type]

    print(f"{'planner':28s} {'time':>10s} {'ratio':>9s} {'cost':>9s}  optimal?  "
          "(ratio = time / quadnav astar, default octile heuristic)")
    for row in rows:
        ratio = row.time_s / t_astar
        optimal = "yes" if abs(row.cost - optimum) < 1e-6 else f"no (+{row.cost - optimum:.3f})"
        print(f"{row.planner:27s} {row.time_s * 1e3:8.2f}ms {ratio:8.1f}x {row.cost:9.4f}  "
              f"{optimal} {row.note}")
    print(f"target: MCP_Geometric / astar >= 10x -> {t_mcp / t_astar:.1f}x "
          f"(paper's euclidean heuristic: {t_mcp / t_euc:.1f}x); networkx / astar >= 50x -> "
          f"{t_nx / t_astar:.1f}x (euclidean: {t_nx / t_euc:.1f}x)")


def time_grid_and_rays(repeats: int) -> None:
    world = block_world((128, 128, 32), 240, seed=2)
    VoxelGrid.from_world(world, RESOLUTION_M, 0.2)
    t_grid, grid = median_time(lambda: VoxelGrid.from_world(world, RESOLUTION_M, 0.2), repeats)
    t_rays, _ = median_time(lambda: RaySensor(grid, 20), repeats)  # type: ignore[arg-type]
    total = t_grid + t_rays
    print(f"\n## build a 128x128x32 world ({len(world.blocks)} pillars): "
          f"grid {t_grid * 1e3:.1f} ms + 14-ray table (R=20) {t_rays * 1e3:.1f} ms "
          f"= {total:.3f} s (target < 1 s)")


CASES = {
    # name: (shape, number of random boxes)
    "64x64x16": ((64, 64, 16), 30),
    "128x128x32": ((128, 128, 32), 120),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-slow", action="store_true",
                        help="skip pathfinding3d on the large grid (pure Python, minutes)")
    args = parser.parse_args()
    for shape, count in CASES.values():
        run_case(shape, count, args.repeats, args.skip_slow)
    time_grid_and_rays(args.repeats)


if __name__ == "__main__":
    main()
