"""Tune the generalist's decision rule on validation worlds (docs/design.md, the decision rule).

The validation worlds are suites ``FAMILY:SIZE:N:SEED`` with ``SEED`` (default
5000) disjoint from the training pool (``generate_worlds(2000, seed=0)``) and from
the evaluation suites (``FAMILY:SIZE:N:1000``). For every setting of the grid, one
greedy episode per world (success within the benchmark's budget
``max(500, 10 × optimal steps)``), and per family and size the strict success, mean
cost ÷ optimum of the successes and collisions per episode.

    python benchmarks/tune_generalist_decision.py --mu 0 0.5 1 2 4 --known-free 0 1

``--agent DIR`` evaluates other weights (a fine-tuned run, say) on the same worlds;
``--mu 0 --known-free 0`` is the reactive rule (no plan); ``--edge-inference 0 1``
compares the known-free rule without and with edge inference; ``--onset 0 0.2``
the view gain in full from the start and with its onset.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from quadnav.agents.generalist import EvaluationResult, load_generalist
from quadnav.agents.generalist.planning import MAX_PENALTY_RADIUS, MAX_UNKNOWN_PENALTY
from quadnav.bench.problem import step_budget
from quadnav.envs.pool import WorldPool
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import FAMILIES
from quadnav.worldgen.families import world_suite

_COUNTS = {"paper": 20, "medium": 12, "12x10x6": 6, "large": 3}
"""Worlds per family and size (``--count SIZE=N`` changes one)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mu", type=float, nargs="+", default=[0.0, 1.0])
    parser.add_argument("--known-free", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--edge-inference", type=int, nargs="+", default=[1], choices=[0, 1],
                        help="1: unknown edge diagonals with four known-free faces count as "
                             "known free")
    parser.add_argument("--lam", type=float, nargs="+", default=[2.0])
    parser.add_argument("--nu", type=float, nargs="+", default=[0.0],
                        help="weights of the view gain (exploration.view_gains)")
    parser.add_argument("--onset", type=float, nargs="+", default=[0.2],
                        help="the view gain's onsets (0: the gain in full from the start)")
    parser.add_argument("--certified", type=int, nargs="+", default=[1], choices=[0, 1],
                        help="1: a robot with a known-free route as short as the optimistic "
                             "one takes it")
    parser.add_argument("--penalty", type=float, nargs="+", default=[0.0],
                        help="ρ: an unknown voxel near a voxel known occupied (--radius) "
                             "costs ρ more to enter")
    parser.add_argument("--radius", type=int, nargs="+", default=[3],
                        help="the penalty's reach: a voxel known occupied at most this many "
                             "voxels away along an axis (1: sharing a face)")
    parser.add_argument("--seed", type=int, default=5000)
    parser.add_argument("--sizes", nargs="+", default=list(_COUNTS))
    parser.add_argument("--families", nargs="+", default=sorted(FAMILIES))
    parser.add_argument("--agent", default="default", help="weights: default, a file or a run")
    parser.add_argument("--count", nargs="+", default=[], metavar="SIZE=N",
                        help="worlds per family at SIZE (defaults: paper=20 medium=12 "
                             "12x10x6=6 large=3)")
    args = parser.parse_args()
    counts = dict(_COUNTS)
    for item in args.count:
        size, _, n = item.partition("=")
        if size not in counts or not n.isdigit() or int(n) < 1:
            parser.error(f"--count takes SIZE=N with SIZE in {list(counts)}, got {item!r}")
        counts[size] = int(n)
    if any(not onset >= 0 for onset in args.onset):
        parser.error(f"--onset takes numbers >= 0, got {args.onset}")
    if any(not 0 <= rho <= MAX_UNKNOWN_PENALTY for rho in args.penalty):
        parser.error(f"--penalty takes numbers in [0, {MAX_UNKNOWN_PENALTY:g}], "
                     f"got {args.penalty}")
    if any(not 1 <= radius <= MAX_PENALTY_RADIUS for radius in args.radius):
        parser.error(f"--radius takes integers in [1, {MAX_PENALTY_RADIUS}], got {args.radius}")
    if args.seed in (0, 1000):
        parser.error("validation seeds must differ from the training and evaluation seeds")
    agent = load_generalist(args.agent)
    pools = {}
    for family, size in itertools.product(args.families, args.sizes):
        worlds = world_suite(counts[size], family=family, size=size, seed=args.seed)
        pool = WorldPool.from_worlds(worlds)
        plans = [astar(VoxelGrid(pool.occupancy(w), np.zeros(3), 1.0),
                       tuple(pool.arrays.start[w]), tuple(pool.arrays.goal[w]))
                 for w in range(len(pool))]
        optimal = np.array([p.cost for p in plans])
        budget = np.array([step_budget(p.num_steps) for p in plans])
        pools[family, size] = (pool, optimal, budget)
    for mu, free, lam, nu, infer, onset, certified, rho, radius in itertools.product(
            args.mu, args.known_free, args.lam, args.nu, args.edge_inference, args.onset,
            args.certified, args.penalty, args.radius):
        agent.settings.update(plan_weight=mu, known_free_moves=bool(free), revisit_penalty=lam,
                              gain_weight=nu, edge_inference=bool(infer), gain_onset=onset,
                              certified_route=bool(certified), unknown_penalty=rho,
                              penalty_radius=radius)
        tic = time.perf_counter()
        strict_all, ratio_all = [], []
        for (family, size), (pool, optimal, budget) in pools.items():
            r = agent.evaluate(pool, max_steps=int(budget.max()))
            in_time = r.reached & (r.steps <= budget)
            r = EvaluationResult(in_time, r.collisions, r.steps, r.cost)
            strict = r.reached & (r.collisions == 0)
            ratio = r.cost[r.reached] / optimal[r.reached]
            strict_all.append(strict.mean())
            ratio_all.append(ratio.mean() if ratio.size else np.nan)
            print(f"mu={mu:g} free={free} lam={lam:g} nu={nu:g} edge={infer} onset={onset:g} "
                  f"certified={certified} rho={rho:g} reach={radius} {family:8s} {size:8s} "
                  f"strict {100 * strict.mean():5.1f} %  ratio {ratio_all[-1]:.3f}  "
                  f"coll/ep {r.collisions.mean():.2f}", flush=True)
        print(f"== mu={mu:g} free={free} lam={lam:g} nu={nu:g} edge={infer} onset={onset:g} "
              f"certified={certified} rho={rho:g} reach={radius}: "
              f"mean strict "
              f"{100 * np.mean(strict_all):.1f} %, min {100 * np.min(strict_all):.1f} %, "
              f"mean ratio {np.nanmean(ratio_all):.3f} ({time.perf_counter() - tic:.0f} s)",
              flush=True)


if __name__ == "__main__":
    main()
