"""Planners on the voxel grid: A* and Dijkstra with full knowledge of the map, and D* Lite
with the learner's limited perception."""

from quadnav.planners.astar import astar, cost_to_go, dijkstra, path_cost, search_occupancy
from quadnav.planners.dstar_lite import DStarLite, DStarLiteResult, SensorModel, dstar_lite
from quadnav.planners.result import PlanResult

__all__ = [
    "DStarLite",
    "DStarLiteResult",
    "PlanResult",
    "SensorModel",
    "astar",
    "cost_to_go",
    "dijkstra",
    "dstar_lite",
    "path_cost",
    "search_occupancy",
]
