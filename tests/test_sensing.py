"""The 14-ray sensor: table lookups equal a naive ray march."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from oracles import naive_rays
from quadnav.grid import VoxelGrid
from quadnav.sensing import RAY_DIRECTIONS, RaySensor, ray_table


def test_directions_are_axes_and_corner_diagonals():
    assert RAY_DIRECTIONS.shape == (14, 3)
    norms = np.abs(RAY_DIRECTIONS).sum(axis=1)
    assert sorted(norms.tolist()) == [1] * 6 + [3] * 8
    assert len({tuple(d) for d in RAY_DIRECTIONS}) == 14


def test_hand_made_corridor():
    occupied = np.zeros((5, 1, 1), dtype=bool)
    occupied[3] = True
    table = ray_table(occupied, max_range=20)
    # +x from voxel 0 hits the obstacle at 3 steps; -x leaves the grid after one step.
    assert table[0, 0, 0, :2].tolist() == [3, 1]
    assert table[4, 0, 0, :2].tolist() == [1, 1]
    # With a range of 2 the obstacle three steps away is not seen.
    assert ray_table(occupied, max_range=2)[0, 0, 0, 0] == 0
    # Every diagonal leaves a one-voxel-thick grid at once.
    assert (table[..., 6:] == 1).all()


@given(
    occupied=arrays(np.bool_, st.tuples(st.integers(1, 7), st.integers(1, 7), st.integers(1, 5)),
                    elements=st.booleans()),
    max_range=st.integers(1, 8),
)
def test_table_equals_naive_ray_march(occupied, max_range):
    table = ray_table(occupied, max_range)
    for index in np.ndindex(occupied.shape):
        assert table[index].tolist() == naive_rays(occupied, index, RAY_DIRECTIONS, max_range)


def test_sensor_on_paper_map(paper):
    grid = VoxelGrid.from_world(paper)
    sensor = RaySensor(grid)
    assert sensor.table.shape == (20, 16, 8, 14) and sensor.table.dtype == np.uint8
    expected = naive_rays(grid.occupied, (2, 2, 2), RAY_DIRECTIONS, 20)
    assert sensor.read((2, 2, 2)).tolist() == expected
    batch = sensor.read(np.array([[2, 2, 2], [10, 10, 4]]))
    assert batch.shape == (2, 14) and batch[0].tolist() == expected


def test_seen_voxels_stop_at_the_first_hit(paper):
    grid = VoxelGrid.from_world(paper)
    sensor = RaySensor(grid, max_range=20)
    free, hits = sensor.seen_voxels((2, 2, 2))
    assert not grid.occupied[tuple(free.T)].any()
    assert grid.occupied[tuple(hits.T)].all()
    assert [2, 3, 2] in hits.tolist()  # +y hits the first pillar's margin at once
    assert [2, 3, 2] not in free.tolist()


def test_bad_range():
    with pytest.raises(ValueError, match="ray range"):
        ray_table(np.zeros((2, 2, 2), bool), 0)
