"""The result of a D* Lite run: what the robot travelled and what planning cost."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadnav.planners.result import PlanResult

__all__ = ["DStarLiteResult"]


@dataclass(frozen=True, eq=False)
class DStarLiteResult:
    """A navigation run of D* Lite through a world it discovers as it goes.

    The travelled path and the full-knowledge optimum are two :class:`PlanResult`;
    the path attributes of ``travelled`` (``voxel_path``, ``metric_path``, ``cost``,
    ``cost_m``, ``nodes_expanded``, ``time_s``, ``planner``, ``num_steps``) are
    readable on this result too.

    Attributes
    ----------
    travelled
        The voxels the robot travelled, start first (goal last when reached;
        collisions add no voxel), with the exact start and goal points at the ends of
        the metric path when given. ``nodes_expanded`` counts the vertices expanded
        over the whole run (g changed), the first search included; ``time_s`` is the
        planning time over the run, s: Initialize, edge repairs, every
        ComputeShortestPath and move choice (sensing and bookkeeping excluded).
    optimal
        The A* path with full knowledge of the map (empty with cost ∞ if none).
    replans
        Number of times the known map changed and ComputeShortestPath ran again
        (the first search is not counted).
    collisions
        Moves into unknown occupied voxels (they reveal that voxel).
    reached_goal
        Whether the robot reached the goal (False only when ``max_steps`` ran out).
    sensor, sensor_range
        Sensor model and its range ``R`` in voxels.
    heuristic
        ``"euclidean"`` or ``"octile"``.
    """

    travelled: PlanResult
    optimal: PlanResult
    replans: int
    collisions: int
    reached_goal: bool
    sensor: str
    sensor_range: int
    heuristic: str = "euclidean"

    @property
    def voxel_path(self) -> np.ndarray:
        """``(n, 3)`` int64 voxels travelled (see :attr:`travelled`)."""
        return self.travelled.voxel_path

    @property
    def metric_path(self) -> np.ndarray:
        """``(n, 3)`` metric points travelled, m."""
        return self.travelled.metric_path

    @property
    def cost(self) -> float:
        """Travelled length in voxels."""
        return self.travelled.cost

    @property
    def cost_m(self) -> float:
        """Travelled length along :attr:`metric_path`, m."""
        return self.travelled.cost_m

    @property
    def nodes_expanded(self) -> int:
        """Vertices expanded over the whole run."""
        return self.travelled.nodes_expanded

    @property
    def time_s(self) -> float:
        """Planning time over the run, s."""
        return self.travelled.time_s

    @property
    def planner(self) -> str:
        """``"dstar-lite"``."""
        return self.travelled.planner

    @property
    def num_steps(self) -> int:
        """Number of moves travelled."""
        return self.travelled.num_steps

    @property
    def optimal_cost(self) -> float:
        """Shortest path length with full knowledge of the map, voxels (∞ if none)."""
        return self.optimal.cost

    @property
    def optimal_voxel_path(self) -> np.ndarray:
        """The full-knowledge A* path, voxels."""
        return self.optimal.voxel_path

    @property
    def optimal_metric_path(self) -> np.ndarray:
        """The full-knowledge A* path, m."""
        return self.optimal.metric_path

    @property
    def cost_ratio(self) -> float:
        """``cost / optimal_cost``: 1.0 when the optimum is 0 (start = goal), nan when
        ``max_steps`` stopped the robot before the goal (no travelled path to compare)."""
        if not self.reached_goal:
            return math.nan
        if self.optimal.cost == 0.0:
            return 1.0
        return self.travelled.cost / self.optimal.cost

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready description: the keys of
        :meth:`~quadnav.planners.PlanResult.to_dict` plus the D* Lite fields."""
        return {
            **self.travelled.to_dict(),
            "sensor": self.sensor,
            "sensor_range": self.sensor_range,
            "heuristic": self.heuristic,
            "reached_goal": self.reached_goal,
            "replans": self.replans,
            "collisions": self.collisions,
            "optimal_cost_voxels": self.optimal.cost,
            "cost_ratio": self.cost_ratio,
            "optimal_voxel_path": self.optimal.voxel_path.tolist(),
            "optimal_path": self.optimal.metric_path.tolist(),
        }
