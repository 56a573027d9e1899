"""Planners on the voxel grid: A* and Dijkstra with full knowledge of the map, and D* Lite
with the learner's limited perception; their one path result, the path document and the
registry of planners by name."""

from quadnav.planners.astar import astar, cost_to_go, dijkstra, search_occupancy
from quadnav.planners.documents import path_document, read_path_document, write_path_document
from quadnav.planners.dstar_lite import DStarLite, DStarLiteResult, SensorModel, dstar_lite
from quadnav.planners.registry import (
    PLANNERS,
    Planner,
    PlanRequest,
    get_planner,
    register_planner,
    run_planner,
)
from quadnav.planners.result import PlanResult, metric_path, path_cost

__all__ = [
    "PLANNERS",
    "DStarLite",
    "DStarLiteResult",
    "PlanRequest",
    "PlanResult",
    "Planner",
    "SensorModel",
    "astar",
    "cost_to_go",
    "dijkstra",
    "dstar_lite",
    "get_planner",
    "metric_path",
    "path_cost",
    "path_document",
    "read_path_document",
    "register_planner",
    "run_planner",
    "search_occupancy",
    "write_path_document",
]
