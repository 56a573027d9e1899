"""Why the generalist's failed bench episodes failed: looping, or still exploring?

For every row of ``quadnav bench … --methods generalist`` results that did not reach
the goal, the episode is flown again (the same greedy decisions, so the same path,
which is checked against the row's step count) and this prints the share of its
path's voxels that are distinct, and, when the robot ended before a sheet it had to
pass (a layer across x, y or z at least 80 % occupied between it and the goal: a
floor's slab, a wall), how many free voxels the sheet's layer nearest the robot
has (its opening), the share of the layer its rays had seen, how fast (voxels a
step since the first of them) and how many voxels of the opening.

    python benchmarks/generalist_failures.py runs/bench-generalist-v2/floors [DIR …]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from quadnav.agents.generalist import GeneralistAgent, load_generalist
from quadnav.agents.generalist.planning import BeliefPlan
from quadnav.bench.runner import world_file
from quadnav.envs.belief import UNKNOWN
from quadnav.envs.multiworld import _Robots
from quadnav.envs.pool import WorldPool
from quadnav.errors import QuadnavError
from quadnav.worlds import World

_AXES = "xyz"


def _sheet_between(occupied: np.ndarray, first_seen: np.ndarray, robot: np.ndarray,
                   goal: np.ndarray, steps: int) -> str:
    """The nearest sheet (a layer across an axis at least 80 % occupied: a slab, a wall)
    between the robot and its goal: its opening, how much of it the rays had seen, and
    how fast (voxels a step since its first was seen; ``first_seen``: the step each voxel
    became known, −1 never)."""
    best: tuple[int, int, int] | None = None
    for axis in range(3):
        r, g = int(robot[axis]), int(goal[axis])
        step = 1 if g > r else -1
        for k in range(r + step, g, step):
            layer = np.take(occupied, k, axis=axis)
            if layer.mean() >= 0.8:
                if best is None or abs(k - r) < best[0]:
                    best = (abs(k - r), axis, k)
                break
    if best is None:
        return ""
    _, axis, k = best
    when = np.take(first_seen, k, axis=axis)
    seen = when >= 0
    opening = ~np.take(occupied, k, axis=axis)
    rate = (f" at {seen.sum() / max(1, steps - when[seen].min()):.1f} voxels a step"
            if seen.any() else "")
    return (f"; before the sheet at {_AXES[axis]} = {k}: opening {int(opening.sum())} of "
            f"{opening.size} voxels, {100 * seen.mean():.0f} % of the sheet seen{rate}, "
            f"{int((opening & seen).sum())} voxels of the opening")


def explain(run: Path, agent: GeneralistAgent) -> None:
    results = run / "results.csv"
    for row in csv.DictReader(results.open()):
        if row["method"] != "generalist" or row["success"] == "1":
            continue
        if row["failure"] == "no path":  # the robot proved the goal unreachable: no sweep
            print(f"{row['world']:26s} {int(row['steps']):5d} steps, goal proved unreachable",
                  flush=True)
            continue
        world = World.from_file(world_file(run, row["world"]))
        pool = WorldPool.from_worlds([world])
        occupied = pool.occupancy(0)
        budget = int(row["max_steps"])
        robots = _Robots(pool, 1, "stay", budget, 20, 100.0)
        plan = BeliefPlan(1, 20)
        robots.reset(0, np.random.default_rng(0), {"world": 0})
        path = [tuple(robots.state.pos[0])]
        first_seen = np.full(occupied.shape, -1)  # the step each voxel became known
        for step in range(budget + 1):
            known = robots.state.belief[0, :occupied.size].reshape(occupied.shape) & 3
            first_seen[(known != UNKNOWN) & (first_seen < 0)] = step
            if step == budget:
                break
            robots.step(agent.decide(robots, plan))
            path.append(tuple(robots.state.pos[0]))
        if len(path) - 1 != int(row["steps"]):
            raise SystemExit(f"{row['world']}: {len(path) - 1} steps flown again, the row "
                             f"says {row['steps']} (another agent or resolution?)")
        line = (f"{row['world']:26s} {budget:5d} steps, "
                f"{100 * len(set(path)) / len(path):3.0f} % of the voxels distinct")
        line += _sheet_between(occupied, first_seen, robots.state.pos[0], pool.arrays.goal[0],
                               budget)
        print(line, flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="quadnav bench output folders")
    parser.add_argument("--agent", default="default", help="the weights the bench used")
    args = parser.parse_args()
    for run in args.runs:
        if not (run / "results.csv").is_file():
            parser.error(f"{str(run)!r} has no results.csv (expected a quadnav bench folder)")
    try:
        agent = load_generalist(args.agent)
    except QuadnavError as error:
        parser.error(str(error))
    for run in args.runs:
        explain(run, agent)


if __name__ == "__main__":
    main()
