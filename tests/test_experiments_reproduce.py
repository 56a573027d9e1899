"""The reproduction: both approaches over seeds, summary table, jobs-independent results."""

from __future__ import annotations

import csv
import math

import pytest

from quadnav.agents import LearnerSettings
from quadnav.errors import QuadnavError
from quadnav.experiments.reproduce import (
    ApproachSummary,
    reproduce,
    summary_csv_text,
    summary_markdown,
)
from quadnav.worlds import World

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TINY = World(bounds=(0.0, 1.0, 0.0, 1.0, 0.0, 0.5), start=(0.1, 0.1, 0.1),
             goal=(0.9, 0.9, 0.4), name="tiny")
FAST = LearnerSettings.paper(episodes=4, max_epochs=5, max_steps=60)


def _scores(path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return [{k: v for k, v in row.items() if k != "wall_time_s"}
                for row in csv.DictReader(handle)]


def test_summary_markdown_exact() -> None:
    rows = (
        ApproachSummary("standard", "original-code", 3, 100, 20.0, 2.0, 3, 0.9, 0.05, 1.0123,
                        0.01, 8.0, 0.5),
        ApproachSummary("persistent", "paper", 3, 100, math.nan, math.nan, 0, 0.0, 0.0, math.nan,
                        math.nan, 30.0, 1.0),
    )
    text = summary_markdown(rows, 18.93)
    lines = text.splitlines()
    assert lines[2] == ("| standard | original-code | 3 | 20.0 ± 2.0 | 90 ± 5 % | 1.012 ± 0.010 "
                        "| 8.0 ± 0.5 |")
    assert lines[3] == "| persistent | paper | 3 | n/a (0/3 seeds) | 0 ± 0 % | n/a | 30.0 ± 1.0 |"
    assert "18.93 voxels" in text and "100 episodes" in text
    parsed = list(csv.DictReader(summary_csv_text(rows).splitlines()))
    assert [r["approach"] for r in parsed] == ["standard", "persistent"]
    assert float(parsed[0]["cost_ratio_mean"]) == 1.0123


@pytest.mark.slow  # a spawn pool: each worker imports torch and loads the numba caches
def test_reproduce_writes_figures_and_tables_independent_of_jobs(tmp_path) -> None:
    serial = reproduce(1, FAST, tmp_path / "serial", world=TINY)
    pooled = reproduce(1, FAST, tmp_path / "pooled", world=TINY, jobs=2)
    for out in (serial.output_dir, pooled.output_dir):
        for png in ("loss.png", "success.png", "best_paths.png", "overview.png"):
            assert (out / png).read_bytes()[:8] == PNG_MAGIC
        for folder in ("standard-tiny-seed0", "persistent-tiny-seed0"):
            assert (out / folder / "episodes.csv").is_file()
    assert _scores(serial.output_dir / "runs.csv") == _scores(pooled.output_dir / "runs.csv")
    for a in ("standard", "persistent"):
        for left, right in zip(serial.runs[a], pooled.runs[a], strict=True):
            assert all(x.same_outcome(y) for x, y in zip(left.records, right.records,
                                                         strict=True))
    summary = list(csv.DictReader((serial.output_dir / "summary.csv").open()))
    assert [row["approach"] for row in summary] == ["standard", "persistent"]
    assert [int(row["seeds"]) for row in summary] == [1, 1]
    # The table's success rate is the mean over seeds of each run's last-20 rate.
    runs = serial.runs["persistent"]
    expected = sum(r.success_last(20) for r in runs) / len(runs)
    assert float(summary[1]["success_last_mean"]) == pytest.approx(expected)
    assert serial.optimal.cost == pytest.approx(runs[0].optimal_cost)
    assert (serial.output_dir / "summary.md").read_text().startswith("| approach |")


def test_ray_engine_gives_the_same_runs(tmp_path) -> None:
    pytest.importorskip("ray", reason="the Ray engine needs the optional 'ray' extra "
                                      "(pip install -e '.[test,ray]')")
    serial = reproduce(1, FAST, tmp_path / "serial", world=TINY)
    on_ray = reproduce(1, FAST, tmp_path / "ray", world=TINY, jobs=2, engine="ray")
    assert _scores(serial.output_dir / "runs.csv") == _scores(on_ray.output_dir / "runs.csv")
    for a in ("standard", "persistent"):
        for left, right in zip(serial.runs[a], on_ray.runs[a], strict=True):
            assert all(x.same_outcome(y) for x, y in zip(left.records, right.records,
                                                         strict=True))
    assert (on_ray.output_dir / "overview.png").read_bytes()[:8] == PNG_MAGIC


def test_reproduce_rejects_an_unknown_engine(tmp_path) -> None:
    with pytest.raises(QuadnavError, match="unknown engine 'dask'"):
        reproduce(1, FAST, tmp_path / "x", world=TINY, engine="dask")  # type: ignore[arg-type]
    assert not (tmp_path / "x").exists()


def test_reproduce_rejects_bad_input_before_running(tmp_path) -> None:
    with pytest.raises(QuadnavError, match="seeds"):
        reproduce(0, FAST, tmp_path / "a", world=TINY)
    with pytest.raises(QuadnavError, match="episodes"):
        reproduce(1, LearnerSettings.paper(episodes=0), tmp_path / "b", world=TINY)
    assert list(tmp_path.iterdir()) == []


def test_a_rerun_refuses_resumes_or_overwrites(tmp_path) -> None:
    first = reproduce(1, FAST, tmp_path, world=TINY)
    with pytest.raises(QuadnavError, match="--resume keeps"):
        reproduce(1, FAST, tmp_path, world=TINY)
    # one run interrupted: its folder becomes .partial with the state of episode 4
    done = tmp_path / "persistent-tiny-seed0"
    done.rename(done.with_name(done.name + ".partial"))
    kept = reproduce(1, FAST, tmp_path, world=TINY, resume=True)
    assert _scores(tmp_path / "runs.csv") == _scores(first.output_dir / "runs.csv")
    for a in ("standard", "persistent"):
        assert all(x.same_outcome(y) for x, y in zip(first.runs[a][0].records,
                                                     kept.runs[a][0].records, strict=True))
    again = reproduce(1, FAST, tmp_path, world=TINY, overwrite=True)
    assert _scores(tmp_path / "runs.csv") == _scores(again.output_dir / "runs.csv")
