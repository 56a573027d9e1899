"""Benchmark: ``quadnav train`` as a user waits for it, the whole process, against the original.

Runs ``quadnav train --approach standard --world fixed --preset original-code``
(100 episodes, the original code's standard setup) in a fresh process per
repeat, timed from launch to exit (imports, training, figures, writing the run
folder), and reports the ratio to the original script's 475 s (quoted in
docs/design.md, "Departures": measured on this 2-core machine). Also reports the
process's own split: import time and training-loop time (from ``episodes.csv``).
Target: >= 50x the original end to end (<= 9.5 s).

Run: ``python benchmarks/bench_train_cli.py [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ORIGINAL_S = 475.0
TARGET_RATIO = 50.0


def one_run(out: Path) -> tuple[float, float]:
    """Wall time of one ``quadnav train`` process and the sum of its episode times."""
    command = [sys.executable, "-m", "quadnav.cli", "train", "--approach", "standard",
               "--world", "fixed", "--preset", "original-code", "--no-progress",
               "--output-dir", str(out)]
    began = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - began
    episodes = next(out.glob("*/episodes.csv"))
    with episodes.open() as handle:
        loop = sum(float(row["seconds"]) for row in csv.DictReader(handle))
    return wall, loop


def import_time() -> float:
    """Seconds to import what ``quadnav train`` needs before its first episode."""
    code = ("import time; t = time.perf_counter(); import quadnav.cli, quadnav.agents.learner, "
            "quadnav.experiments.runs; print(time.perf_counter() - t)")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True)
    return float(out.stdout.strip())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    walls, loops = [], []
    with tempfile.TemporaryDirectory() as tmp:
        one_run(Path(tmp) / "warm-up")  # numba's cache and the OS file cache
        for r in range(args.repeats):
            wall, loop = one_run(Path(tmp) / f"run{r}")
            walls.append(wall)
            loops.append(loop)
    imports = statistics.median(import_time() for _ in range(args.repeats))
    wall, loop = statistics.median(walls), statistics.median(loops)
    ratio = ORIGINAL_S / wall
    print(f"quadnav train, standard, original-code preset, 100 episodes (median of "
          f"{args.repeats}):")
    print(f"  end to end {wall:6.2f} s   (training loop {loop:5.2f} s, imports {imports:4.2f} s, "
          f"rest {wall - loop - imports:4.2f} s)")
    print(f"  original script {ORIGINAL_S:.0f} s (quoted): {ratio:5.1f}x  "
          f"(target {TARGET_RATIO:.0f}x: {'met' if ratio >= TARGET_RATIO else 'MISSED'})")


if __name__ == "__main__":
    main()
