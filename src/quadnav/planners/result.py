"""The one path result of the planners, and the helper that makes its metric path."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadnav.grid import VoxelGrid

__all__ = ["PlanResult", "metric_path", "path_cost"]


def path_cost(voxel_path: np.ndarray) -> float:
    """Length in voxels of a voxel path (sum of its step lengths)."""
    steps = np.diff(np.asarray(voxel_path, dtype=float), axis=0)
    return float(np.linalg.norm(steps, axis=1).sum())


def metric_path(
    grid: VoxelGrid,
    voxel_path: np.ndarray,
    start_point: Sequence[float] | None = None,
    goal_point: Sequence[float] | None = None,
) -> tuple[np.ndarray, float]:
    """The metric points of a voxel path and their length: ``(points_m, cost_m)``.

    The points are the voxel centres, with ``start_point`` in place of the first and
    ``goal_point`` in place of the last when given (the world's exact start and
    goal; pass ``goal_point`` only when the path ends in the goal voxel). An empty
    path gives ``(0, 3)`` points and length 0.

    >>> import numpy as np
    >>> grid = VoxelGrid(np.zeros((4, 1, 1), dtype=bool), np.zeros(3), 1.0)
    >>> voxels = np.array([[0, 0, 0], [1, 0, 0]])
    >>> points, cost_m = metric_path(grid, voxels, goal_point=(2.0, 0.5, 0.5))
    >>> points.tolist(), cost_m
    ([[0.5, 0.5, 0.5], [2.0, 0.5, 0.5]], 1.5)
    """
    voxels = np.asarray(voxel_path, dtype=np.int64).reshape(-1, 3)
    points = grid.index_to_point(voxels).astype(float).reshape(-1, 3)
    if len(points):
        if start_point is not None:
            points[0] = start_point
        if goal_point is not None:
            points[-1] = goal_point
    return points, float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planned path on a voxel grid.

    Attributes
    ----------
    voxel_path
        ``(n, 3)`` int64 voxel indices from start to goal, both included.
    metric_path
        ``(n, 3)`` metric points, m: voxel centres, with the exact start and goal
        points at the two ends when they were given (:func:`metric_path`).
    cost
        Path length in voxels (sum of step lengths 1, √2, √3).
    cost_m
        Path length along ``metric_path`` in m.
    nodes_expanded
        Number of voxels popped from the open list and expanded (0 for a path no
        search produced, such as a learner's).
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

    @classmethod
    def from_voxels(
        cls,
        grid: VoxelGrid,
        voxel_path: np.ndarray,
        planner: str,
        *,
        cost: float | None = None,
        start_point: Sequence[float] | None = None,
        goal_point: Sequence[float] | None = None,
        nodes_expanded: int = 0,
        time_s: float = 0.0,
    ) -> PlanResult:
        """The result for a voxel path: its metric path by :func:`metric_path`, and
        ``cost`` (default: :func:`path_cost` of the voxels)."""
        voxels = np.asarray(voxel_path, dtype=np.int64).reshape(-1, 3)
        points, cost_m = metric_path(grid, voxels, start_point, goal_point)
        return cls(voxels, points, path_cost(voxels) if cost is None else float(cost), cost_m,
                   int(nodes_expanded), float(time_s), planner)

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
