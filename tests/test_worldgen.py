"""The paper's random generator (family ``random``), sizes, the family registry and suites."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadnav.errors import InfeasibleWorldError, QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import (
    FAMILIES,
    SIZES,
    generate_world,
    random_block,
    register_family,
    resolve_size,
    world_suite,
)
from quadnav.worlds import World


def _assert_constraints(world: World, w=0.5, h=1.5, n=4, r=0.25, m=0.2, min_dist=3.0):
    assert len(world.blocks) == n
    centres = []
    for block in world.blocks:
        lo, hi = block.lower, block.upper
        assert np.all(lo >= world.lower - 1e-12) and np.all(hi <= world.upper + 1e-12)
        assert np.allclose(hi - lo, [w, w, h])
        centres.append((lo + hi)[:2] / 2)
    separation = 2 * math.sqrt(2 * w * w) + 2 * r + 2 * m
    for a, b in itertools.combinations(centres, 2):
        assert math.dist(a, b) >= separation - 1e-12
    for point in (world.start, world.goal):
        assert world.distance_to_blocks(point) >= r + m
        assert world.distance_to_bounds(point) >= r + m - 1e-12
    assert math.dist(world.start, world.goal) > min_dist
    grid = VoxelGrid.from_world(world, 0.25, m)
    result = astar(grid, grid.check_free_point(world.start, "start"),
                   grid.check_free_point(world.goal, "goal"))
    assert result.cost > 0


@pytest.mark.parametrize("seed", range(60))
def test_random_block_satisfies_every_constraint(seed):
    _assert_constraints(random_block(seed=seed))


def test_same_seed_same_world_and_generators_accepted():
    assert random_block(seed=7) == random_block(seed=7)
    assert random_block(seed=7) != random_block(seed=8)
    assert random_block(seed=np.random.default_rng(5)) == random_block(seed=5)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(0, 5), w=st.sampled_from([0.25, 0.5]))
def test_random_block_properties(seed, n, w):
    try:
        world = random_block(block_width=w, num_blocks=n, seed=seed, max_tries=50)
    except InfeasibleWorldError:
        return  # allowed: the budget ran out; what matters is that it never hangs
    _assert_constraints(world, w=w, n=n)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"num_blocks": 100}, "at most 7 blocks"),
        ({"num_blocks": 7, "max_tries": 30}, "could not place 7 blocks"),
        ({"num_blocks": 6, "max_tries": 3}, "within 3 tries"),
        ({"block_width": 9.0}, "does not fit"),
        ({"block_width": -1.0}, "block width must be a positive"),
        ({"num_blocks": -2}, "number of blocks"),
        ({"lower": (0, 0, 0), "upper": (0.6, 5, 5)}, "leave no room"),
        ({"min_start_goal_m": 50.0}, "more than 50 m apart"),
        ({"upper": (3.0, 2.0, float("nan"))}, "finite"),
        ({"max_tries": 0}, "max_tries"),
    ],
)
def test_infeasible_arguments_raise(kwargs, message):
    with pytest.raises(QuadnavError, match=message):
        random_block(seed=0, **kwargs)


def test_world_with_no_room_for_a_path_raises_instead_of_looping():
    # Two full-height 1 m pillars wall off a 1 m corridor into rooms too short to hold
    # both start and goal, so every draw is unsolvable.
    with pytest.raises(InfeasibleWorldError):
        random_block((0, 0, 0), (6.0, 1.0, 2.0), 1.0, 2.0, 2, seed=0, max_tries=20)


@pytest.mark.parametrize("size", sorted(SIZES))
def test_suite_is_deterministic_and_sized(size):
    suite = world_suite(3, size=size, seed=11)
    assert suite == world_suite(3, size=size, seed=11)
    assert suite[:2] == world_suite(2, size=size, seed=11)
    assert len({w.start for w in suite}) == 3
    spec = SIZES[size]
    for world in suite:
        assert tuple(world.lower) == spec.lower and tuple(world.upper) == spec.upper
        assert len(world.blocks) == spec.num_blocks


def test_suite_sizes_have_the_grids_the_docs_promise():
    shapes = {name: VoxelGrid.from_world(world_suite(1, size=name)[0]).shape for name in SIZES}
    assert shapes == {"paper": (20, 16, 8), "medium": (40, 32, 12), "large": (100, 100, 20)}


def test_random_family_is_the_papers_generator():
    assert generate_world("random", "paper", seed=5) == random_block(seed=5)
    assert generate_world("random", seed=np.random.default_rng(5)) == random_block(seed=5)
    spec = SIZES["medium"]
    assert world_suite(2, size="medium", seed=3)[1] == random_block(
        spec.lower, spec.upper, spec.block_width, spec.block_height, spec.num_blocks,
        seed=np.random.default_rng(np.random.SeedSequence(3).spawn(2)[1]))
    world = generate_world("random", "medium", seed=2)
    assert world.family == "random" and world.name == "random-medium-2"
    assert [w.name for w in world_suite(2, seed=9)] == ["random-paper-9-0", "random-paper-9-1"]


def test_explicit_sizes():
    spec = resolve_size("12x6x3")
    assert spec.bounds == (0.0, 12.0, 0.0, 6.0, 0.0, 3.0)
    assert spec.num_blocks == 11 and spec.block_height == 2.5
    world = generate_world("random", "12x6x3", seed=0)
    assert world.size_m == (12.0, 6.0, 3.0) and len(world.blocks) == 11
    assert resolve_size("5×4×2").size_m == (5.0, 4.0, 2.0)


@pytest.mark.parametrize("size", ["huge", "5x4", "0x4x2", "5x4x-2", "5x4x200", "axbxc", 7])
def test_bad_sizes_raise_at_once(size):
    with pytest.raises(InfeasibleWorldError, match="world size"):
        resolve_size(size)


def test_bad_registry_arguments_raise_at_once():
    with pytest.raises(InfeasibleWorldError, match="unknown world family 'nope'"):
        generate_world("nope")
    with pytest.raises(InfeasibleWorldError, match="unknown world family"):
        world_suite(2, "nope")
    with pytest.raises(InfeasibleWorldError, match="max_tries"):
        generate_world("random", max_tries=0)
    with pytest.raises(InfeasibleWorldError, match="seed must be"):
        generate_world("random", seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(InfeasibleWorldError, match="seed must be an integer >= 0"):
        world_suite(2, "walls", seed=-1)
    with pytest.raises(QuadnavError, match="suite size"):
        world_suite(-1)
    with pytest.raises(QuadnavError, match="already registered"):
        register_family("random", FAMILIES["random"])


def test_a_registered_family_is_used_by_generate_world_and_suites(monkeypatch):
    def one_box(size, rng, *, max_tries=1000):
        lo, hi = size.lower, size.upper
        x = float(rng.uniform(lo[0] + 1, hi[0] - 1))
        return World(size.bounds, (), start=(x, lo[1] + 0.5, 1.0), goal=(x, hi[1] - 0.5, 1.0))

    monkeypatch.setitem(FAMILIES, "one-box", one_box)
    world = generate_world("one-box", "paper", seed=1)
    assert world.family == "one-box" and world.name == "one-box-paper-1"
    assert world_suite(3, "one-box", seed=2) == world_suite(3, "one-box", seed=2)
    assert len({w.start for w in world_suite(3, "one-box", seed=2)}) == 3
