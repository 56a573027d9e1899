"""The registry of world families, and the two entry points that use it.

A family is a function ``(size, rng, *, max_tries) -> World`` that draws one
world of a :class:`~quadnav.worldgen.sizes.WorldSize` from a
:class:`numpy.random.Generator`, checks it (start and goal free and joined by a
path on the paper's 0.25 m grid with a 0.2 m margin) and raises
:class:`~quadnav.errors.InfeasibleWorldError` once ``max_tries`` draws fail.

>>> world = generate_world("random", "paper", seed=0)
>>> world.family, len(world.blocks)
('random', 4)
>>> [w.family for w in world_suite(2, "random", "medium", seed=1)]
['random', 'random']
"""

from __future__ import annotations

from dataclasses import replace
from typing import Protocol

import numpy as np

from quadnav.errors import InfeasibleWorldError, QuadnavError
from quadnav.worldgen.indoor import draw_floors, draw_maze, draw_traps, draw_walls
from quadnav.worldgen.layout import layout_family
from quadnav.worldgen.outdoor import draw_clutter, draw_forest
from quadnav.worldgen.random_blocks import random_family
from quadnav.worldgen.sizes import WorldSize, resolve_size
from quadnav.worlds import World

__all__ = ["FAMILIES", "FamilyGenerator", "generate_world", "register_family", "world_suite"]

DEFAULT_MAX_TRIES = 1000


class FamilyGenerator(Protocol):
    """Draws one checked world of ``size`` from ``rng`` within ``max_tries`` tries."""

    def __call__(
        self, size: WorldSize, rng: np.random.Generator, *, max_tries: int = DEFAULT_MAX_TRIES
    ) -> World: ...


FAMILIES: dict[str, FamilyGenerator] = {
    "random": random_family,
    "walls": layout_family(draw_walls, "walls"),
    "traps": layout_family(draw_traps, "traps"),
    "floors": layout_family(draw_floors, "floors", min_size_m=(3.0, 2.0, 2.0)),
    "forest": layout_family(draw_forest, "forest"),
    "clutter": layout_family(draw_clutter, "clutter"),
    "maze": layout_family(draw_maze, "maze"),
}
"""Family name → generator. :func:`register_family` adds one; a drawing function
becomes a generator through :func:`~quadnav.worldgen.layout.layout_family`.

- ``random``: the paper's square pillars (:func:`~quadnav.worldgen.random_block`).
- ``walls``: walls across the way with narrow doors and windows.
- ``traps``: U-shaped traps and pockets opening towards the start (dead ends).
- ``floors``: stacked levels joined by vertical shafts.
- ``forest``: dense thin poles, fallen logs, branches.
- ``clutter``: large fields of mixed boxes, on the floor, floating and hanging.
- ``maze``: a maze of full-height walls, with a few loops.
"""


def register_family(name: str, generator: FamilyGenerator) -> None:
    """Add a family under ``name`` (an error if the name is taken)."""
    if not name or not isinstance(name, str):
        raise QuadnavError(f"a family name must be a non-empty string, got {name!r}")
    if name in FAMILIES:
        raise QuadnavError(f"world family {name!r} is already registered")
    FAMILIES[name] = generator


def _family(name: str) -> FamilyGenerator:
    if name not in FAMILIES:
        raise InfeasibleWorldError(
            f"unknown world family {name!r}; expected one of {sorted(FAMILIES)}"
        )
    return FAMILIES[name]


def _check_seed(seed: object) -> None:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InfeasibleWorldError(
            f"seed must be an integer >= 0 or a numpy Generator, got {seed!r}")


def generate_world(
    family: str = "random",
    size: str | WorldSize = "paper",
    seed: int | np.random.Generator = 0,
    *,
    max_tries: int = DEFAULT_MAX_TRIES,
) -> World:
    """One world of ``family`` and ``size`` (a name in ``SIZES`` or ``"WxDxH"`` in m).

    All randomness comes from ``seed`` (an integer or a
    :class:`numpy.random.Generator`): the same seed gives the same world. The
    world's ``family`` is ``family``; its name is ``FAMILY-SIZE-SEED``.
    """
    generator = _family(family)
    spec = resolve_size(size)
    if not isinstance(max_tries, int | np.integer) or max_tries < 1:
        raise InfeasibleWorldError(f"max_tries must be an integer >= 1, got {max_tries!r}")
    if not isinstance(seed, np.random.Generator):
        _check_seed(seed)
    rng = np.random.default_rng(seed)
    world = generator(spec, rng, max_tries=int(max_tries))
    label = "rng" if isinstance(seed, np.random.Generator) else str(seed)
    return replace(world, family=family, name=f"{family}-{spec.name}-{label}")


def world_suite(
    count: int,
    family: str = "random",
    size: str | WorldSize = "paper",
    seed: int = 0,
    *,
    max_tries: int = DEFAULT_MAX_TRIES,
) -> list[World]:
    """``count`` worlds of one family and size, the same for the same ``seed``.

    World ``i`` comes from its own child of ``numpy.random.SeedSequence(seed)``, so
    the first worlds of a longer suite equal those of a shorter one; it is named
    ``FAMILY-SIZE-SEED-i``.

    >>> a, b = world_suite(2, seed=1), world_suite(3, seed=1)[:2]
    >>> a == b
    True
    """
    generator = _family(family)
    spec = resolve_size(size)
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 0:
        raise QuadnavError(f"suite size must be an integer >= 0, got {count!r}")
    _check_seed(seed)
    children = np.random.SeedSequence(seed).spawn(int(count))
    return [
        replace(
            generator(spec, np.random.default_rng(child), max_tries=max_tries),
            family=family, name=f"{family}-{spec.name}-{seed}-{i}",
        )
        for i, child in enumerate(children)
    ]
