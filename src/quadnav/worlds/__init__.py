"""Worlds: the paper map, the RotorPy / flightsim JSON format, the random generator, suites.

:mod:`quadnav.worlds.world` holds :class:`World`, :class:`Block` and the paper's
map; :mod:`quadnav.worlds.generator` the paper's ``random_block`` generator and
the deterministic suites of three sizes.
"""

from quadnav.worlds.generator import SIZES, WorldSize, random_block, world_suite
from quadnav.worlds.world import Block, World, paper_world

__all__ = [
    "SIZES",
    "Block",
    "World",
    "WorldSize",
    "paper_world",
    "random_block",
    "world_suite",
]
