"""Typed results shared by the planners."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanResult"]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planned path on a voxel grid.

    Attributes
    ----------
    voxel_path
        ``(n, 3)`` int64 voxel indices from start to goal, both included.
    metric_path
        ``(n, 3)`` metric points, m: voxel centres, with the exact start and goal
        points at the two ends when they were given.
    cost
        Path length in voxels (sum of step lengths 1, √2, √3).
    cost_m
        Path length along ``metric_path`` in m.
    nodes_expanded
        Number of voxels popped from the open list and expanded.
    time_s
        Wall time of the search, s.
    planner
        Name of the planner that produced it.
    """

    voxel_path: np.ndarray
    metric_path: np.ndarray
    cost: float
    cost_m: float
    nodes_expanded: int
    time_s: float
    planner: str

    @property
    def num_steps(self) -> int:
        """Number of moves along the path."""
        return max(len(self.voxel_path) - 1, 0)

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready description (the ``path`` key holds the metric waypoints)."""
        return {
            "planner": self.planner,
            "cost_voxels": self.cost,
            "cost_m": self.cost_m,
            "nodes_expanded": self.nodes_expanded,
            "time_s": self.time_s,
            "voxel_path": self.voxel_path.tolist(),
            "path": self.metric_path.tolist(),
        }
