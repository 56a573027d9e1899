"""Measures of a generated world's structure (what random blocks rarely have)."""

from __future__ import annotations

import numpy as np

from quadnav.grid import VoxelGrid
from quadnav.planners.astar import NEIGHBOR_OFFSETS
from quadnav.worlds import World

__all__ = ["greedy_is_stuck"]


def greedy_is_stuck(world: World) -> bool:
    """Whether moving to the free neighbour nearest the goal (on the paper's grid) ends
    in a local minimum before the goal: a trap for a greedy, map-less robot."""
    grid = VoxelGrid.from_world(world)
    start, goal = (grid.point_to_index(p) for p in world.endpoints())
    here = start
    while not np.array_equal(here, goal):
        near = here + NEIGHBOR_OFFSETS
        near = near[np.all((near >= 0) & (near < grid.shape), axis=1)]
        near = near[~grid.occupied[tuple(near.T)]]
        distance = np.linalg.norm(near - goal, axis=1)
        if distance.min() >= np.linalg.norm(here - goal):
            return True
        here = near[np.argmin(distance)]
    return False
