"""The benchmark's summary: per family × method, success, cost ratio, collisions, time.

Cost ratios are taken over the successful rows only (a failed row has none);
collisions and decision time over every row.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadnav.bench.runner import BenchRow
from quadnav.io import csv_text

__all__ = [
    "MethodSummary",
    "matrix_markdown",
    "summarize",
    "summary_csv_text",
    "summary_markdown",
]


@dataclass(frozen=True)
class MethodSummary:
    """One method on one family of worlds (rates in [0, 1]; NaN when undefined)."""

    family: str
    method: str
    settings: str
    rows: int
    worlds: int
    success: float
    success_strict: float
    cost_ratio_mean: float
    cost_ratio_median: float
    cost_ratio_worst: float
    collisions_per_episode: float
    steps_mean: float
    decision_ms_mean: float
    train_s_mean: float
    flight_success: float = math.nan
    """Clean RotorPy flights per row (``--fly``); failed rows count as not flown."""


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def summarize(rows: Sequence[BenchRow]) -> list[MethodSummary]:
    """One summary per (family, method), in the order they first appear."""
    groups: dict[tuple[str, str], list[BenchRow]] = {}
    for row in rows:
        groups.setdefault((row.family, row.method), []).append(row)
    summaries = []
    for (family, method), group in groups.items():
        ratios = [r.cost_ratio for r in group if r.success and math.isfinite(r.cost_ratio)]
        flown = [r.flight_success for r in group]
        summaries.append(MethodSummary(
            family=family, method=method, settings=group[0].settings, rows=len(group),
            worlds=len({r.world for r in group}),
            success=_mean([r.success for r in group]),
            success_strict=_mean([r.success_strict for r in group]),
            cost_ratio_mean=_mean(ratios),
            cost_ratio_median=float(np.median(ratios)) if ratios else math.nan,
            cost_ratio_worst=max(ratios, default=math.nan),
            collisions_per_episode=_mean([r.collisions for r in group]),
            steps_mean=_mean([r.steps for r in group]),
            decision_ms_mean=_mean([r.decision_ms for r in group]),
            train_s_mean=_mean([r.train_s for r in group]),
            flight_success=(_mean([f or 0 for f in flown])
                            if any(f is not None for f in flown) else math.nan),
        ))
    return summaries


def _pct(value: float) -> str:
    return "—" if math.isnan(value) else f"{100 * value:.0f} %"


def _num(value: float, digits: int) -> str:
    return "—" if math.isnan(value) else f"{value:.{digits}f}"


def _ms(value: float) -> str:
    if math.isnan(value):
        return "—"
    return f"{value:.3f}" if value < 1 else f"{value:.1f}"


def summary_markdown(summaries: Sequence[MethodSummary]) -> str:
    """The summary table in Markdown, with a note on each column."""
    flight = any(not math.isnan(s.flight_success) for s in summaries)
    train = any(s.train_s_mean > 0 for s in summaries)
    head = ("| family | method | settings | worlds | rows | success | strict success "
            "| cost ratio mean | median | worst | collisions / episode | decision (ms) "
            + ("| training (s) " if train else "")
            + ("| clean flights " if flight else "") + "|")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for s in summaries:
        lines.append(
            f"| {s.family} | {s.method} | {s.settings} | {s.worlds} | {s.rows} "
            f"| {_pct(s.success)} | {_pct(s.success_strict)} | {_num(s.cost_ratio_mean, 3)} "
            f"| {_num(s.cost_ratio_median, 3)} | {_num(s.cost_ratio_worst, 3)} "
            f"| {_num(s.collisions_per_episode, 2)} | {_ms(s.decision_ms_mean)} "
            + (f"| {_num(s.train_s_mean, 1)} " if train else "")
            + (f"| {_pct(s.flight_success)} " if flight else "") + "|")
    lines += [
        "",
        "success: goal reached within the step budget; strict: with no collision. Cost "
        "ratio: travelled length ÷ the A* optimum, over successful rows. Decision: time "
        "choosing moves per step (a full-map planner's one search over its steps; a "
        "learner's training on the world is the training column)."
        + (" Clean flights: RotorPy flights with no collision that stop at the goal, "
           "per row." if flight else ""),
    ]
    return "\n".join(lines) + "\n"


def matrix_markdown(summaries: Sequence[MethodSummary]) -> str:
    """Methods × families in one Markdown table; each cell ``success % (strict %) ·
    median cost ratio``."""
    families = list(dict.fromkeys(s.family for s in summaries))
    methods = list(dict.fromkeys(s.method for s in summaries))
    cells = {(s.method, s.family): s for s in summaries}
    lines = ["| method | " + " | ".join(families) + " |",
             "|---|" + "---|" * len(families)]
    for method in methods:
        row = []
        for family in families:
            s = cells.get((method, family))
            row.append("" if s is None else f"{_pct(s.success)} ({_pct(s.success_strict)}) · "
                       f"{_num(s.cost_ratio_median, 2)}")
        lines.append(f"| {method} | " + " | ".join(row) + " |")
    lines += ["", "Each cell: success (strict success, no collision) · median cost ÷ A* "
              "optimum over the successful rows."]
    return "\n".join(lines) + "\n"


def summary_csv_text(summaries: Sequence[MethodSummary]) -> str:
    """The summary as CSV, one line per (family, method)."""
    names = [f.name for f in dataclasses.fields(MethodSummary)]
    return csv_text(names, (["" if isinstance(v, float) and math.isnan(v) else v
                             for v in (getattr(s, n) for n in names)] for s in summaries))
