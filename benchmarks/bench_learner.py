"""Benchmark of the paper's learner: fused fit vs the PyTorch backend, and vs the original.

Runs, with the ``paper`` preset unchanged (docs/design.md, "The learner") on the paper map:

1. the cost of one optimizer step (batch 20) of the fused kernel and of the
   PyTorch backend, on the same training set from the same weights, and the
   cost of one decision (the 27 action values);
2. 100 standard episodes (fused), and the same with ``warmup="original"``,
   the original code's setup whose step count (~364k) the 475 s refers to;
3. N persistent episodes (fused); then both approaches again with the
   ``"no-null"`` preset (the null move dropped; not the paper);
4. the PyTorch backend on the same runs (``--torch-episodes``), same process;
5. the success curves: success over the last 20 episodes and first success,
   for every seed of ``--seeds``.

The original's figures are QUOTED constants from docs/design.md, "Departures"
(measured on a 2-core machine of this kind): 475 s for 100 standard episodes, a median of 44 s
per persistent episode. Ratios against the PyTorch backend are measured here.
Wall times on a shared machine vary; CPU times (``time.process_time``, the
learner is single-threaded) are printed beside them.

Usage::

    .venv/bin/python benchmarks/bench_learner.py                 # seed 0, ~1-3 min
    .venv/bin/python benchmarks/bench_learner.py --seeds 0 1 2 3 # the success check
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import numpy as np
import torch

from quadnav.agents import EpisodeRecord, Fitter, LearnerSettings, QLearner, QNetwork
from quadnav.navigation import NavigationTask
from quadnav.worlds import paper_world

ORIGINAL_STANDARD_S = 475.0      # docs/design.md, "Departures": 100 standard episodes (quoted)
ORIGINAL_PERSISTENT_S = 44.0     # docs/design.md, "Departures": median s per persistent episode
ORIGINAL_STEP_MS = 1.3           # docs/design.md, "Departures": per optimizer step (quoted)


@dataclass(frozen=True)
class Run:
    label: str
    records: list[EpisodeRecord]
    wall_s: float
    cpu_s: float

    @property
    def successes(self) -> list[bool]:
        return [r.reached_goal for r in self.records]

    def line(self) -> str:
        rec = self.records
        steps = sum(r.optimizer_steps for r in rec)
        decisions = sum(r.steps for r in rec)
        fit_s = sum(r.fit_seconds for r in rec)
        act_s = sum(r.seconds - r.fit_seconds for r in rec)
        succ = self.successes
        first = succ.index(True) if any(succ) else None
        return (f"{self.label:<34} episodes {len(rec):3d}  wall {self.wall_s:7.2f} s  "
                f"cpu {self.cpu_s:7.2f} s  per episode {self.wall_s / len(rec):.3f} s "
                f"(median {statistics.median(r.seconds for r in rec):.3f})\n"
                f"{'':34} fit {fit_s:6.2f} s = {100 * fit_s / self.wall_s:4.1f} %  "
                f"({steps} optimizer steps, {sum(r.epochs for r in rec)} epochs, "
                f"{1e6 * fit_s / max(steps, 1):.1f} µs/step)  decisions {act_s:5.2f} s "
                f"({decisions}, {1e6 * act_s / max(decisions, 1):.0f} µs each)\n"
                f"{'':34} successes {sum(succ)}/{len(succ)}, last 20: "
                f"{sum(succ[-20:])}/{min(20, len(succ))}, first success: episode {first}, "
                f"final training set {rec[-1].training_set_size} rows")


def run(task: NavigationTask, settings: LearnerSettings, seed: int, episodes: int,
        label: str) -> Run:
    learner = QLearner(task, settings, seed=seed)
    wall, cpu = time.perf_counter(), time.process_time()
    records = learner.train(episodes)
    return Run(label, records, time.perf_counter() - wall, time.process_time() - cpu)


def curve(run_: Run) -> str:
    s = run_.successes
    blocks = [sum(s[i:i + 5]) / 5 for i in range(0, len(s), 5)]
    return f"  success per 5 episodes ({run_.label}): " + " ".join(f"{b:.1f}" for b in blocks)


def step_costs(task: NavigationTask, seed: int) -> None:
    """Per-step cost of both backends on a real training set, same weights and shuffles."""
    warm = QLearner(task, LearnerSettings.paper(approach="persistent"), seed=seed)
    warm.train(3)
    x, y = warm.training_set.inputs.copy(), warm.training_set.targets.copy()
    print(f"\n[1] cost per optimizer step, batch 20, training set of {len(y)} rows "
          "(from 3 persistent episodes), same initial weights")
    costs = {}
    for backend, epochs in (("fused", 300), ("torch", 20)):
        net = QNetwork(generator=torch.Generator().manual_seed(seed))
        fitter = Fitter(net, np.random.default_rng(seed), backend=backend,  # type: ignore[arg-type]
                        max_epochs=1, loss_tolerance=-1.0, patience=10**9)
        fitter.fit(x, y)  # compile / warm up
        fitter.max_epochs = epochs
        wall, cpu = time.perf_counter(), time.process_time()
        result = fitter.fit(x, y)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        costs[backend] = wall / result.optimizer_steps
        print(f"  {backend:<6} {1e6 * wall / result.optimizer_steps:8.1f} µs/step wall, "
              f"{1e6 * cpu / result.optimizer_steps:8.1f} µs/step cpu "
              f"({result.optimizer_steps} steps)")
    print(f"  fused is {costs['torch'] / costs['fused']:.1f}x faster per step than the torch "
          f"backend and {ORIGINAL_STEP_MS * 1e-3 / costs['fused']:.0f}x than the original's "
          f"{ORIGINAL_STEP_MS} ms (quoted)")
    net = warm.network
    voxel = task.start
    matrix = np.array(warm._cache.matrix(voxel))  # writable copy for torch.from_numpy
    reps = 2000
    t = time.perf_counter()
    for _ in range(reps):
        net.q_numpy(matrix)
    numpy_us = 1e6 * (time.perf_counter() - t) / reps
    t = time.perf_counter()
    with torch.no_grad():
        batch = torch.from_numpy(matrix)
        for _ in range(reps):
            net(batch)
    torch_us = 1e6 * (time.perf_counter() - t) / reps
    t = time.perf_counter()
    with torch.no_grad():
        rows = [torch.from_numpy(matrix[a:a + 1]) for a in range(27)]
        for _ in range(reps // 27):
            for row in rows:
                net(row)
    single_us = 1e6 * (time.perf_counter() - t) / (reps // 27)
    print(f"  27 action values: numpy batched {numpy_us:.1f} µs, torch batched {torch_us:.1f} µs, "
          f"27 single-row torch passes (original) {single_us:.0f} µs; the learner caches them "
          "per voxel for the episode")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--episodes", type=int, default=100, help="standard episodes per run")
    parser.add_argument("--persistent-episodes", type=int, default=100)
    parser.add_argument("--torch-episodes", type=int, default=100,
                        help="standard episodes run again with backend='torch' (first seed)")
    parser.add_argument("--torch-persistent-episodes", type=int, default=3)
    args = parser.parse_args()
    paper = LearnerSettings.paper()
    task = paper.make_task(paper_world())
    torch.set_num_threads(1)
    print(f"quadnav learner benchmark, paper preset, paper map, torch {torch.__version__}, "
          f"{torch.get_num_threads()} torch thread(s)")
    # compile/load the kernel before timing anything
    QLearner(task, LearnerSettings.paper(max_epochs=2, max_steps=5)).run_episode()
    step_costs(task, args.seeds[0])

    runs: dict[str, list[Run]] = {key: [] for key in (
        "standard", "original", "persistent", "standard-nn", "persistent-nn")}
    for seed in args.seeds:
        print(f"\n[2-3] seed {seed}")
        std = run(task, paper, seed, args.episodes, f"standard (paper) seed {seed}")
        orig = run(task, LearnerSettings.paper(warmup="original"), seed, args.episodes,
                   f"standard warmup=original seed {seed}")
        per = run(task, LearnerSettings.paper(approach="persistent"), seed,
                  args.persistent_episodes, f"persistent (paper) seed {seed}")
        std_nn = run(task, LearnerSettings.preset("no-null"), seed, args.episodes,
                     f"standard no-null seed {seed}")
        per_nn = run(task, LearnerSettings.preset("no-null", approach="persistent"), seed,
                     args.persistent_episodes, f"persistent no-null seed {seed}")
        for key, r in (("standard", std), ("original", orig), ("persistent", per),
                       ("standard-nn", std_nn), ("persistent-nn", per_nn)):
            runs[key].append(r)
            print(r.line())
            print(curve(r))
        print(f"  vs the original (quoted): standard {ORIGINAL_STANDARD_S / std.wall_s:.0f}x "
              f"(paper preset), {ORIGINAL_STANDARD_S / orig.wall_s:.0f}x (warmup=original, the "
              f"original's own setup); persistent per episode "
              f"{ORIGINAL_PERSISTENT_S / statistics.median(r.seconds for r in per.records):.0f}x "
              f"(median {ORIGINAL_PERSISTENT_S} s quoted)")

    seed = args.seeds[0]
    if args.torch_episodes:
        print(f"\n[4] PyTorch backend, same process, seed {seed}")
        for key, settings, episodes in (
                ("standard", LearnerSettings.paper(backend="torch"), args.torch_episodes),
                ("persistent", LearnerSettings.paper(approach="persistent", backend="torch"),
                 args.torch_persistent_episodes)):
            if not episodes:
                continue
            slow = run(task, settings, seed, episodes, f"{key} backend=torch seed {seed}")
            fast = runs[key][0]
            print(slow.line())
            n = min(episodes, len(fast.records))
            t_fast = sum(r.seconds for r in fast.records[:n])
            t_slow = sum(r.seconds for r in slow.records[:n])
            s_fast = sum(r.optimizer_steps for r in fast.records[:n])
            s_slow = sum(r.optimizer_steps for r in slow.records[:n])
            print(f"  first {n} episodes: fused {t_fast:.2f} s vs torch {t_slow:.2f} s = "
                  f"{t_slow / t_fast:.1f}x; per optimizer step "
                  f"{(t_slow / s_slow) / (t_fast / s_fast):.1f}x (trajectories differ after a "
                  f"few episodes: float32 rounding differs)")

    print("\n[5] success over the last 20 episodes (the paper claims >= 80 % for both)")
    for key, label in (("standard", "standard, paper preset"),
                       ("original", "standard, warmup=original"),
                       ("persistent", "persistent, paper preset"),
                       ("standard-nn", "standard, preset no-null"),
                       ("persistent-nn", "persistent, preset no-null")):
        cells = []
        for r in runs[key]:
            s = r.successes
            first = s.index(True) if any(s) else None
            cells.append(f"seed {r.label.split()[-1]}: {100 * sum(s[-20:]) / 20:.0f} % "
                         f"(first {first})")
        print(f"  {label:<28} " + "; ".join(cells))


if __name__ == "__main__":
    main()
