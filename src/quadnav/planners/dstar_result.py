"""The result of a D* Lite run: what the robot travelled and what planning cost."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DStarLiteResult"]


@dataclass(frozen=True, eq=False)
class DStarLiteResult:
    """A navigation run of D* Lite through a world it discovers as it goes.

    Attributes
    ----------
    voxel_path
        ``(n, 3)`` int64 voxels the robot travelled, start first (goal last when
        reached); collisions do not add a voxel.
    metric_path
        ``(n, 3)`` metric points, m: voxel centres, with the exact start and goal
        points at the ends when they were given.
    cost
        Travelled length in voxels (sum of step lengths 1, √2, √3).
    cost_m
        Travelled length along ``metric_path``, m.
    optimal_cost
        Shortest path length with full knowledge of the map (A*), voxels (∞ if none).
    cost_ratio
        ``cost / optimal_cost`` (1.0 when the robot knew the whole map; nan when
        ``max_steps`` stopped the robot before the goal).
    optimal_voxel_path, optimal_metric_path
        The A* path with full knowledge (voxels; m).
    replans
        Number of times the known map changed and ComputeShortestPath ran again
        (the first search is not counted).
    collisions
        Moves into unknown occupied voxels (they reveal that voxel).
    nodes_expanded
        Vertices expanded over the whole run (g changed), the first search included.
    time_s
        Planning time over the run, s: Initialize, edge repairs, every
        ComputeShortestPath and move choice; sensing and bookkeeping excluded.
    reached_goal
        Whether the robot reached the goal (False only when ``max_steps`` ran out).
    sensor, sensor_range
        Sensor model and its range ``R`` in voxels.
    heuristic
        ``"euclidean"`` or ``"octile"``.
    """

    voxel_path: np.ndarray
    metric_path: np.ndarray
    cost: float
    cost_m: float
    optimal_cost: float
    cost_ratio: float
    optimal_voxel_path: np.ndarray
    optimal_metric_path: np.ndarray
    replans: int
    collisions: int
    nodes_expanded: int
    time_s: float
    reached_goal: bool
    sensor: str
    sensor_range: int
    heuristic: str = "euclidean"
    planner: str = "dstar-lite"

    @property
    def num_steps(self) -> int:
        """Number of moves travelled."""
        return max(len(self.voxel_path) - 1, 0)

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready description: the keys of
        :meth:`~quadnav.planners.PlanResult.to_dict` plus the D* Lite fields."""
        return {
            "planner": self.planner,
            "cost_voxels": self.cost,
            "cost_m": self.cost_m,
            "nodes_expanded": self.nodes_expanded,
            "time_s": self.time_s,
            "voxel_path": self.voxel_path.tolist(),
            "path": self.metric_path.tolist(),
            "sensor": self.sensor,
            "sensor_range": self.sensor_range,
            "heuristic": self.heuristic,
            "reached_goal": self.reached_goal,
            "replans": self.replans,
            "collisions": self.collisions,
            "optimal_cost_voxels": self.optimal_cost,
            "cost_ratio": self.cost_ratio,
            "optimal_voxel_path": self.optimal_voxel_path.tolist(),
            "optimal_path": self.optimal_metric_path.tolist(),
        }
