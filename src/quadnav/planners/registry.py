"""Planners by name: one adapter per planner, so every command runs any of them alike.

A planner is registered once with :func:`register_planner`; ``quadnav plan`` and
``quadnav fly --planner`` offer every registered name, and :func:`run_planner`
calls it with one :class:`PlanRequest`. Adding a planner is one adapter (a
function of a request that returns a :class:`~quadnav.planners.PlanResult` or a
result with the same path attributes) and one :class:`Planner` entry.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.worlds import paper_world
>>> grid = VoxelGrid.from_world(paper_world())
>>> sorted(PLANNERS)
['astar', 'dijkstra', 'dstar-lite']
>>> round(run_planner("dijkstra", PlanRequest(grid, (2, 2, 2), (16, 8, 6))).cost, 2)
18.93
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from quadnav.errors import QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners.astar import HEURISTICS, astar, dijkstra
from quadnav.planners.dstar_lite import SENSORS, dstar_lite
from quadnav.planners.dstar_lite import warm_up as warm_up_dstar_lite
from quadnav.planners.dstar_result import DStarLiteResult
from quadnav.planners.result import PlanResult
from quadnav.sensing import PAPER_RAY_RANGE

__all__ = ["PLANNERS", "PlanRequest", "Planner", "get_planner", "register_planner",
           "run_planner"]

AnyPlan = PlanResult | DStarLiteResult
"""What a planner returns: a path result (D* Lite's composes one)."""


@dataclass(frozen=True)
class PlanRequest:
    """What a planner is asked: a path between two free voxels of a grid.

    Attributes
    ----------
    grid
        The true occupancy.
    start, goal
        Voxel indices ``(i, j, k)``.
    start_point, goal_point
        The world's exact start and goal, m, for the ends of the metric path.
    heuristic
        A key of :data:`~quadnav.planners.astar.HEURISTICS`, or None for the
        planner's default; ignored by planners without one.
    sensor, sensor_range
        What a planner with limited perception senses (a key of
        :data:`~quadnav.planners.dstar_lite.SENSORS`) and its range ``R``, voxels;
        ignored by full-knowledge planners.
    """

    grid: VoxelGrid
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    start_point: Sequence[float] | None = None
    goal_point: Sequence[float] | None = None
    heuristic: str | None = None
    sensor: str = "rays14"
    sensor_range: int = PAPER_RAY_RANGE


@dataclass(frozen=True)
class Planner:
    """A registered planner.

    Attributes
    ----------
    name
        Its name on the command line.
    run
        The adapter: a request in, a path result out.
    summary
        One line for ``--help``.
    knows_map
        True if it plans with the whole map; False if it senses as it goes.
    uses_heuristic
        Whether it reads :attr:`PlanRequest.heuristic` (its adapter holds the default).
    """

    name: str
    run: Callable[[PlanRequest], AnyPlan]
    summary: str
    knows_map: bool = True
    uses_heuristic: bool = False


PLANNERS: dict[str, Planner] = {}
"""The registered planners by name, in registration order."""


def register_planner(planner: Planner) -> Planner:
    """Add ``planner`` to :data:`PLANNERS`; a name is registered once."""
    if planner.name in PLANNERS:
        raise QuadnavError(f"planner {planner.name!r} is already registered")
    PLANNERS[planner.name] = planner
    return planner


def get_planner(name: str) -> Planner:
    """The planner registered as ``name``."""
    if name not in PLANNERS:
        raise QuadnavError(f"unknown planner {name!r}; expected one of {list(PLANNERS)}")
    return PLANNERS[name]


def run_planner(name: str, request: PlanRequest) -> AnyPlan:
    """Run the planner registered as ``name`` on ``request``.

    Raises
    ------
    QuadnavError
        On an unknown planner, heuristic or sensor.
    InvalidPointError, NoPathError
        As the planner raises them.
    """
    return get_planner(name).run(request)


def _heuristic(request: PlanRequest, default: str) -> str:
    if request.heuristic is None:
        return default
    if request.heuristic not in HEURISTICS:
        raise QuadnavError(f"unknown heuristic {request.heuristic!r}; "
                           f"expected one of {list(HEURISTICS)}")
    return request.heuristic


def _astar(request: PlanRequest) -> PlanResult:
    return astar(request.grid, request.start, request.goal, start_point=request.start_point,
                 goal_point=request.goal_point, heuristic=_heuristic(request, "octile"))


def _dijkstra(request: PlanRequest) -> PlanResult:
    return dijkstra(request.grid, request.start, request.goal,
                    start_point=request.start_point, goal_point=request.goal_point)


def _dstar_lite(request: PlanRequest) -> DStarLiteResult:
    if request.sensor not in SENSORS:
        raise QuadnavError(f"unknown sensor {request.sensor!r}; expected one of {list(SENSORS)}")
    warm_up_dstar_lite()  # so that time_s is planning, not numba's first call
    return dstar_lite(request.grid, request.start, request.goal, sensor=request.sensor,
                      sensor_range=request.sensor_range,
                      heuristic=_heuristic(request, "euclidean"),
                      start_point=request.start_point, goal_point=request.goal_point)


register_planner(Planner("astar", _astar, "A* with full knowledge of the map",
                         uses_heuristic=True))
register_planner(Planner("dijkstra", _dijkstra, "Dijkstra with full knowledge of the map"))
register_planner(Planner("dstar-lite", _dstar_lite,
                         "D* Lite, navigating the unknown world with limited perception",
                         knows_map=False, uses_heuristic=True))
