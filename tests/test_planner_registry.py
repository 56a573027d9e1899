"""The planner registry, the one path result, metric_path and the path document."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from quadnav.errors import QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import (
    PLANNERS,
    DStarLiteResult,
    Planner,
    PlanRequest,
    PlanResult,
    astar,
    dstar_lite,
    get_planner,
    metric_path,
    path_document,
    read_path_document,
    register_planner,
    run_planner,
    write_path_document,
)
from quadnav.worlds import World, paper_world


@pytest.fixture
def paper_request():
    world = paper_world()
    grid = VoxelGrid.from_world(world)
    request = PlanRequest(grid, grid.check_free_point(world.start, "start"),
                          grid.check_free_point(world.goal, "goal"), world.start, world.goal)
    return world, grid, request


def test_every_planner_runs_through_the_registry(paper_request):
    _, grid, request = paper_request
    assert list(PLANNERS) == ["astar", "dijkstra", "dstar-lite"]
    optimum = astar(grid, request.start, request.goal).cost
    for name, planner in PLANNERS.items():
        result = run_planner(name, request)
        assert result.planner == name
        assert result.metric_path[0].tolist() == list(request.start_point)
        assert result.metric_path[-1].tolist() == list(request.goal_point)
        if planner.knows_map:
            assert result.cost == pytest.approx(optimum, abs=1e-9)
        else:
            assert isinstance(result, DStarLiteResult) and result.cost >= optimum - 1e-9


def test_request_options_reach_the_planner(paper_request):
    _, grid, request = paper_request
    euclid = run_planner("astar", PlanRequest(grid, request.start, request.goal,
                                              heuristic="euclidean"))
    octile = run_planner("astar", PlanRequest(grid, request.start, request.goal))
    assert euclid.nodes_expanded > octile.nodes_expanded
    sphere = run_planner("dstar-lite", PlanRequest(grid, request.start, request.goal,
                                                   sensor="sphere", sensor_range=3))
    direct = dstar_lite(grid, request.start, request.goal, sensor="sphere", sensor_range=3)
    assert isinstance(sphere, DStarLiteResult)
    assert sphere.sensor == "sphere" and sphere.sensor_range == 3
    assert sphere.voxel_path.tolist() == direct.voxel_path.tolist()


def test_registry_errors(paper_request):
    _, grid, request = paper_request
    with pytest.raises(QuadnavError, match="unknown planner 'rrt'; expected one of"):
        get_planner("rrt")
    with pytest.raises(QuadnavError, match="planner 'astar' is already registered"):
        register_planner(Planner("astar", lambda r: None, "again"))  # type: ignore[arg-type,return-value]
    with pytest.raises(QuadnavError, match="unknown heuristic 'manhattan'"):
        run_planner("astar", PlanRequest(grid, request.start, request.goal,
                                         heuristic="manhattan"))
    with pytest.raises(QuadnavError, match="unknown sensor 'lidar'"):
        run_planner("dstar-lite", PlanRequest(grid, request.start, request.goal,
                                              sensor="lidar"))


def test_a_new_planner_is_one_registration(paper_request, monkeypatch):
    _, _, request = paper_request
    monkeypatch.setattr("quadnav.planners.registry.PLANNERS", dict(PLANNERS))
    from quadnav.planners import registry

    def straight(req: PlanRequest) -> PlanResult:
        return PlanResult.from_voxels(req.grid, np.array([req.start, req.goal]), "straight")

    registry.register_planner(Planner("straight", straight, "start and goal only"))
    result = registry.run_planner("straight", request)
    assert result.voxel_path.tolist() == [list(request.start), list(request.goal)]
    assert "straight" not in PLANNERS  # the module's own table was left untouched


def test_metric_path_splices_the_exact_ends():
    grid = VoxelGrid(np.zeros((3, 3, 1), dtype=bool), np.zeros(3), 1.0)
    voxels = np.array([[0, 0, 0], [1, 1, 0], [2, 1, 0]])
    points, cost_m = metric_path(grid, voxels)
    assert points.tolist() == [[0.5, 0.5, 0.5], [1.5, 1.5, 0.5], [2.5, 1.5, 0.5]]
    assert cost_m == pytest.approx(math.sqrt(2) + 1)
    points, cost_m = metric_path(grid, voxels, (0.0, 0.0, 0.5), (3.0, 1.5, 0.5))
    assert points[0].tolist() == [0.0, 0.0, 0.5] and points[-1].tolist() == [3.0, 1.5, 0.5]
    assert cost_m == pytest.approx(math.sqrt(4.5) + 1.5)
    empty, length = metric_path(grid, np.empty((0, 3)), (0.0, 0.0, 0.0))
    assert empty.shape == (0, 3) and length == 0.0


def test_dstar_lite_result_composes_two_plan_results(paper_request):
    _, grid, request = paper_request
    result = dstar_lite(grid, request.start, request.goal, start_point=request.start_point,
                        goal_point=request.goal_point)
    assert isinstance(result.travelled, PlanResult) and isinstance(result.optimal, PlanResult)
    assert result.cost == result.travelled.cost and result.time_s == result.travelled.time_s
    assert result.optimal_cost == result.optimal.cost == pytest.approx(
        astar(grid, request.start, request.goal).cost)
    assert result.cost_ratio == result.cost / result.optimal_cost
    document = result.to_dict()
    assert {k: document[k] for k in result.travelled.to_dict()} == result.travelled.to_dict()
    assert document["optimal_path"] == result.optimal.metric_path.tolist()


def test_path_document_round_trip(paper_request, tmp_path):
    world, grid, request = paper_request
    plan = run_planner("astar", request)
    target = tmp_path / "plan.json"
    write_path_document(target, world, grid, plan, note="x")
    document = read_path_document(target, world)
    assert document == json.loads(json.dumps(path_document(world, grid, plan, note="x")))
    assert document["voxel_path"] == plan.voxel_path.tolist()
    assert document["resolution_m"] == grid.resolution and document["note"] == "x"
    other = World(world.bounds, (), world.start, world.goal)
    with pytest.raises(QuadnavError, match="was planned for another world"):
        read_path_document(target, other)
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(QuadnavError, match="is not a path file"):
        read_path_document(tmp_path / "bad.json", world)
