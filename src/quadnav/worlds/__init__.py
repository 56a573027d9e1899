"""Worlds: axis-aligned boxes in bounds, the RotorPy / flightsim JSON format, the paper map.

:mod:`quadnav.worlds.world` holds :class:`World`, :class:`Block` and the paper's
map. This package imports neither the grid nor the planners; the generators
(the paper's random blocks, the procedural families, suites) live in
:mod:`quadnav.worldgen`, above them.
"""

from quadnav.worlds.world import Block, Extents, Point, World, paper_world

__all__ = ["Block", "Extents", "Point", "World", "paper_world"]
