"""Benchmark: the cost of checkpointing the whole training state after every episode.

Trains the paper's learner (standard with the original code's warm-up rows, and
persistent, 100 episodes each on the paper map) and times, after every episode,
what a resumable run adds: writing ``training_state.pt`` atomically. Reports that
time as a share of the training loop's (target: under 5 %).

Run: ``python benchmarks/bench_resume.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from quadnav.agents import LearnerSettings, QLearner
from quadnav.agents.training_state import save_training_state
from quadnav.worlds import paper_world

TARGET_SHARE = 0.05


def main() -> None:
    for approach, preset in (("standard", "original-code"), ("persistent", "paper")):
        settings = LearnerSettings.preset(preset, approach=approach)
        learner = QLearner(settings.make_task(paper_world()), settings, seed=0)
        saving = 0.0
        with tempfile.TemporaryDirectory() as tmp:
            target = Path(tmp) / "training_state.pt"

            def save(_record: object, target: Path = target, learner: QLearner = learner) -> None:
                nonlocal saving
                began = time.perf_counter()
                save_training_state(learner, target)
                saving += time.perf_counter() - began

            began = time.perf_counter()
            learner.train(callback=save)
            total = time.perf_counter() - began
            size_kb = target.stat().st_size / 1024
        loop = total - saving
        share = saving / loop
        print(f"{approach:<10} {preset:<13} loop {loop:6.2f} s, state writes {saving:5.2f} s "
              f"({100 * share:4.1f} % of the loop; last state {size_kb:.0f} KiB)  "
              f"target < {100 * TARGET_SHARE:.0f} %: {'met' if share < TARGET_SHARE else 'MISSED'}")


if __name__ == "__main__":
    main()
