"""The benchmark's report: ``summary.md``, ``summary.csv`` and the figures, from the rows."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from quadnav.bench.figures import cost_ratio_figure, gallery_figure, success_figure
from quadnav.bench.runner import BenchRow, path_file, world_file
from quadnav.bench.summary import (
    matrix_markdown,
    summarize,
    summary_csv_text,
    summary_markdown,
)
from quadnav.io import atomic_write_text
from quadnav.worlds import World

__all__ = ["GALLERY_WORLDS", "REPORT_FILES", "write_report"]

GALLERY_WORLDS = 8
"""Worlds in the gallery: the first of each family, then the next ones, up to this many
(more when there are more families, up to :data:`GALLERY_FAMILIES`)."""
GALLERY_FAMILIES = 12
"""Families whose first world the gallery shows at most."""
REPORT_FILES = ("summary.md", "summary.csv", "cost_ratio.png", "success.png", "gallery.png")


def _gallery_worlds(rows: Sequence[BenchRow]) -> list[str]:
    worlds = list(dict.fromkeys(r.world for r in rows))
    first = list(dict.fromkeys({r.family: r.world for r in reversed(rows)}.values()))
    first = sorted(first, key=worlds.index)
    rest = [w for w in worlds if w not in first]
    first = first[:GALLERY_FAMILIES]
    return (first + rest)[:max(GALLERY_WORLDS, len(first))]


def write_report(output_dir: str | Path, rows: Sequence[BenchRow],
                 methods: Sequence[str] = ()) -> list[Path]:
    """Write the summary tables and figures of ``rows`` into ``output_dir``.

    Methods appear in the order of ``methods`` (those it names), then in the
    order of the rows; families in the order of the rows.
    """
    from quadnav.plots import save_figure

    out = Path(output_dir)
    first = list(dict.fromkeys([*(m for m in methods if any(r.method == m for r in rows)),
                                *(r.method for r in rows)]))
    families = list(dict.fromkeys(r.family for r in rows))
    rows = sorted(rows, key=lambda r: (families.index(r.family), first.index(r.method)))
    summaries = summarize(rows)
    atomic_write_text(out / "summary.md", summary_markdown(summaries) + "\n"
                      + matrix_markdown(summaries))
    atomic_write_text(out / "summary.csv", summary_csv_text(summaries))
    save_figure(cost_ratio_figure(rows), out / "cost_ratio.png")
    save_figure(success_figure(rows), out / "success.png")
    methods = list(dict.fromkeys(r.method for r in rows))
    panels: list[tuple[str, World]] = []
    paths: dict[str, dict[str, np.ndarray]] = {}
    for name in _gallery_worlds(rows):
        kept = world_file(out, name)
        if not kept.is_file():
            continue
        panels.append((name, World.from_file(kept)))
        paths[name] = {}
        for method in methods:
            source = path_file(out, (name, method, 0))
            if source.is_file():
                paths[name][method] = np.asarray(json.loads(source.read_text())["path"])
    save_figure(gallery_figure(panels, paths, methods), out / "gallery.png")
    return [out / name for name in REPORT_FILES]
