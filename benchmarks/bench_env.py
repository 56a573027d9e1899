"""Benchmark: env steps per second of quadnav's Gymnasium envs against Gymnasium's own.

In one process, with random actions drawn beforehand and resets counted in the
loop: the single env (:class:`QuadnavEnv` on the paper map, raw and through
``gymnasium.make``'s wrappers) against ``FrozenLake-v1`` and ``CartPole-v1``
and against stepping a :class:`NavigationEpisode` directly (the rules, no
observation); the batched env (:class:`QuadnavVectorEnv`) against Gymnasium's
vectorised ``CartPole-v1`` and against raw :meth:`EpisodeBatch.step`; and the cost of a reset on a
fresh random world of each size. Each figure is the median of ``--repeats``
runs after a warm-up run. Targets: single ≥ 50k steps/s, batched ≥ 1M steps/s.

Run: ``python benchmarks/bench_env.py [--steps 200000] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np

from quadnav.envs import QuadnavEnv, QuadnavVectorEnv
from quadnav.navigation import EpisodeBatch, NavigationEpisode, NavigationTask
from quadnav.worlds import paper_world

SINGLE_TARGET = 50_000
BATCHED_TARGET = 1_000_000


def median_rate(run: Callable[[], int], repeats: int) -> float:
    """Median steps/s of ``run`` (which returns its step count) after one warm-up run."""
    run()
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        steps = run()
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates)


def single_loop(env: Any, actions: list[int]) -> Callable[[], int]:
    """A loop of ``len(actions)`` steps that resets whenever an episode ends."""

    def run() -> int:
        env.reset(seed=0)
        step, reset = env.step, env.reset
        for action in actions:
            _, _, terminated, truncated, _ = step(action)
            if terminated or truncated:
                reset()
        return len(actions)

    return run


def task_loop(task: NavigationTask, actions: list[int]) -> Callable[[], int]:
    """The same walk under the rules alone: :class:`NavigationEpisode`, no observation."""

    def run() -> int:
        episode = NavigationEpisode(task)
        for action in actions:
            if episode.step(action).terminated or episode.done:
                episode = NavigationEpisode(task)
        return len(actions)

    return run


def vector_loop(envs: Any, actions: np.ndarray) -> Callable[[], int]:
    """``len(actions)`` batched steps (autoreset inside the vector env)."""

    def run() -> int:
        envs.reset(seed=0)
        for batch in actions:
            envs.step(batch)
        return int(actions.size)

    return run


def report(label: str, rate: float, reference: float | None = None, target: float = 0.0) -> None:
    ratio = f"  ×{rate / reference:6.2f} vs peer" if reference else ""
    verdict = f"  (target {target:,.0f}: {'met' if rate >= target else 'MISSED'})" if target else ""
    print(f"  {label:<46} {rate:>13,.0f} steps/s{ratio}{verdict}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000, help="single-env steps per run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--num-envs", type=int, nargs="+", default=[256, 4096, 32768])
    args = parser.parse_args()
    rng = np.random.default_rng(0)

    print(f"single env, {args.steps:,} random actions, median of {args.repeats}")
    nav = [int(a) for a in rng.integers(0, 27, args.steps)]
    ours = median_rate(single_loop(QuadnavEnv(), nav), args.repeats)
    wrapped = median_rate(single_loop(gymnasium.make("quadnav/PaperMap-v0"), nav), args.repeats)
    lake_actions = [int(a) for a in rng.integers(0, 4, args.steps)]
    lake = median_rate(
        single_loop(gymnasium.make("FrozenLake-v1").unwrapped, lake_actions), args.repeats
    )
    pole_actions = [int(a) for a in rng.integers(0, 2, args.steps)]
    pole = median_rate(
        single_loop(gymnasium.make("CartPole-v1").unwrapped, pole_actions), args.repeats
    )
    task = NavigationTask.from_world(paper_world())
    short = nav[: max(args.steps // 10, 1)]
    by_hand = median_rate(task_loop(task, short), args.repeats)
    report("QuadnavEnv (paper map, unwrapped)", ours, target=SINGLE_TARGET)
    report("quadnav/PaperMap-v0 via gymnasium.make", wrapped)
    report("peer FrozenLake-v1 (unwrapped)", lake)
    report("peer CartPole-v1 (unwrapped)", pole)
    report("NavigationEpisode.step (rules, no observation)", by_hand)
    print(f"  ratios: QuadnavEnv ÷ FrozenLake {ours / lake:.2f}, ÷ CartPole {ours / pole:.2f}, "
          f"÷ NavigationEpisode.step {ours / by_hand:.2f}")

    print("\nbatched env, paper map, random actions, autoreset")
    for num_envs in args.num_envs:
        rounds = max(20, 2_000_000 // num_envs)
        acts = rng.integers(0, 27, (rounds, num_envs))
        ours_b = median_rate(vector_loop(QuadnavVectorEnv(num_envs), acts), args.repeats)
        poles = gymnasium.make_vec("CartPole-v1", num_envs=num_envs,
                                   vectorization_mode="vector_entry_point")
        pole_b = median_rate(
            vector_loop(poles, rng.integers(0, 2, (rounds, num_envs))), args.repeats
        )
        task.table.fill_all()
        robots = EpisodeBatch(task.table, num_envs, 500, task.table.start)

        def raw(robots: EpisodeBatch = robots, acts: np.ndarray = acts) -> int:
            for batch in acts:
                robots.step(batch)
                robots.restart(robots.terminated | robots.truncated)
            return int(acts.size)

        raw_b = median_rate(raw, args.repeats)
        report(f"QuadnavVectorEnv num_envs={num_envs}", ours_b, pole_b, BATCHED_TARGET)
        report(f"peer CartPoleVectorEnv num_envs={num_envs}", pole_b)
        report(f"EpisodeBatch.step num_envs={num_envs} (rules, no obs)", raw_b)

    print("\nreset on a fresh random world (generation + voxels + rays), median of 5")
    for size, env_id in (("paper", "quadnav/RandomBlocks-v0"),
                         ("medium", "quadnav/RandomBlocksMedium-v0"),
                         ("large", "quadnav/RandomBlocksLarge-v0")):
        env = gymnasium.make(env_id).unwrapped
        env.reset(seed=0)
        times = []
        for seed in range(1, 6):
            start = time.perf_counter()
            env.reset(seed=seed)
            times.append(time.perf_counter() - start)
        print(f"  {size:<7} {env.task.grid.shape!s:<14} {statistics.median(times) * 1e3:8.1f} ms")


if __name__ == "__main__":
    main()
