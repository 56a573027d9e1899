"""World generators: the paper's random blocks and procedural families, in several sizes.

This package sits above :mod:`quadnav.grid` and :mod:`quadnav.planners` (every
generated world is checked to join its start and goal by a path), while
:mod:`quadnav.worlds` holds only the world format and the paper map. A new
family is a drawing function that returns a :class:`Layout`;
:func:`layout_family` makes it a generator and :func:`register_family` adds it
to :data:`FAMILIES`.

>>> from quadnav.worldgen import FAMILIES, generate_world, world_suite
>>> "random" in FAMILIES
True
>>> generate_world("random", "paper", seed=3) == generate_world("random", "paper", seed=3)
True
"""

from quadnav.worldgen.families import (
    FAMILIES,
    FamilyGenerator,
    generate_world,
    register_family,
    world_suite,
)
from quadnav.worldgen.layout import Layout, layout_family
from quadnav.worldgen.random_blocks import random_block
from quadnav.worldgen.sizes import SIZES, WorldSize, resolve_size

__all__ = [
    "FAMILIES",
    "SIZES",
    "FamilyGenerator",
    "Layout",
    "WorldSize",
    "generate_world",
    "layout_family",
    "random_block",
    "register_family",
    "resolve_size",
    "world_suite",
]
