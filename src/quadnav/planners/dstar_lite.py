"""D* Lite: navigation in unknown terrain with the learner's limited perception.

D* Lite (S. Koenig and M. Likhachev, "D* Lite", AAAI 2002; the optimised
version of their Fig. 4) under the freespace assumption: the robot starts
knowing only its sensor's first reading, treats every unknown voxel as free,
moves one voxel at a time to ``argmin_{s'} c(s_start, s') + g(s')``, learns
occupancy only from what its sensor returns and, whenever the known map
changes, repairs ``g`` and ``rhs`` around the newly occupied voxels and runs
``ComputeShortestPath`` again instead of planning from scratch. Ties in the move
go to the first neighbour in :data:`~quadnav.planners.astar.NEIGHBOR_OFFSETS`
order. The goal is unreachable once ``rhs(s_start) = ∞``: the test of Fig. 4,
whose ComputeShortestPath stops with ``g(s_start)`` possibly still ∞.

The 26-connected grid, step costs 1, √2, √3 voxels and the heuristics (the
Euclidean distance by default, or the tighter 3D octile distance) are those of
:func:`~quadnav.planners.astar`. The procedures themselves are
numba kernels in :mod:`quadnav.planners._dstar_core`; :class:`DStarLite`
holds their state and :func:`dstar_lite` is the paper's ``Main()``.

Sensors (:class:`SensorModel`):

- ``rays14``: the learner's 14 rays (:meth:`~quadnav.sensing.RaySensor.seen_voxels`)
  reveal the first occupied voxel along each ray; a move into an unknown
  occupied voxel (a face diagonal no ray covers) collides, leaves the robot
  where it is and reveals that voxel.
- ``sphere``: every voxel within ``R`` voxels (Euclidean) of the robot.
- ``full``: the whole map from the start (D* Lite is then one backward A*).

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.worlds import paper_world
>>> grid = VoxelGrid.from_world(paper_world())
>>> result = dstar_lite(grid, (2, 2, 2), (16, 8, 6), sensor="rays14")
>>> result.reached_goal, round(result.cost, 2), round(result.cost_ratio, 3), result.replans
(True, 20.29, 1.072, 19)
>>> round(dstar_lite(grid, (2, 2, 2), (16, 8, 6), sensor="full").cost_ratio, 9)
1.0
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from quadnav.errors import NoPathError, QuadnavError
from quadnav.grid import IndexLike, VoxelGrid
from quadnav.planners import _dstar_core as core
from quadnav.planners.astar import HEURISTICS, NEIGHBOR_OFFSETS, search_occupancy
from quadnav.planners.dstar_result import DStarLiteResult
from quadnav.planners.result import PlanResult
from quadnav.processes import one_numba_thread
from quadnav.sensing import PAPER_RAY_RANGE, RaySensor

__all__ = ["SENSORS", "DStarLite", "DStarLiteResult", "SensorModel", "dstar_lite", "warm_up"]

SENSORS: tuple[str, ...] = ("rays14", "sphere", "full")
"""Sensor models by name."""

Voxel = tuple[int, int, int]
ReplanCallback = Callable[[np.ndarray, Voxel, float], None]
"""``on_replan(known_occupied, s_start, rhs_start)``, called after every search."""


class SensorModel:
    """What the robot perceives of the true occupancy from a voxel.

    Parameters
    ----------
    grid
        The true occupancy.
    kind
        ``"rays14"``, ``"sphere"`` or ``"full"`` (see the module docstring).
    max_range
        Ray length or sphere radius ``R`` in voxels (paper: 20); ignored by ``full``.
    """

    def __init__(self, grid: VoxelGrid, kind: str = "rays14",
                 max_range: int = PAPER_RAY_RANGE) -> None:
        if kind not in SENSORS:
            raise QuadnavError(f"unknown sensor {kind!r}; expected one of {list(SENSORS)}")
        if not 1 <= int(max_range) <= 255 or int(max_range) != max_range:
            raise QuadnavError(f"sensor range must be an integer in 1..255 voxels, "
                               f"got {max_range!r}")
        self.grid = grid
        self.kind = kind
        self.max_range = int(max_range)
        if kind == "rays14":
            self._rays = RaySensor(grid, self.max_range)
        elif kind == "sphere":
            r = self.max_range
            axis = np.arange(-r, r + 1)
            cube = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
            self._ball = cube[(cube**2).sum(axis=1) <= r * r]
        else:
            self._all = np.argwhere(grid.occupied).astype(np.int64)

    def occupied_seen(self, index: IndexLike) -> np.ndarray:
        """``(k, 3)`` int64 indices of the occupied in-grid voxels sensed from ``index``."""
        if self.kind == "rays14":
            return self._rays.seen_voxels(index)[1]
        if self.kind == "full":
            return self._all
        cells = np.asarray(index, dtype=np.int64) + self._ball
        cells = cells[np.all((cells >= 0) & (cells < np.array(self.grid.shape)), axis=1)]
        return cells[self.grid.occupied[cells[:, 0], cells[:, 1], cells[:, 2]]]


_NO_VOXELS = np.zeros((0, 3), dtype=np.int64)


class DStarLite:
    """The state of D* Lite on one grid: ``g``, ``rhs``, ``km``, ``U`` and the known map.

    Vertices ``s_start``, ``s_goal`` and ``s_last`` are flat indices of the grid
    padded by one voxel on every side, as in the kernels; :meth:`voxel` turns one
    into a voxel index and :attr:`position` gives ``s_start`` as a voxel.
    Construction runs ``Initialize()``.

    Parameters
    ----------
    shape
        Voxels per axis of the grid.
    start, goal
        Voxel indices of the robot and the goal.
    heuristic
        ``"euclidean"`` (default) or ``"octile"``; both are metrics below the true
        distance, as D* Lite's ``km`` bookkeeping requires.
    """

    def __init__(self, shape: Sequence[int], start: IndexLike, goal: IndexLike,
                 heuristic: str = "euclidean") -> None:
        if heuristic not in HEURISTICS:
            raise QuadnavError(f"unknown heuristic {heuristic!r}; "
                               f"expected one of {list(HEURISTICS)}")
        self.heuristic = heuristic
        self.shape = (int(shape[0]), int(shape[1]), int(shape[2]))
        self._padded = (self.shape[0] + 2, self.shape[1] + 2, self.shape[2] + 2)
        self._state = core.make_state(self.shape, NEIGHBOR_OFFSETS, HEURISTICS[heuristic])
        core.initialize(self._state, self._vertex(start), self._vertex(goal))

    def _vertex(self, index: IndexLike) -> int:
        x, y, z = (int(v) for v in index)
        if not (0 <= x < self.shape[0] and 0 <= y < self.shape[1] and 0 <= z < self.shape[2]):
            raise QuadnavError(f"voxel {[x, y, z]} lies outside the grid {list(self.shape)}")
        return ((x + 1) * self._padded[1] + y + 1) * self._padded[2] + z + 1

    def _interior(self, values: np.ndarray) -> np.ndarray:
        return values.reshape(self._padded)[1:-1, 1:-1, 1:-1]

    def voxel(self, s: int) -> Voxel:
        """The voxel index of vertex ``s``."""
        pz = self._padded[2]
        yz = self._padded[1] * pz
        return (s // yz - 1, (s // pz) % self._padded[1] - 1, s % pz - 1)

    @property
    def known_occupied(self) -> np.ndarray:
        """The robot's map: an ``(nx, ny, nz)`` bool view that follows what it learns."""
        return self._interior(self._state.known)

    @property
    def g(self) -> np.ndarray:
        """``g`` of every voxel, ``(nx, ny, nz)`` (a view)."""
        return self._interior(self._state.g)

    @property
    def rhs(self) -> np.ndarray:
        """``rhs`` of every voxel, ``(nx, ny, nz)`` (a view)."""
        return self._interior(self._state.rhs)

    @property
    def km(self) -> float:
        """``km``: the heuristic's offset for the moves made since Initialize()."""
        return float(self._state.km[0])

    @property
    def s_start(self) -> int:
        """The robot's vertex."""
        return int(self._state.vertices[core.START])

    @property
    def s_goal(self) -> int:
        """The goal's vertex."""
        return int(self._state.vertices[core.GOAL])

    @property
    def s_last(self) -> int:
        """The robot's vertex when ``km`` was last updated."""
        return int(self._state.vertices[core.LAST])

    @property
    def position(self) -> Voxel:
        """``s_start`` as a voxel index."""
        return self.voxel(self.s_start)

    @property
    def rhs_start(self) -> float:
        """``rhs(s_start)``: the robot's cost to the goal on the known map, voxels.

        After ComputeShortestPath of the optimised version ``g(s_start)`` may still
        be ∞ (the loop stops once ``s_start`` is not underconsistent), so the paper
        tests ``rhs(s_start) = ∞`` for "no known path"; so does this class.
        """
        return float(self._state.rhs[self._state.vertices[core.START]])

    def learn_occupied(self, voxels: np.ndarray) -> int:
        """Add ``(k, 3)`` in-grid occupied voxels to the known map and repair around them.

        When any is new: ``km += h(s_last, s_start)``, ``s_last = s_start``, and every
        changed edge updates its vertices (the paper's Main()). Returns the number
        of voxels that were not known before. Call :meth:`compute_shortest_path` next.
        """
        return int(core.update_changed_vertices(self._state, self._cells(voxels)))

    def compute_shortest_path(self) -> int:
        """ComputeShortestPath(); returns the number of vertices expanded (as
        :meth:`replan` runs it)."""
        return self.replan(_NO_VOXELS)[1]

    def replan(self, voxels: np.ndarray) -> tuple[int, int]:
        """:meth:`learn_occupied` then ComputeShortestPath() (one kernel call,
        :func:`~quadnav.planners._dstar_core.replan_in_parallel_loop`, on one of numba's
        threads): ``(voxels not known before, vertices expanded)``."""
        return self._replan(self._cells(voxels))

    def _replan(self, cells: np.ndarray) -> tuple[int, int]:
        # replan() of (k, 3) int64 voxels known to lie in the grid (the sensor's).
        counts = np.zeros(2, dtype=np.int64)
        with one_numba_thread():
            core.replan_in_parallel_loop(self._state, cells, counts)
        return int(counts[0]), int(counts[1])

    def _cells(self, voxels: np.ndarray) -> np.ndarray:
        """``voxels`` as ``(k, 3)`` int64, refused unless they are integer voxel indices
        inside the grid: the kernels do not check, and a voxel outside would mark
        another vertex of the padded layout."""
        cells = np.asarray(voxels)
        if cells.size == 0:
            return _NO_VOXELS
        if cells.dtype.kind not in "iu" or cells.ndim > 2 or cells.shape[-1] != 3:
            raise QuadnavError(f"voxels must be (k, 3) integer voxel indices, got shape "
                               f"{cells.shape} of {cells.dtype}")
        cells = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 3)
        outside = (cells < 0).any(axis=1) | (cells >= self.shape).any(axis=1)
        if outside.any():
            raise QuadnavError(f"voxel {cells[outside][0].tolist()} lies outside the grid "
                               f"of shape {list(self.shape)}")
        return cells

    def next_voxel(self) -> Voxel | None:
        """``argmin_{s'} c(s_start, s') + g(s')`` (first in offset order on ties), or
        None when ``rhs(s_start) = ∞``: no path on the known map."""
        if not math.isfinite(self.rhs_start):
            return None
        s = core.next_vertex(self._state)
        return None if s < 0 else self.voxel(int(s))

    def move_to(self, voxel: IndexLike) -> None:
        """Move the robot: ``s_start`` becomes ``voxel``."""
        self._state.vertices[core.START] = self._vertex(voxel)


def dstar_lite(
    grid: VoxelGrid,
    start: IndexLike,
    goal: IndexLike,
    *,
    sensor: str = "rays14",
    sensor_range: int = PAPER_RAY_RANGE,
    heuristic: str = "euclidean",
    start_point: Sequence[float] | None = None,
    goal_point: Sequence[float] | None = None,
    max_steps: int | None = None,
    on_replan: ReplanCallback | None = None,
) -> DStarLiteResult:
    """Navigate from ``start`` to ``goal`` by D* Lite, sensing ``grid`` as it goes.

    Parameters
    ----------
    grid
        The true occupancy, read only through the sensor (and by the final A*
        that measures the optimal cost).
    start, goal
        Voxel indices ``(i, j, k)``.
    sensor, sensor_range
        Sensor model (``"rays14"``, ``"sphere"``, ``"full"``) and its range ``R``
        in voxels (paper: 20).
    heuristic
        ``"euclidean"`` (the paper's, default) or ``"octile"`` (the exact distance
        on an empty grid: the same optimal cost at every search, far fewer
        expansions; ties may send the robot along another path).
    start_point, goal_point
        Optional metric points for the two ends of the metric path (m).
    max_steps
        Give up after this many move attempts (moves and collisions); the result
        then has ``reached_goal=False``. None: no limit (D* Lite terminates on a
        finite grid).
    on_replan
        Called as ``on_replan(known_occupied, s_start, rhs_start)`` after the first
        search and after every replan; not timed. ``known_occupied`` is the
        robot's ``(nx, ny, nz)`` map, a view that changes as the robot learns.

    Raises
    ------
    InvalidPointError
        If start or goal lies outside the grid or in an occupied voxel.
    NoPathError
        When the robot learns that the goal is unreachable: ``rhs(s_start) = ∞``.
    QuadnavError
        On an unknown sensor or heuristic, or a range outside 1..255.
    """
    s = grid.check_free(start, "start")
    t = grid.check_free(goal, "goal")
    if max_steps is not None and max_steps < 0:
        raise QuadnavError(f"max_steps must be >= 0, got {max_steps!r}")
    model = SensorModel(grid, sensor, sensor_range)
    began = time.perf_counter()
    planner = DStarLite(grid.shape, s, t, heuristic)
    planning_s = time.perf_counter() - began
    known_view = planner.known_occupied  # a view: it follows the map
    expanded = 0

    def replan(seen: np.ndarray) -> float:
        # Map change -> edge repair + ComputeShortestPath; returns the time spent, s.
        nonlocal expanded
        tic = time.perf_counter()
        expanded += planner._replan(np.ascontiguousarray(seen, dtype=np.int64))[1]
        elapsed = time.perf_counter() - tic
        if on_replan is not None:
            on_replan(known_view, planner.position, planner.rhs_start)
        return elapsed

    planning_s += replan(model.occupied_seen(s))  # the first reading and the first search
    path = [s]
    replans = collisions = attempts = 0
    while planner.s_start != planner.s_goal:
        if max_steps is not None and attempts >= max_steps:
            break
        tic = time.perf_counter()
        target = planner.next_voxel()
        planning_s += time.perf_counter() - tic
        if target is None:
            raise NoPathError(
                f"D* Lite: the goal voxel {list(t)} is unreachable from voxel "
                f"{list(path[-1])}: rhs(s_start) = inf after {len(path) - 1} moves, "
                f"{collisions} collisions and {int(known_view.sum())} occupied voxels sensed"
            )
        attempts += 1
        if grid.occupied[target]:
            # Only an unknown voxel can be chosen, so this is a collision: the robot
            # stays and learns the voxel it bumped into.
            collisions += 1
            seen = np.array([target], dtype=np.int64)
        else:
            planner.move_to(target)
            path.append(target)
            seen = model.occupied_seen(target)
            seen = seen[~known_view[seen[:, 0], seen[:, 1], seen[:, 2]]]
        if len(seen):
            planning_s += replan(seen)
            replans += 1

    reached = planner.s_start == planner.s_goal
    travelled = PlanResult.from_voxels(
        grid, np.array(path, dtype=np.int64), "dstar-lite", start_point=start_point,
        goal_point=goal_point if reached else None, nodes_expanded=expanded, time_s=planning_s)
    tic = time.perf_counter()
    optimal_path, optimal_cost, optimal_expanded = search_occupancy(grid.occupied, s, t)
    optimal = PlanResult.from_voxels(
        grid, optimal_path, "astar", cost=optimal_cost, start_point=start_point,
        goal_point=goal_point, nodes_expanded=optimal_expanded,
        time_s=time.perf_counter() - tic)
    return DStarLiteResult(travelled, optimal, replans=replans, collisions=collisions,
                           reached_goal=reached, sensor=sensor, sensor_range=model.max_range,
                           heuristic=heuristic)


def warm_up() -> None:
    """Load (or, the first time, compile) the numba kernels now, so that the next
    run's ``time_s`` measures planning rather than the kernels' first call."""
    dstar_lite(VoxelGrid(np.zeros((2, 2, 1), dtype=bool), np.zeros(3), 1.0),
               (0, 0, 0), (1, 1, 0), sensor="full")
