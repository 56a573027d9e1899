"""Every procedural family over many seeds: constraints, solvability, determinism, errors.

The path check is independent of the generator's own (scipy labels, then A*):
networkx on the grid graph for the first seeds, A* for all.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oracles import grid_graph
from quadnav.errors import InfeasibleWorldError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import FAMILIES, SIZES, generate_world, world_suite
from quadnav.worldgen.indoor import max_levels
from quadnav.worldgen.layout import CLEARANCE_M, Layout, box, layout_family
from quadnav.worldgen.measures import greedy_is_stuck
from quadnav.worlds import World

PROCEDURAL = [name for name in FAMILIES if name != "random"]
SEEDS = range(40)


def _check(world: World, family: str) -> VoxelGrid:
    """Every constraint of a generated world; returns its grid."""
    assert world.family == family
    start, goal = world.endpoints()
    for block in world.blocks:
        assert np.all(block.lower >= world.lower) and np.all(block.upper <= world.upper)
        assert np.all(block.upper > block.lower)
    for point in (start, goal):
        assert world.distance_to_blocks(point) >= CLEARANCE_M - 1e-9
        assert world.distance_to_bounds(point) >= CLEARANCE_M - 1e-9
    # Far apart: at least a third of the longer side (they sit at opposite ends).
    assert math.dist(start, goal) >= max(world.size_m[:2]) / 3
    grid = VoxelGrid.from_world(world, 0.25, 0.2)
    plan = astar(grid, grid.check_free_point(start, "start"), grid.check_free_point(goal, "goal"))
    assert plan.cost > 0
    return grid


@pytest.mark.parametrize("family", PROCEDURAL)
def test_every_seed_meets_the_constraints_and_is_solvable(family):
    for seed in SEEDS:
        world = generate_world(family, "paper", seed)
        grid = _check(world, family)
        assert world.bounds == SIZES["paper"].bounds
        if seed < 6:  # an oracle that shares no code with the planners
            graph = grid_graph(grid.occupied)
            s, g = (tuple(int(v) for v in grid.point_to_index(p)) for p in world.endpoints())
            assert nx.has_path(graph, s, g)


@pytest.mark.parametrize("family", PROCEDURAL)
@pytest.mark.parametrize("size", ["medium", "large", "7x5x2.5"])
def test_larger_sizes_and_explicit_ones(family, size):
    seeds = range(2) if size == "large" else range(4)
    for seed in seeds:
        world = generate_world(family, size, seed)
        _check(world, family)
        assert world.size_m == SIZES[size].size_m if size in SIZES else (7.0, 5.0, 2.5)


@settings(max_examples=100)
@given(family=st.sampled_from(PROCEDURAL), seed=st.integers(0, 2**32 - 1),
       sides=st.tuples(st.floats(3.0, 12.0), st.floats(2.0, 12.0), st.floats(2.0, 4.0)),
       swap=st.booleans())
def test_any_size_above_the_minimum_gives_a_valid_world(family, seed, sides, swap):
    length, width, height = (round(s, 2) for s in sides)
    width = min(width, length)
    if swap:  # the family frame turns to the longer side
        length, width = width, length
    world = generate_world(family, f"{length}x{width}x{height}", seed)
    _check(world, family)
    assert world.size_m == (length, width, height)


@pytest.mark.parametrize("family", PROCEDURAL)
def test_same_seed_same_world_and_seeds_vary_the_world(family):
    assert generate_world(family, "paper", 3) == generate_world(family, "paper", 3)
    assert generate_world(family, "paper", np.random.default_rng(3)) == generate_world(
        family, "paper", 3)
    worlds = [generate_world(family, "paper", seed) for seed in range(8)]
    assert len({w.blocks for w in worlds}) == 8
    assert len({w.start for w in worlds}) == 8
    # Layouts are mirrored at random: starts fall on both ends of the long side.
    ends = {w.start[0] < (w.lower[0] + w.upper[0]) / 2 for w in worlds}
    assert ends == {True, False}
    suite = world_suite(4, family, "paper", seed=5)
    assert suite == world_suite(4, family, "paper", seed=5)
    assert suite[:2] == world_suite(2, family, "paper", seed=5)
    assert [w.name for w in suite] == [f"{family}-paper-5-{i}" for i in range(4)]


@pytest.mark.parametrize("family", PROCEDURAL)
def test_worlds_round_trip_through_json_with_their_family(tmp_path, family):
    world = generate_world(family, "paper", 1)
    world.to_file(tmp_path / "w.json")
    assert World.from_file(tmp_path / "w.json") == world
    # Coordinates are rounded to the millimetre, so the files stay readable.
    assert all(round(v, 3) == v for b in world.blocks for v in b.extents)


def test_structure_random_blocks_never_have():
    # A greedy move towards the goal walks into the traps, the walls, the slabs, the
    # maze; it rarely does among the paper's random pillars (measured: 3 % of seeds).
    def stuck(family: str) -> float:
        return float(np.mean([greedy_is_stuck(generate_world(family, "paper", s))
                              for s in range(20)]))

    assert stuck("random") <= 0.1
    for family in ("traps", "floors"):
        assert stuck(family) >= 0.6, family
    for family in ("walls", "maze"):
        assert stuck(family) >= 0.3, family


def test_floors_put_start_and_goal_on_different_levels():
    for seed in range(20):
        world = generate_world("floors", "medium", seed)
        start, goal = world.endpoints()
        low, high = sorted((start[2], goal[2]))
        slabs = [b for b in world.blocks
                 if b.upper[0] - b.lower[0] > 1.5 and b.upper[2] - b.lower[2] <= 0.21]
        assert any(low < b.lower[2] and b.upper[2] < high for b in slabs)
    assert [max_levels(h) for h in (1.5, 2.0, 3.0, 5.0)] == [1, 2, 3, 5]
    assert max_levels(5.0, thickness=0.2) == 4


@pytest.mark.parametrize("family", PROCEDURAL)
@pytest.mark.parametrize("size", ["1x1x1", "2.5x2x2", "6x1.5x2"])
def test_sizes_too_small_raise_at_once(family, size):
    with pytest.raises(InfeasibleWorldError, match=f"'{family}' needs at least"):
        generate_world(family, size, 0)


def test_the_papers_generator_rejects_a_world_too_small_at_once():
    with pytest.raises(InfeasibleWorldError, match=r"free space is only 0\.173 m across"):
        generate_world("random", "1x1x1", 0)


def test_floors_need_two_metres_of_height():
    with pytest.raises(InfeasibleWorldError, match="'floors' needs at least 3×2×2 m"):
        generate_world("floors", "8x6x1.8")


def test_a_family_that_never_joins_its_endpoints_stops_after_max_tries():
    calls = []

    def walled_off(dims, rng):
        calls.append(1)
        length, width, height = dims
        wall = box(length / 2 - 0.1, length / 2 + 0.1, 0.0, width, 0.0, height)
        return Layout((wall,), (0.0, 1.0, 0.0, width, 0.0, height),
                      (length - 1.0, length, 0.0, width, 0.0, height))

    generate = layout_family(walled_off, "walled_off")
    with pytest.raises(InfeasibleWorldError, match="within 7 tries"):
        generate(SIZES["paper"], np.random.default_rng(0), max_tries=7)
    assert len(calls) == 7
