"""Worlds: the paper map, JSON round trips, validation, the random generator and the suite."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadnav.errors import InfeasibleWorldError, QuadnavError, WorldFormatError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import SIZES, random_block, world_suite
from quadnav.worlds import Block, World, paper_world


def test_paper_world_matches_spec(paper):
    assert paper.bounds == (-2.0, 3.0, -2.0, 2.0, 0.0, 2.0)
    assert [b.extents for b in paper.blocks] == [
        (-1.5, -1.0, -1.0, -0.5, 0.0, 2.0),
        (0.0, 0.5, -1.0, -0.5, 0.0, 2.0),
        (1.5, 2.0, 1.0, 1.5, 0.0, 2.0),
        (1.5, 2.0, -1.0, -0.5, 0.0, 2.0),
    ]
    assert paper.start == (-1.5, -1.5, 0.5)
    assert paper.goal == (2.0, 0.0, 1.5)


@pytest.mark.parametrize("world", [paper_world(), random_block(seed=3)], ids=["paper", "random"])
def test_json_round_trip(tmp_path, world):
    path = tmp_path / "w.json"
    world.to_file(path)
    again = World.from_file(path)
    assert again == world
    assert json.loads(path.read_text()) == world.to_dict()


def test_reads_rotorpy_document_without_colors_or_blocks():
    data = {"bounds": {"extents": [0, 1, 0, 1, 0, 1]}, "start": [0.1, 0.1, 0.1],
            "goal": [0.9, 0.9, 0.9]}
    world = World.from_dict(data)
    assert world.blocks == ()
    data["blocks"] = [{"extents": [0.4, 0.6, 0.4, 0.6, 0, 1]}]
    assert World.from_dict(data).blocks[0].color == (1.0, 0.0, 0.0)


def _paper_doc():
    return paper_world().to_dict()


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.pop("bounds"), "missing the key 'bounds'"),
        (lambda d: d.pop("goal"), "missing the key 'goal'"),
        (lambda d: d.update(start=[0.0, float("nan"), 1.0]), "finite"),
        (lambda d: d.update(start=[0.0, 1.0]), "3 numbers"),
        (lambda d: d.update(goal="up"), "list of 3 numbers"),
        (lambda d: d["blocks"][0].update(extents=[-1.5, -1, -1, -0.5, 0, 9]), "outside the bounds"),
        (lambda d: d["blocks"][1].update(extents=[1, 0, 0, 1, 0, 1]), "xmin must be below xmax"),
        (lambda d: d.update(start=[9.0, 0.0, 1.0]), "start [9.0, 0.0, 1.0] lies outside"),
        (lambda d: d.update(blocks={"a": 1}), "'blocks' must be a list"),
        (lambda d: d["bounds"].pop("extents"), "'extents'"),
        (lambda d: d["blocks"][0].update(color=[1, True, 0]), "numbers"),
    ],
)
def test_malformed_documents_are_rejected_with_a_named_value(mutate, message):
    doc = _paper_doc()
    mutate(doc)
    with pytest.raises(WorldFormatError, match=message.replace("[", r"\[").replace("]", r"\]")):
        World.from_dict(doc)


def test_from_file_errors_name_the_file(tmp_path):
    with pytest.raises(QuadnavError, match="file not found"):
        World.from_file(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(QuadnavError, match=r"bad\.json.*not valid JSON"):
        World.from_file(bad)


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


def test_block_distance():
    block = Block((0, 1, 0, 1, 0, 1))
    assert block.distance_to_point((0.5, 0.5, 0.5)) == 0
    assert block.distance_to_point((2, 1, 1)) == pytest.approx(1.0)
    assert block.distance_to_point((2, 2, 2)) == pytest.approx(math.sqrt(3))
