"""Planners on the voxel grid: A* and Dijkstra with full knowledge of the map."""

from quadnav.planners.astar import astar, dijkstra, path_cost, search_occupancy
from quadnav.planners.result import PlanResult

__all__ = ["PlanResult", "astar", "dijkstra", "path_cost", "search_occupancy"]
