"""Run-folder files: episodes.csv and epochs.csv round trips, best_path.json in plan format."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from quadnav.agents import EpisodeRecord
from quadnav.errors import QuadnavError
from quadnav.experiments.records import (
    EPISODE_COLUMNS,
    best_path_document,
    episodes_csv_text,
    epochs_csv_text,
    read_episodes_csv,
    write_episodes_csv,
    write_epochs_csv,
)
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worlds import paper_world


def _record(episode: int, reached: bool, epochs: int) -> EpisodeRecord:
    return EpisodeRecord(
        episode=episode, epsilon=0.8 * 0.95**episode, steps=10 + episode, collisions=episode % 2,
        reached_goal=reached, path_length=1 / 3 + episode, training_set_size=7 * episode,
        epochs=epochs, final_loss=0.1 / (episode + 1), seconds=0.5,
        voxel_path=np.array([[0, 0, 0], [1, 1, 1]]),
    )


def test_episodes_csv_round_trip(tmp_path) -> None:
    records = [_record(0, False, 3), _record(1, True, 2)]
    path = tmp_path / "episodes.csv"
    write_episodes_csv(path, records)
    with open(path, newline="") as handle:
        assert tuple(next(csv.reader(handle))) == EPISODE_COLUMNS
    rows = read_episodes_csv(path)
    assert [row["reached_goal"] for row in rows] == [0.0, 1.0]
    for row, record in zip(rows, records, strict=True):
        for column in EPISODE_COLUMNS:  # floats written with repr come back exactly
            assert row[column] == float(getattr(record, column)), column
    assert episodes_csv_text(records) == path.read_text()


def test_read_episodes_csv_errors(tmp_path) -> None:
    with pytest.raises(QuadnavError, match="not found"):
        read_episodes_csv(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(QuadnavError, match="expected"):
        read_episodes_csv(bad)


def test_epochs_csv_attributes_losses_to_episodes(tmp_path) -> None:
    records = [_record(0, False, 2), _record(1, True, 0), _record(2, True, 1)]
    path = tmp_path / "epochs.csv"
    write_epochs_csv(path, [0.5, 0.25, 1e-5], records)
    assert path.read_text() == "epoch,episode,loss\n1,0,0.5\n2,0,0.25\n3,2,1e-05\n"
    assert epochs_csv_text([], []) == "epoch,episode,loss\n"


def test_best_path_document_matches_plan_output() -> None:
    # An A* voxel path written as a learner's best path gives the same metric path,
    # cost and keys as `quadnav plan` (PlanResult.to_dict), so `quadnav fly` reads both.
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    start, goal = grid.point_to_index(world.start), grid.point_to_index(world.goal)
    plan = astar(grid, start, goal, start_point=world.start, goal_point=world.goal)
    doc = best_path_document(world, grid, plan.voxel_path, planner="qlearning-standard")
    reference = plan.to_dict()
    assert doc["voxel_path"] == reference["voxel_path"]
    np.testing.assert_allclose(doc["path"], reference["path"], rtol=0, atol=1e-12)
    assert doc["path"][0] == list(world.start) and doc["path"][-1] == list(world.goal)
    assert doc["cost_voxels"] == pytest.approx(plan.cost, abs=1e-9)
    assert doc["cost_m"] == pytest.approx(plan.cost_m, abs=1e-9)
    assert doc["world"] == world.to_dict()


def test_best_path_document_keeps_voxel_centre_when_goal_not_reached() -> None:
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    doc = best_path_document(world, grid, np.array([[2, 2, 2], [3, 3, 3]]), planner="x")
    assert doc["path"][0] == list(world.start)
    assert doc["path"][-1] == grid.index_to_point(np.array([3, 3, 3])).tolist()
    assert doc["cost_voxels"] == pytest.approx(np.sqrt(3))
