"""``quadnav bench``: every method on the same unseen worlds, side by side.

:mod:`~quadnav.bench.suites` reads ``--worlds`` (a directory or generated
suites), :mod:`~quadnav.bench.methods` holds one adapter per method behind one
interface (:mod:`~quadnav.bench.problem`), :mod:`~quadnav.bench.runner` runs
the rows (resumable, process pool or Ray), :mod:`~quadnav.bench.summary` and
:mod:`~quadnav.bench.figures` report them (:mod:`~quadnav.bench.report`).

>>> from quadnav.bench import make_method, parse_worlds, run_bench
>>> worlds = parse_worlds("random:paper:2")
>>> result = run_bench(worlds, [make_method("astar")], getfixture("tmp_path"))
>>> [(r.world, r.success, r.cost_ratio) for r in result.rows]
[('random-paper-0-0', 1, 1.0), ('random-paper-0-1', 1, 1.0)]
"""

from quadnav.bench.methods import METHODS, make_method, register_method
from quadnav.bench.problem import Episode, Method, Problem, step_budget
from quadnav.bench.report import write_report
from quadnav.bench.runner import BenchResult, BenchRow, read_rows, run_bench
from quadnav.bench.suites import BenchError, BenchWorld, parse_worlds

__all__ = [
    "METHODS",
    "BenchError",
    "BenchResult",
    "BenchRow",
    "BenchWorld",
    "Episode",
    "Method",
    "Problem",
    "make_method",
    "parse_worlds",
    "read_rows",
    "register_method",
    "run_bench",
    "step_budget",
    "write_report",
]
