"""The path document: one JSON layout for every path, planned or learned.

``quadnav plan`` writes it, a training run writes its best path in it
(``best_path.json``), and ``quadnav fly --path`` / ``--run`` reads either back.
The document holds the package version, the world, the grid's resolution and
margin, then the keys of the result's ``to_dict`` (``planner``, ``cost_voxels``,
``cost_m``, ``nodes_expanded``, ``time_s``, ``voxel_path`` and ``path``, the
metric waypoints in m with the world's exact start and goal at the ends; a D*
Lite result adds its own keys), then any extra keys of the caller.

>>> from quadnav.grid import VoxelGrid
>>> from quadnav.planners import PlanResult
>>> from quadnav.worlds import paper_world
>>> world = paper_world()
>>> grid = VoxelGrid.from_world(world)
>>> walk = PlanResult.from_voxels(grid, [[2, 2, 2], [3, 3, 3]], "demo", start_point=world.start)
>>> document = path_document(world, grid, walk, seed=0)
>>> document["planner"], document["path"][0], document["seed"]
('demo', [-1.5, -1.5, 0.5], 0)
"""

from __future__ import annotations

import os
from typing import Any

from quadnav import __version__
from quadnav.errors import QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.io import read_json, write_json
from quadnav.planners.dstar_result import DStarLiteResult
from quadnav.planners.result import PlanResult
from quadnav.worlds import World

__all__ = ["path_document", "read_path_document", "write_path_document"]


def path_document(
    world: World, grid: VoxelGrid, result: PlanResult | DStarLiteResult, **extra: Any
) -> dict[str, Any]:
    """The path document of ``result``, planned in ``grid`` built from ``world``."""
    return {
        "quadnav_version": __version__,
        "world": world.to_dict(),
        "resolution_m": grid.resolution,
        "margin_m": grid.margin,
        **result.to_dict(),
        **extra,
    }


def write_path_document(
    path: str | os.PathLike[str], world: World, grid: VoxelGrid,
    result: PlanResult | DStarLiteResult, **extra: Any,
) -> None:
    """Write :func:`path_document` as JSON, atomically."""
    write_json(path, path_document(world, grid, result, **extra))


def read_path_document(path: str | os.PathLike[str], world: World) -> dict[str, Any]:
    """Read a path document meant for ``world``.

    Raises
    ------
    QuadnavError
        If the file is not a JSON object with a ``path`` key, or is for another world
        (its ``world`` is the world itself, or the name of a benchmark's world file).
    """
    return check_path_document(read_json(path), path, world)


def check_path_document(document: Any, path: str | os.PathLike[str],
                        world: World) -> dict[str, Any]:
    """:func:`read_path_document`'s checks on a ``document`` already read from ``path``."""
    if not isinstance(document, dict) or "path" not in document:
        raise QuadnavError(f"{os.fspath(path)!r} is not a path file: expected a JSON object "
                           f"with key 'path' (a list of [x, y, z] points in m)")
    if isinstance(document.get("world"), str):
        # A benchmark's path file names its world (``OUT/worlds/NAME.json``).
        if document["world"] != world.name:
            raise QuadnavError(
                f"{os.fspath(path)!r} was planned for the world {document['world']!r}, "
                f"not for the one given ({world.name!r})")
    elif "world" in document:
        planned_for = World.from_dict(document["world"])
        if planned_for != world:
            raise QuadnavError(
                f"{os.fspath(path)!r} was planned for another world (start {planned_for.start},"
                f" goal {planned_for.goal}, {len(planned_for.blocks)} blocks) than the "
                f"one given (start {world.start}, goal {world.goal}, "
                f"{len(world.blocks)} blocks)")
    return document
