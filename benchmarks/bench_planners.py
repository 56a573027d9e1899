"""Benchmark: quadnav's A* against scikit-image, networkx, dijkstra3d and pathfinding3d.

quadnav's A* runs with its default octile heuristic and with the paper's Euclidean one.

Every planner runs in the same process on the same occupancy grids (64×64×16 and
128×128×32 voxels of block obstacles), between the same start and goal. Each
time is the median of several runs after a warm-up (numba compilation and
graph construction are excluded and reported apart). The script prints each
peer's time, the ratio peer ÷ quadnav, and whether its path cost equals the
optimum. A second table measures the open list: quadnav's search against the
same search with the hand-written binary heap it used before (kept in this file
as the baseline) and with numba's ``heapq`` on tuples (A*'s open list; Dijkstra
uses one FIFO queue per step length instead), and quadnav's Dijkstra against
dijkstra3d's C++ Dijkstra on the same graph. Then it times building the grid
and the ray table of a 128×128×32 world.

Run: ``python benchmarks/bench_planners.py [--repeats 5] [--skip-slow]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from quadnav.grid import VoxelGrid
from quadnav.planners import astar, cost_to_go, dijkstra, path_cost
from quadnav.planners.astar import (
    _NEIGHBOR_COSTS,
    CLOSED,
    HEURISTICS,
    NEIGHBOR_OFFSETS,
    OPEN,
    TIE_BREAK,
    _heuristic,
    _pad_occupancy,
    _padded,
    _search,
)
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


# The hand-written binary heap quadnav used before this benchmark measured it (kept
# here only as the baseline): two arrays, keys and voxels, sifted by a moving hole.
@numba.njit(cache=True)
def _heap_push(keys: np.ndarray, nodes: np.ndarray, size: int, key: float, node: int) -> None:
    i = size
    while i > 0:
        up = (i - 1) >> 1
        if keys[up] <= key:
            break
        keys[i] = keys[up]
        nodes[i] = nodes[up]
        i = up
    keys[i] = key
    nodes[i] = node


@numba.njit(cache=True)
def _heap_pop_last_into_root(keys: np.ndarray, nodes: np.ndarray, size: int) -> None:
    key, node = keys[size], nodes[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if keys[child] >= key:
            break
        keys[i] = keys[child]
        nodes[i] = nodes[child]
        i = child
    keys[i] = key
    nodes[i] = node


@numba.njit(cache=True)
def hand_heap_search(
    occupied: np.ndarray, start: int, goal: int, heuristic_weight: float, heuristic_kind: int,
    offsets: np.ndarray, costs: np.ndarray,
) -> tuple[float, int]:
    """quadnav's search with the hand-written heap as its open list: ``(cost, expanded)``."""
    _, ny, nz = occupied.shape
    py, pz = ny + 2, nz + 2
    state = _pad_occupancy(occupied)
    flat = np.empty(offsets.shape[0], dtype=np.int32)
    for k in range(offsets.shape[0]):
        flat[k] = (offsets[k, 0] * py + offsets[k, 1]) * pz + offsets[k, 2]
    s, t = _padded(start, ny, nz), _padded(goal, ny, nz)
    g = np.full(state.shape[0], np.inf)
    gx, gy, gz = t // (py * pz), (t // pz) % py, t % pz
    capacity = 1024
    keys = np.empty(capacity)
    nodes = np.empty(capacity, dtype=np.int32)
    g[s] = 0.0
    keys[0], nodes[0], size = 0.0, s, 1
    expanded = 0
    while size > 0:
        node = nodes[0]
        size -= 1
        _heap_pop_last_into_root(keys, nodes, size)
        if state[node] == CLOSED:
            continue
        state[node] = CLOSED
        expanded += 1
        if node == t:
            break
        x, y, z = node // (py * pz), (node // pz) % py, node % pz
        for k in range(offsets.shape[0]):
            nb = node + flat[k]
            if state[nb] != OPEN:
                continue
            g_new = g[node] + costs[k]
            if g_new < g[nb]:
                g[nb] = g_new
                h = heuristic_weight * _heuristic(
                    x + offsets[k, 0] - gx, y + offsets[k, 1] - gy, z + offsets[k, 2] - gz,
                    heuristic_kind)
                if size == capacity:
                    capacity *= 2
                    keys2 = np.empty(capacity)
                    nodes2 = np.empty(capacity, dtype=np.int32)
                    keys2[:size] = keys[:size]
                    nodes2[:size] = nodes[:size]
                    keys, nodes = keys2, nodes2
                _heap_push(keys, nodes, size, g_new + h - TIE_BREAK * g_new, nb)
                size += 1
    return g[t], expanded


def _time_heaps(occupied: np.ndarray, s: int, t: int, weight: float, kind: int,
                repeats: int) -> dict[bool, tuple[float, tuple[float, int]]]:
    """``{hand_heap: (median s, (cost, expanded))}`` of the two heap searches."""
    goal_padded = _padded(t, *occupied.shape[1:])

    def hand() -> tuple[float, int]:
        return hand_heap_search(occupied, s, t, weight, kind, NEIGHBOR_OFFSETS, _NEIGHBOR_COSTS)

    def tuples() -> tuple[float, int]:  # quadnav's kernel, the heapq open list even for Dijkstra
        _, g, _, expanded = _search(occupied, s, t, weight, kind, NEIGHBOR_OFFSETS,
                                    _NEIGHBOR_COSTS, False)
        return g[goal_padded], expanded

    timed = {}
    for hand_heap, search in ((True, hand), (False, tuples)):
        search()  # compile or load
        timed[hand_heap] = median_time(search, repeats)
    return timed  # type: ignore[return-value]


def compare_open_lists(grid: VoxelGrid, start: tuple[int, int, int],
                       goal: tuple[int, int, int], repeats: int) -> None:
    """Time quadnav's search against the two heaps, and its Dijkstra against dijkstra3d."""
    import dijkstra3d

    occupied = np.ascontiguousarray(grid.occupied)
    s = int(np.ravel_multi_index(start, grid.shape))
    t = int(np.ravel_multi_index(goal, grid.shape))
    print(f"{'search':22s} {'quadnav':>10s} {'hand heap':>10s} {'heapq':>10s} "
          f"{'hand/quadnav':>13s} {'heapq/quadnav':>14s}  same cost and expansions?")
    for name, weight, heuristic, run in (
        ("dijkstra", 0.0, "euclidean", lambda: dijkstra(grid, start, goal)),
        ("astar (octile)", 1.0, "octile", lambda: astar(grid, start, goal)),
        ("astar (euclidean)", 1.0, "euclidean",
         lambda: astar(grid, start, goal, heuristic="euclidean")),
    ):
        t_ours, plan = median_time(run, repeats)
        timed = _time_heaps(occupied, s, t, weight, HEURISTICS[heuristic], repeats)
        same = all(abs(r[0] - plan.cost) < 1e-9  # type: ignore[attr-defined]
                   and r[1] == plan.nodes_expanded  # type: ignore[attr-defined]
                   for _, r in timed.values())
        print(f"{name:22s} {t_ours * 1e3:8.1f}ms {timed[True][0] * 1e3:8.1f}ms "
              f"{timed[False][0] * 1e3:8.1f}ms {timed[True][0] / t_ours:12.2f}x "
              f"{timed[False][0] / t_ours:13.2f}x  {'yes' if same else 'NO'}")
        if weight == 0.0:
            t_dij = t_ours

    field = np.where(grid.occupied, np.inf, 1.0).astype(np.float32)
    t_d3d, _ = median_time(lambda: dijkstra3d.dijkstra(
        field, start, goal, connectivity=26, anisotropy=(1, 1, 1)), repeats)
    t_ctg, _ = median_time(lambda: cost_to_go(grid, goal), repeats)
    t_field, _ = median_time(lambda: dijkstra3d.distance_field(
        field, goal, connectivity=26), repeats)
    print(f"dijkstra3d.dijkstra {t_d3d * 1e3:.1f} ms / quadnav dijkstra {t_dij * 1e3:.1f} ms = "
          f"{t_d3d / t_dij:.2f}x (target >= 1: no slower than the C++ Dijkstra); "
          f"dijkstra3d.distance_field {t_field * 1e3:.1f} ms / quadnav cost_to_go "
          f"{t_ctg * 1e3:.1f} ms = {t_field / t_ctg:.2f}x")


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
    print()
    compare_open_lists(grid, start, goal, repeats)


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
