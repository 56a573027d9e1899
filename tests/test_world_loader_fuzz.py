"""Fuzzing the world loader: whatever JSON it is given, only quadnav's own errors escape.

``World.from_dict`` and ``World.from_file`` see generated documents, valid and
invalid: worlds with a field mutated, nested junk, integers past a float's range
(10^400), deep nesting, wrong types. Each either loads a world that survives a
JSON round trip, or raises a :class:`~quadnav.errors.QuadnavError` subclass with
a one-line message (the CLI prints it, exit code 2). Anything else (a
``TypeError``, ``OverflowError``, ``RecursionError``) is a bug.
"""

from __future__ import annotations

import json
import math
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadnav.errors import QuadnavError, QuadnavWarning
from quadnav.worlds import World

_SETTINGS = settings(max_examples=300, deadline=None, derandomize=True,
                     suppress_health_check=[HealthCheck.too_slow])

huge_ints = st.sampled_from([10**400, -(10**400), 2**1024, 10**308 * 10])
numbers = st.one_of(
    st.integers(-10, 10),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-20, 20),
    huge_ints,
)
scalars = st.one_of(st.none(), st.booleans(), numbers, st.text(max_size=5))
junk = st.recursive(scalars, lambda children: st.one_of(
    st.lists(children, max_size=4),
    st.dictionaries(st.text(max_size=6), children, max_size=4),
), max_leaves=20)


def _extents(lo: float = -5, hi: float = 5) -> st.SearchStrategy[list[float]]:
    return st.lists(st.floats(lo, hi), min_size=6, max_size=6)


def _valid_world() -> st.SearchStrategy[dict]:
    # a new dict per example: the mutations below must not reach the next example
    bounds = st.builds(lambda: {"extents": [0.0, 5.0, 0.0, 4.0, 0.0, 2.0]})
    block = st.fixed_dictionaries({"extents": _extents(-1, 6)},
                                  optional={"color": st.lists(st.floats(0, 1), min_size=3,
                                                              max_size=3)})
    point = st.lists(st.floats(0.1, 1.9), min_size=3, max_size=3)
    return st.fixed_dictionaries(
        {"bounds": bounds, "blocks": st.lists(block, max_size=4)},
        optional={"start": point, "goal": point, "family": st.text(max_size=8)})


@st.composite
def mutated_world(draw: st.DrawFn) -> dict:
    """A valid-looking world with one or more values replaced by junk."""
    world = draw(_valid_world())
    for _ in range(draw(st.integers(1, 3))):
        key = draw(st.sampled_from(["bounds", "blocks", "start", "goal", "family",
                                    "bounds.extents", "block.extents", "block.color",
                                    "bounds.extents[i]", "block.extents[i]", "start[i]"]))
        value = draw(junk)
        if key in ("bounds", "blocks", "start", "goal", "family"):
            world[key] = value
        elif key == "bounds.extents" and isinstance(world.get("bounds"), dict):
            world["bounds"]["extents"] = value
        elif key == "bounds.extents[i]" and isinstance(world.get("bounds"), dict) \
                and isinstance(world["bounds"].get("extents"), list) \
                and world["bounds"]["extents"]:
            ext = world["bounds"]["extents"]
            ext[draw(st.integers(0, len(ext) - 1))] = value
        elif key.startswith("block") and isinstance(world.get("blocks"), list) \
                and world["blocks"] and isinstance(world["blocks"][0], dict):
            block = world["blocks"][0]
            field = "color" if key == "block.color" else "extents"
            if key.endswith("[i]") and isinstance(block.get(field), list) and block[field]:
                block[field][draw(st.integers(0, len(block[field]) - 1))] = value
            else:
                block[field] = value
        elif key == "start[i]" and isinstance(world.get("start"), list) and world["start"]:
            start = world["start"]  # junk may have replaced it by a shorter list
            start[draw(st.integers(0, len(start) - 1))] = value
    return world


def _load(document: object) -> World | None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", QuadnavWarning)
        try:
            world = World.from_dict(document)
        except QuadnavError as exc:
            assert "\n" not in str(exc) and str(exc)
            return None
    return world


def _assert_sound(world: World) -> None:
    # A loaded world is finite and writes back as strict JSON that loads again.
    assert all(math.isfinite(v) for v in world.bounds)
    text = json.dumps(world.to_dict(), allow_nan=False)
    again = _load(json.loads(text))
    assert again is not None and again.bounds == world.bounds
    assert len(again.blocks) == len(world.blocks)


@_SETTINGS
@given(_valid_world())
def test_valid_worlds_load_or_raise_quadnav_errors(document):
    world = _load(document)
    if world is not None:
        _assert_sound(world)


@_SETTINGS
@given(mutated_world())
def test_mutated_worlds_raise_only_quadnav_errors(document):
    world = _load(document)
    if world is not None:
        _assert_sound(world)


@_SETTINGS
@given(junk)
def test_junk_raises_only_quadnav_errors(document):
    assert _load(document) is None or isinstance(document, dict)


@pytest.mark.parametrize("text", [
    "[" * 100_000 + "]" * 100_000,                                     # RecursionError
    '{"bounds": {"extents": [0, 1' + "0" * 400 + ', 0, 1, 0, 1]}}',      # 10^400
    '{"bounds": {"extents": [0, 1' + "0" * 5000 + ', 0, 1, 0, 1]}}',     # > 4300 digits
    '{"bounds": {"extents": [0, 1e400, 0, 1, 0, 1]}}',                   # inf
    '{"bounds": {"extents": [0, NaN, 0, 1, 0, 1]}}',
    '{"bounds": ' * 50_000 + "1" + "}" * 50_000,
    "\ufeff{}",
    "",
    "null",
])
def test_files_raise_only_quadnav_errors(tmp_path, text):
    path = tmp_path / "w.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(QuadnavError) as info:
        World.from_file(path)
    assert "\n" not in str(info.value)


@_SETTINGS
@given(st.one_of(mutated_world(), junk))
def test_files_of_generated_json_raise_only_quadnav_errors(tmp_path_factory, document):
    path = tmp_path_factory.mktemp("fuzz") / "w.json"
    path.write_text(json.dumps(document))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", QuadnavWarning)
        try:
            World.from_file(path)
        except QuadnavError as exc:
            assert "\n" not in str(exc)
