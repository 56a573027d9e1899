"""Size guards (quadnav.limits): the estimate is the grid that gets built, and every
limit refuses in one line naming the flag that raises it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadnav.errors import SizeLimitError
from quadnav.grid import VoxelGrid
from quadnav.limits import (
    LEARNER_BYTES_PER_VOXEL,
    Limits,
    check_blocks,
    check_flight,
    check_grid,
    check_learner,
    grid_shape,
    network_bytes,
)
from quadnav.worlds import World


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.lists(st.floats(0.05, 6.0), min_size=3, max_size=3),
       st.sampled_from([0.05, 0.1, 0.2, 0.25, 0.3, 1 / 3, 0.5, 0.7]))
def test_the_estimate_is_the_grid_voxel_grid_builds(size, resolution):
    world = World.from_dict({"bounds": {"extents": [0, size[0], -1, size[1] - 1, 2,
                                                    2 + size[2]]}})
    grid = VoxelGrid.from_world(world, resolution, 0.0)
    assert grid_shape(world.lower, world.upper, resolution) == grid.shape
    assert check_grid(world.lower, world.upper, resolution, Limits()) == grid.size


def test_paper_map_sizes():
    assert grid_shape([0, 0, 0], [5, 4, 2], 0.25) == (20, 16, 8)
    assert check_grid([0, 0, 0], [5, 4, 2], 0.25, Limits()) == 2560


@pytest.mark.parametrize("resolution", [1e-3, 1e-30, 1e-300, 5e-324])
def test_absurd_resolutions_are_refused_without_overflow(resolution):
    with pytest.raises(SizeLimitError, match="--max-voxels") as info:
        check_grid([0, 0, 0], [5, 4, 2], resolution, Limits())
    assert "\n" not in str(info.value)


def test_the_voxel_limit_is_exact_and_raisable():
    limits = Limits(max_voxels=2560)
    assert check_grid([0, 0, 0], [5, 4, 2], 0.25, limits) == 2560
    with pytest.raises(SizeLimitError, match=r"2,560 voxels .* more than --max-voxels 2,559"):
        check_grid([0, 0, 0], [5, 4, 2], 0.25, Limits(max_voxels=2559))


def test_the_memory_limit_counts_bytes_per_voxel_and_extras():
    voxels = 2560
    need = voxels * LEARNER_BYTES_PER_VOXEL
    check_grid([0, 0, 0], [5, 4, 2], 0.25, Limits(max_memory_gb=need / 1e9),
               bytes_per_voxel=LEARNER_BYTES_PER_VOXEL)
    with pytest.raises(SizeLimitError, match="--max-memory-gb"):
        check_grid([0, 0, 0], [5, 4, 2], 0.25, Limits(max_memory_gb=need / 1e9),
                   bytes_per_voxel=LEARNER_BYTES_PER_VOXEL, extra_bytes=1)


def test_network_bytes_grow_with_the_square_of_the_hidden_units():
    assert network_bytes(100, 20) < network_bytes(200, 20) < 4.1 * network_bytes(100, 20)
    # 23 inputs, two hidden layers of h, one output; weights, grads and two Adam moments
    h = 50
    assert network_bytes(h, 0) == 16 * (23 * h + h + h * h + h + h + 1)


def test_learner_checks_name_what_is_too_big():
    paper = dict(hidden_units=50, batch_size=20, max_epochs=2000)
    assert check_learner([0, 0, 0], [5, 4, 2], 0.25, Limits(), **paper) == 2560
    with pytest.raises(SizeLimitError, match="1,000,000 hidden units"):
        check_learner([0, 0, 0], [5, 4, 2], 0.25, Limits(),
                      **{**paper, "hidden_units": 1_000_000})
    with pytest.raises(SizeLimitError, match="10,000,000,000 epochs"):
        check_learner([0, 0, 0], [5, 4, 2], 0.25, Limits(),
                      **{**paper, "max_epochs": 10_000_000_000})
    # Two runs at once need twice the memory.
    one = check_learner([0, 0, 0], [5, 4, 2], 0.02, Limits(max_memory_gb=10), **paper)
    with pytest.raises(SizeLimitError, match="for 4 runs at once"):
        check_learner([0, 0, 0], [5, 4, 2], 0.02, Limits(max_memory_gb=10), runs=4, **paper)
    assert one == 5_000_000


def test_blocks_and_flights():
    check_blocks(20_000, Limits())
    with pytest.raises(SizeLimitError, match="20,001 blocks, more than --max-blocks 20,000"):
        check_blocks(20_001, Limits())
    # 5 m at 1 m/s and 3 m/s^2, 5 s to settle: 10 s, 1,000 steps at 100 Hz
    assert check_flight(5.0, 1.0, 3.0, 100.0, 5.0, Limits()) == pytest.approx(10.0)
    # From rest to rest at a: at least 2 sqrt(L / a)
    assert check_flight(5.0, 100.0, 0.05, 100.0, 0.0, Limits()) == pytest.approx(
        2 * math.sqrt(100.0))
    assert check_flight(5.0, 1.0, math.inf, 100.0, 0.0, Limits()) == pytest.approx(5.0)
    # ... and at jerk j at least (32 L / j)^(1/3): 4 m at 0.5 m/s^3 takes 6.35 s
    assert check_flight(4.0, 100.0, math.inf, 100.0, 0.0, Limits(),
                        max_jerk_m_s3=0.5) == pytest.approx(256.0 ** (1 / 3))
    assert check_flight(4.0, 100.0, math.inf, 100.0, 0.0, Limits(),
                        max_jerk_m_s3=3.0) == pytest.approx((128.0 / 3.0) ** (1 / 3))
    with pytest.raises(SizeLimitError, match=r"at least 1,000 simulation steps .* 999"):
        check_flight(5.0, 1.0, 3.0, 100.0, 5.0, Limits(max_sim_steps=999))


def test_the_generalist_estimate_covers_its_plan_s_arrays():
    # The D* Lite slabs of one robot's plan, per voxel of its world, plus the grid, the
    # pool's copy and the belief row, fit within the per-voxel figure navigate checks.
    from quadnav.agents.generalist.planning import _slabs
    from quadnav.limits import GENERALIST_BYTES_PER_VOXEL

    shape = np.array([[40, 32, 12]])
    slabs = _slabs(shape)
    per_voxel = sum(a.nbytes for a in slabs) / shape.prod()
    assert 80 < per_voxel + 3 <= GENERALIST_BYTES_PER_VOXEL
