"""Paired validation of the generalist's decision rule: the shipped rule against variants
of its settings, on the same validation worlds, world by world.

The worlds are suites ``FAMILY:SIZE:N:SEED`` of every family, with ``SEED`` disjoint
from the training pool (0) and the evaluation suites (1000). Each rule flies one
greedy episode per world (batched, :meth:`GeneralistAgent.evaluate`); an episode
counts as a strict success when it reaches the goal within the benchmark's budget
``max(500, 10 × optimal steps)`` without a collision. Per variant it prints the
strict success of the variant and of the shipped rule, and the geometric mean of
the variant's path length ÷ the shipped rule's over the worlds both reach, overall
and per family (``docs/design.md``, the decision rule):

    python benchmarks/paired_validation.py --seed 5000 '{"plan_weight": 2.0}'
    python benchmarks/paired_validation.py --seed 7000 --count large=5 \\
        '{"gain_weight": 0.0}' '{"unknown_penalty": 0.0}'
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time

import numpy as np

from quadnav.agents.generalist import load_generalist
from quadnav.agents.generalist.agent import DECISION_DEFAULTS, check_decision_settings
from quadnav.bench.problem import step_budget
from quadnav.envs.pool import WorldPool
from quadnav.errors import QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import FAMILIES
from quadnav.worldgen.families import world_suite

COUNTS = {"paper": 60, "medium": 30, "12x10x6": 15, "large": 0}
"""Worlds per family and size (``--count SIZE=N`` changes one)."""


def _variant(text: str) -> dict[str, object]:
    try:
        changes = json.loads(text)
    except json.JSONDecodeError:
        raise argparse.ArgumentTypeError(f"a variant is a JSON object of settings, "
                                         f"got {text!r}") from None
    if not isinstance(changes, dict) or not changes:
        raise argparse.ArgumentTypeError(f"a variant is a non-empty JSON object, got {text!r}")
    unknown = sorted(set(changes) - set(DECISION_DEFAULTS))
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown decision settings {unknown}; expected "
                                         f"some of {sorted(DECISION_DEFAULTS)}")
    try:
        check_decision_settings(changes, "variant")
    except QuadnavError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return changes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+", type=_variant, metavar="JSON",
                        help="settings changed against the shipped rule, e.g. "
                             "'{\"plan_weight\": 2.0}'")
    parser.add_argument("--seed", type=int, default=5000)
    parser.add_argument("--count", action="append", default=[], metavar="SIZE=N",
                        help="worlds per family at SIZE, once per size changed (defaults: "
                             "paper=60 medium=30 12x10x6=15 large=0)")
    parser.add_argument("--agent", default="default", help="weights: default, a file or a run")
    args = parser.parse_args()
    if args.seed in (0, 1000) or args.seed < 0:
        parser.error(f"--seed must be >= 0 and differ from the training (0) and evaluation "
                     f"(1000) seeds, got {args.seed}")
    counts = dict(COUNTS)
    for item in args.count:
        size, _, n = item.partition("=")
        if size not in counts or not n.isdigit():
            parser.error(f"--count takes SIZE=N with SIZE in {list(counts)}, got {item!r}")
        counts[size] = int(n)

    try:
        agent = load_generalist(args.agent)
    except QuadnavError as error:  # a missing or bad weights file
        parser.error(str(error))
    shipped = dict(agent.settings)
    suites = {}
    for family, size in itertools.product(sorted(FAMILIES), counts):
        if counts[size] == 0:
            continue
        pool = WorldPool.from_worlds(world_suite(counts[size], family=family, size=size,
                                                 seed=args.seed))
        plans = [astar(VoxelGrid(pool.occupancy(w), np.zeros(3), 1.0),
                       tuple(pool.arrays.start[w]), tuple(pool.arrays.goal[w]))
                 for w in range(len(pool))]
        budget = np.array([step_budget(p.num_steps) for p in plans])
        suites[family, size] = (pool, budget)

    def fly(changes: dict[str, object]) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
        agent.settings.clear()
        agent.settings.update(shipped)
        agent.settings.update(changes)
        out = {}
        for key, (pool, budget) in suites.items():
            r = agent.evaluate(pool, max_steps=int(budget.max()))
            out[key] = (r.reached & (r.steps <= budget) & (r.collisions == 0), r.cost)
        return out

    tic = time.perf_counter()
    reference = fly({})
    worlds = sum(len(pool) for pool, _ in suites.values())
    print(f"{worlds} worlds (base seed {args.seed}); the shipped rule took "
          f"{time.perf_counter() - tic:.0f} s")
    for changes in args.variants:
        result = fly(changes)
        per_family: dict[str, list[float]] = {}
        strict = [0, 0]
        logs: list[float] = []
        for key, (ok, cost) in result.items():
            ref_ok, ref_cost = reference[key]
            both = ok & ref_ok
            strict[0] += int(ok.sum())
            strict[1] += int(ref_ok.sum())
            ratios = list(np.log(cost[both] / ref_cost[both]))
            per_family.setdefault(key[0], []).extend(ratios)
            logs += ratios
        paths = math.exp(float(np.mean(logs))) if logs else float("nan")
        print(f"== {json.dumps(changes)}: strict success {100 * strict[0] / worlds:.1f} % "
              f"against {100 * strict[1] / worlds:.1f} % shipped; paths ×{paths:.4f} of the "
              f"shipped rule's over the {len(logs)} worlds both reach")
        print("   " + "  ".join(f"{f} ×{math.exp(float(np.mean(v))):.3f}"
                                for f, v in sorted(per_family.items()) if v), flush=True)


if __name__ == "__main__":
    main()
