"""Worlds: the paper map, JSON round trips, validation, RotorPy's documents and loader."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadnav.errors import (
    MissingEndpointError,
    NoPathError,
    QuadnavError,
    QuadnavWarning,
    WorldFormatError,
)
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen import random_block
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
        (lambda d: d.update(start=[0.0, float("nan"), 1.0]), "finite"),
        (lambda d: d.update(start=[0.0, 1.0]), "3 numbers"),
        (lambda d: d.update(goal="up"), "list of 3 numbers"),
        (lambda d: d["blocks"][1].update(extents=[1, 0, 0, 1, 0, 1]),
         "xmin must be at most xmax"),
        (lambda d: d["bounds"].update(extents=[0, 0, 0, 1, 0, 1]), "xmin must be below xmax"),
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


def test_a_block_of_no_thickness_is_a_sheet_the_margin_inflates():
    # RotorPy's worlds may hold a block whose min equals its max along an axis.
    sheet = World.from_dict({"bounds": {"extents": [0, 6, 0, 5, 0, 3]},
                             "blocks": [{"extents": [3, 3, 0, 5, 0, 3]}]})
    grid = VoxelGrid.from_world(sheet)
    # x = 3 m is the face between voxels 11 and 12; the 0.2 m margin reaches only them.
    assert grid.occupied[11:13].all() and not grid.occupied[:11].any()
    assert not grid.occupied[13:].any()
    with pytest.raises(NoPathError):  # the sheet spans the world: nothing gets across
        astar(grid, grid.check_free_point((1, 2.5, 1.5), "start"),
              grid.check_free_point((5, 2.5, 1.5), "goal"))
    # A block that clipping flattens (it only touches the bounds from outside) still
    # has no part inside and is dropped, with the warning; a sheet inside is kept.
    with pytest.warns(QuadnavWarning, match=r"block \[1\] dropped"):
        touching = World.from_dict({"bounds": {"extents": [0, 6, 0, 5, 0, 3]}, "blocks": [
            {"extents": [3, 3, 0, 5, 0, 3]}, {"extents": [6, 7, 0, 5, 0, 3]}]})
    assert [b.extents for b in touching.blocks] == [(3.0, 3.0, 0.0, 5.0, 0.0, 3.0)]


def test_from_file_errors_name_the_file(tmp_path):
    with pytest.raises(QuadnavError, match="file not found"):
        World.from_file(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(QuadnavError, match=r"bad\.json.*not valid JSON"):
        World.from_file(bad)


def test_block_distance():
    block = Block((0, 1, 0, 1, 0, 1))
    assert block.distance_to_point((0.5, 0.5, 0.5)) == 0
    assert block.distance_to_point((2, 1, 1)) == pytest.approx(1.0)
    assert block.distance_to_point((2, 2, 2)) == pytest.approx(math.sqrt(3))


# ------------------------------------------------- worlds as RotorPy writes them
# The worlds shipped in RotorPy's repository (rotorpy/worlds/*.json; the wheel
# installs none) have no start or goal and bounds from z = -0.5, with thin
# pillars standing from -0.5 m: double_pillar.json is this one.
DOUBLE_PILLAR = {
    "bounds": {"extents": [-3.5, 3.5, -5, 5, -0.5, 3]},
    "blocks": [
        {"extents": [-1.25, -1, -0.125, 0.125, -0.5, 3.0], "color": [0, 1, 0]},
        {"extents": [1, 1.25, -0.125, 0.125, -0.5, 3.0], "color": [1, 0, 0]},
    ],
}


def _installed_rotorpy_worlds() -> list[Path]:
    import rotorpy

    return sorted((Path(rotorpy.__file__).parent / "worlds").glob("*.json"))


def test_world_without_start_or_goal_loads_and_names_what_is_missing():
    world = World.from_dict(DOUBLE_PILLAR, name="double_pillar")
    assert world.start is None and world.goal is None
    assert world.lower[2] == -0.5 and len(world.blocks) == 2
    assert "start" not in world.to_dict() and "goal" not in world.to_dict()
    with pytest.raises(MissingEndpointError, match="world 'double_pillar' has no start; "
                                                   "give --start X Y Z"):
        world.endpoints()
    half = world.with_endpoints((-3.0, 0.0, 1.0), None)
    with pytest.raises(MissingEndpointError, match="has no goal; give --goal X Y Z"):
        half.endpoints()
    both = half.with_endpoints(None, (3.0, 0.0, 1.0))
    assert both.endpoints() == ((-3.0, 0.0, 1.0), (3.0, 0.0, 1.0))
    with pytest.raises(WorldFormatError, match=r"goal .* lies outside"):
        world.with_endpoints((0, 0, 1), (9.0, 0.0, 1.0))


def test_bounds_below_zero_plan_with_given_endpoints():
    world = World.from_dict(DOUBLE_PILLAR).with_endpoints((0.0, -3.0, -0.2), (0.0, 3.0, 2.5))
    grid = VoxelGrid.from_world(world)
    assert grid.shape == (28, 40, 14)
    assert np.allclose(grid.origin, [-3.5, -5.0, -0.5])
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    assert start[2] == 1 and goal[2] == 12  # -0.2 m and 2.5 m above -0.5 m
    plan = astar(grid, start, goal)
    # The pillars sit off the straight line, so the optimum is the octile distance.
    d = np.sort(np.abs(np.subtract(goal, start)))
    assert plan.cost == pytest.approx(
        (d[2] - d[1]) + math.sqrt(2) * (d[1] - d[0]) + math.sqrt(3) * d[0])


def test_missing_endpoint_at_the_grid_says_which_option_to_give():
    grid = VoxelGrid.from_world(World.from_dict(DOUBLE_PILLAR))
    with pytest.raises(MissingEndpointError, match="no goal; give --goal X Y Z"):
        grid.check_free_point(None, "goal")


def _maze_edge_document():
    # As the course simulator's test maze: a wall lying on the bounds' edge, its
    # extents 0.1 m past them.
    return {
        "bounds": {"extents": [0, 4, 0, 3, 0, 2]},
        "blocks": [
            {"extents": [-0.1, 4.1, 2.9, 3.1, 0, 2]},   # past x, past y
            {"extents": [2.0, 2.2, 0.0, 2.0, 0, 2.1]},  # past z by 0.1
            {"extents": [5.0, 6.0, 0.0, 1.0, 0, 1]},    # wholly outside
            {"extents": [1.0, 1.2, 0.0, 1.0, 0, 1]},    # inside
        ],
        "start": [0.5, 0.5, 1.0],
        "goal": [3.5, 0.5, 1.0],
    }


def test_blocks_past_the_bounds_are_clipped_and_outside_ones_dropped_with_one_warning_each():
    with pytest.warns(QuadnavWarning) as caught:
        world = World.from_dict(_maze_edge_document(), name="maze")
    messages = [str(w.message) for w in caught]
    assert len(messages) == 2
    assert messages[0].startswith("world 'maze': 2 blocks [0, 1] clipped to the bounds")
    assert "by up to 0.1 m" in messages[0]
    assert messages[1].startswith("world 'maze': block [2] dropped: wholly outside")
    assert all("\n" not in m for m in messages)
    assert [b.extents for b in world.blocks] == [
        (0.0, 4.0, 2.9, 3.0, 0.0, 2.0),
        (2.0, 2.2, 0.0, 2.0, 0.0, 2.0),
        (1.0, 1.2, 0.0, 1.0, 0.0, 1.0),
    ]
    # The clipped world is a valid one: it writes and reads back without warnings.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert World.from_dict(world.to_dict(), name="maze") == world


_coordinate = st.floats(-2.0, 4.0, allow_nan=False).map(lambda v: round(v, 2))


@given(boxes=st.lists(st.tuples(*[_coordinate] * 6), max_size=6))
def test_clipping_keeps_each_block_s_part_inside_the_bounds(boxes):
    bounds = (0.0, 2.0, 0.0, 1.5, -0.5, 1.0)
    extents = [tuple(v for k in range(3) for v in sorted(b[2 * k: 2 * k + 2])) for b in boxes]
    extents = [e for e in extents if all(e[2 * k] < e[2 * k + 1] for k in range(3))]
    doc = {"bounds": {"extents": list(bounds)}, "blocks": [{"extents": list(e)} for e in extents]}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        world = World.from_dict(doc)
    expected = []
    for e in extents:
        cut = tuple(max(e[i], bounds[i]) if i % 2 == 0 else min(e[i], bounds[i]) for i in range(6))
        if all(cut[2 * k] < cut[2 * k + 1] for k in range(3)):
            expected.append(cut)
    assert [b.extents for b in world.blocks] == expected
    dropped = len(extents) - len(expected)
    clipped = sum(1 for e in extents if e not in expected) - dropped
    # One warning for the clipped blocks, one for the dropped, none when neither.
    assert len(caught) == (clipped > 0) + (dropped > 0)
    assert all(issubclass(w.category, QuadnavWarning) for w in caught)


def test_blocks_inside_the_bounds_give_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        World.from_dict(paper_world().to_dict())
        World.from_dict(DOUBLE_PILLAR)


def test_a_block_touching_the_bounds_from_outside_is_dropped():
    doc = {"bounds": {"extents": [0, 1, 0, 1, 0, 1]},
           "blocks": [{"extents": [1.0, 1.5, 0, 1, 0, 1]}]}
    with pytest.warns(QuadnavWarning, match=r"block \[0\] dropped"):
        assert World.from_dict(doc).blocks == ()


def test_family_round_trips_and_is_checked():
    world = World.from_dict({**paper_world().to_dict(), "family": "walls"})
    assert world.family == "walls" and world.to_dict()["family"] == "walls"
    assert "family" not in paper_world().to_dict()
    with pytest.raises(WorldFormatError, match="'family' must be a string"):
        World.from_dict({**paper_world().to_dict(), "family": 3})


@pytest.mark.parametrize("with_endpoints", [True, False], ids=["endpoints", "rotorpy-style"])
def test_rotorpy_loader_reads_what_quadnav_writes_and_back(tmp_path, with_endpoints):
    from rotorpy.world import World as RotorpyWorld

    world = random_block(seed=4)
    if not with_endpoints:
        world = World(world.bounds, world.blocks, name=world.name, family=world.family)
    path = tmp_path / "quadnav.json"
    world.to_file(path)
    theirs = RotorpyWorld.from_file(str(path))
    assert np.allclose(theirs.world["bounds"]["extents"], world.bounds)
    assert [list(b["extents"]) for b in theirs.world["blocks"]] == [
        list(b.extents) for b in world.blocks]
    # RotorPy's own geometry of the file agrees with quadnav's of the world.
    probe = np.random.default_rng(0).uniform(world.lower, world.upper, size=(50, 3))
    _, distances = theirs.closest_points(probe)
    assert distances == pytest.approx([world.distance_to_blocks(p) for p in probe])
    assert theirs.min_dist_boundary(probe) == pytest.approx(
        [world.distance_to_bounds(p) for p in probe])
    # Back: quadnav reads RotorPy's world object (its dict holds numpy arrays).
    assert World.from_rotorpy(theirs, name=world.name) == world


def test_quadnav_reads_rotorpy_generated_worlds(tmp_path):
    from rotorpy.world import World as RotorpyWorld

    forest = RotorpyWorld.grid_forest(n_rows=3, n_cols=4, width=0.5, height=3.0, spacing=2.0)
    world = World.from_rotorpy(forest, name="grid_forest")  # numpy scalars in its dict
    assert world.bounds == (0.0, 6.5, 0.0, 4.5, 0.0, 3.0) and len(world.blocks) == 12
    assert world.start is None
    forest.to_file(str(tmp_path / "grid_forest.json"))
    assert World.from_file(tmp_path / "grid_forest.json") == world
    empty = World.from_rotorpy(RotorpyWorld.empty((-1, 1, -1, 1, -0.5, 2)))
    assert empty.blocks == () and empty.size_m == (2.0, 2.0, 2.5)
    assert World.from_rotorpy(RotorpyWorld(DOUBLE_PILLAR)) == World.from_dict(DOUBLE_PILLAR)


@pytest.mark.skipif(not _installed_rotorpy_worlds(),
                    reason="the installed rotorpy ships no world JSON files")
@pytest.mark.parametrize("path", _installed_rotorpy_worlds(), ids=lambda p: p.stem)
def test_reads_every_world_file_shipped_with_rotorpy(path):  # pragma: no cover - absent today
    world = World.from_file(path)
    assert world.blocks and world.name == path.stem
