"""SB3 baselines on the paper map: greedy success vs training steps, per seed, and wall time.

    .venv/bin/python benchmarks/bench_sb3_papermap.py --steps 100000 --every 10000
    .venv/bin/python benchmarks/bench_sb3_papermap.py --algos ppo --defaults   # SB3's defaults

Each algorithm of ``--algos`` trains with :func:`quadnav.agents.baselines.train_sb3_baseline`
and the shipped settings (``--defaults``: SB3's own) on its id (PPO and DQN on
``quadnav/PaperMap-v0``, MaskablePPO on ``quadnav/PaperMapPersistent-v0``), once per
seed; every ``--every`` steps a callback flies one greedy episode
(:func:`~quadnav.agents.baselines.greedy_episode`; start, goal and moves are
deterministic, so one episode is the policy's whole record). Prints one line per
checkpoint (``Y`` reached, ``.`` not, then the moves made) and a summary table
with the training wall time (the greedy episodes excluded); ``--out`` writes the
rows as JSON. Runs one training process: torch is held to one thread.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import BaseCallback

from quadnav.agents.baselines import (
    DQNSettings,
    PPOSettings,
    default_settings,
    greedy_episode,
    train_sb3_baseline,
)

ENV_OF = {"ppo": "quadnav/PaperMap-v0", "dqn": "quadnav/PaperMap-v0",
          "maskable-ppo": "quadnav/PaperMapPersistent-v0"}


@dataclass(frozen=True)
class Row:
    """One training run: its checkpoints and what they cost."""

    algo: str
    env_id: str
    settings: str
    seed: int
    checkpoints: list[tuple[int, bool, int]]
    """(env steps, goal reached greedily, moves made) at each checkpoint."""
    train_wall_s: float

    @property
    def first_success(self) -> int | None:
        return next((n for n, reached, _ in self.checkpoints if reached), None)


class GreedyCheckpoints(BaseCallback):
    """Flies one greedy episode every ``every`` env steps; keeps their time apart."""

    def __init__(self, env_id: str, settings: Any, every: int) -> None:
        super().__init__()
        self.env_id, self.settings, self.every = env_id, settings, every
        self.next = every
        self.rows: list[tuple[int, bool, int]] = []
        self.eval_s = 0.0

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            self.next += self.every
            begin = time.perf_counter()
            episode = greedy_episode(self.model, self.env_id, self.settings)
            self.eval_s += time.perf_counter() - begin
            self.rows.append((self.num_timesteps, episode.reached, episode.steps))
        return True


def run(algo: str, seed: int, steps: int, every: int, defaults: bool) -> Row:
    env_id = ENV_OF[algo]
    if defaults:
        settings: Any = (DQNSettings if algo == "dqn" else PPOSettings).sb3_defaults()
    else:
        settings = default_settings(algo)
    callback = GreedyCheckpoints(env_id, settings, every)
    begin = time.perf_counter()
    train_sb3_baseline(env_id, algo, steps, seed, settings=settings, callback=callback)
    wall = time.perf_counter() - begin - callback.eval_s
    return Row(algo, env_id, "sb3-defaults" if defaults else "shipped", seed,
               callback.rows, round(wall, 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", nargs="+", default=["ppo", "dqn", "maskable-ppo"],
                        choices=sorted(ENV_OF))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--every", type=int, default=10_000)
    parser.add_argument("--defaults", action="store_true", help="SB3's default settings")
    parser.add_argument("--out", default=None, help="write the rows to this JSON file")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = []
    for algo in args.algos:
        for seed in args.seeds:
            row = run(algo, seed, args.steps, args.every, args.defaults)
            marks = " ".join(f"{n // 1000}k:{'Y' if ok else '.'}{moves}"
                             for n, ok, moves in row.checkpoints)
            print(f"{algo} seed {seed} ({row.settings}, {row.train_wall_s} s): {marks}", flush=True)
            rows.append(row)
    print("\n| algo | id | settings | seed | first greedy success | reached at the end "
          "| train wall time |\n|---|---|---|---|---|---|---|")
    for row in rows:
        first = "never" if row.first_success is None else f"{row.first_success:,} steps"
        end = row.checkpoints[-1] if row.checkpoints else (0, False, 0)
        print(f"| {row.algo} | `{row.env_id}` | {row.settings} | {row.seed} | {first} "
              f"| {'yes' if end[1] else 'no'} ({end[2]} moves, {end[0]:,} steps) "
              f"| {row.train_wall_s} s |")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps([asdict(r) for r in rows], indent=2) + "\n")


if __name__ == "__main__":
    main()
