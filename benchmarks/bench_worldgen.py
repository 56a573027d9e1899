"""Benchmark: world generation time per family and size, and how hard the worlds are.

For each family of :data:`quadnav.worldgen.FAMILIES` and each size, over
``--seeds`` seeds (a third as many for ``large``): the mean time to generate
one checked world, the block count, the share of worlds where a greedy walk
(always to the free neighbour nearest the goal) ends in a local minimum, and
the A* path length over the straight-line distance. The paper's random
pillars (family ``random``) are the peer: the other families should trap the
greedy walk far more often.

Run: ``python benchmarks/bench_worldgen.py [--seeds 30] [--sizes paper,medium,large]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import FAMILIES, generate_world
from quadnav.worldgen.measures import greedy_is_stuck
from quadnav.worlds import World


def detour(world: World) -> float:
    """A* path length (m) over the straight line from start to goal."""
    grid = VoxelGrid.from_world(world)
    start, goal = world.endpoints()
    plan = astar(grid, grid.point_to_index(start), grid.point_to_index(goal),
                 start_point=start, goal_point=goal)
    return plan.cost_m / math.dist(start, goal)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=30, help="worlds per family and size")
    parser.add_argument("--sizes", default="paper,medium,large", help="comma-separated sizes")
    args = parser.parse_args()

    generate_world("walls", "paper", 0)  # numba's first call, not a world's cost
    print("| family | size | ms / world | blocks | greedy stuck | A* ÷ straight line "
          "(mean, worst) |")
    print("|---|---|---|---|---|---|")
    stuck_random: dict[str, float] = {}
    for family in FAMILIES:
        for size in args.sizes.split(","):
            count = max(1, args.seeds // 3) if size == "large" else args.seeds
            start = time.perf_counter()
            worlds = [generate_world(family, size, seed) for seed in range(count)]
            ms = (time.perf_counter() - start) / count * 1e3
            stuck = float(np.mean([greedy_is_stuck(w) for w in worlds]))
            ratios = [detour(w) for w in worlds]
            blocks = [len(w.blocks) for w in worlds]
            if family == "random":
                stuck_random[size] = stuck
            versus = "" if family == "random" else (
                f" ({stuck / stuck_random[size]:.1f}× random's)" if stuck_random.get(size) else "")
            print(f"| {family} | {size} | {ms:.0f} | {min(blocks)}–{max(blocks)} | "
                  f"{stuck:.0%}{versus} | {np.mean(ratios):.2f}, {np.max(ratios):.2f} |")


if __name__ == "__main__":
    main()
