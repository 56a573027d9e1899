"""The paper's random block worlds (its ``World.random_block``): the family ``random``.

>>> w = random_block(seed=0)
>>> len(w.blocks), w == random_block(seed=0)
(4, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from quadnav.errors import InfeasibleWorldError, QuadnavError
from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.worldgen.sizes import WorldSize
from quadnav.worlds.world import (
    Block,
    Extents,
    Point,
    World,
    _as_point,
    _check_extents,
    _check_positive,
)

__all__ = ["random_block", "random_family"]

PAPER_DIAGONAL_M = math.sqrt(5.0**2 + 4.0**2 + 2.0**2)
PAPER_MIN_START_GOAL_M = 3.0


def random_block(
    lower: Sequence[float] = (-2.0, -2.0, 0.0),
    upper: Sequence[float] = (3.0, 2.0, 2.0),
    block_width: float = 0.5,
    block_height: float = 1.5,
    num_blocks: int = 4,
    robot_radius: float = 0.25,
    margin: float = 0.2,
    *,
    seed: int | np.random.Generator | None = None,
    min_start_goal_m: float | None = None,
    resolution: float = 0.25,
    max_tries: int = 1000,
    name: str = "random",
) -> World:
    """A random world of ``num_blocks`` square pillars with a start and a goal.

    Arguments follow the paper's ``World.random_block`` (defaults are its values;
    docs/design.md, "Worlds", says where quadnav departs from the original).
    Pillars are ``block_width`` × ``block_width`` × ``block_height`` m standing on
    the floor, fully inside the bounds, with centres at least
    ``2·sqrt(2·w²) + 2r + 2m`` apart. Start and goal keep ``r + m`` from every
    block and from the bounds, lie more than ``min_start_goal_m`` apart
    (default: the paper's 3 m scaled by the world's diagonal), sit in free voxels
    of the grid at ``resolution`` and ``margin``, and are joined by an A* path.

    Parameters
    ----------
    seed
        An integer seed or a :class:`numpy.random.Generator` (all randomness comes from it).
    max_tries
        The budget of whole-world attempts (and of tries per block); past it
        :class:`~quadnav.errors.InfeasibleWorldError` is raised instead of looping.

    >>> w = random_block(seed=0)
    >>> len(w.blocks), w == random_block(seed=0)
    (4, True)
    """
    lo = _as_point(lower, "lower bound")
    hi = _as_point(upper, "upper bound")
    bounds: Extents = (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
    _check_extents(bounds, "bounds")
    _check_positive(block_width, "block width")
    _check_positive(block_height, "block height")
    _check_positive(resolution, "resolution")
    if not isinstance(num_blocks, int | np.integer) or num_blocks < 0:
        raise InfeasibleWorldError(f"number of blocks must be an integer >= 0, got {num_blocks!r}")
    if not (robot_radius >= 0 and margin >= 0):
        raise InfeasibleWorldError(
            f"robot radius and margin must be >= 0, got {robot_radius!r} and {margin!r}"
        )
    if max_tries < 1:
        raise InfeasibleWorldError(f"max_tries must be >= 1, got {max_tries!r}")
    size = np.array(hi) - np.array(lo)
    if block_width > min(size[0], size[1]) or block_height > size[2]:
        raise InfeasibleWorldError(
            f"a {block_width}×{block_width}×{block_height} m block does not fit in "
            f"bounds of {size.tolist()} m"
        )
    clearance = robot_radius + margin
    if np.any(size <= 2 * clearance):
        raise InfeasibleWorldError(
            f"bounds of {size.tolist()} m leave no room for a start {clearance} m from every face"
        )
    if min_start_goal_m is None:
        min_start_goal_m = PAPER_MIN_START_GOAL_M * float(np.linalg.norm(size)) / PAPER_DIAGONAL_M
    free_diagonal = float(np.linalg.norm(size - 2 * clearance))
    if min_start_goal_m >= free_diagonal:
        raise InfeasibleWorldError(
            f"start and goal must be more than {min_start_goal_m:.3g} m apart, but the free "
            f"space is only {free_diagonal:.3g} m across"
        )
    rng = np.random.default_rng(seed)
    separation = 2 * math.sqrt(2 * block_width**2) + 2 * robot_radius + 2 * margin
    most = _max_separated_points(size[0] - block_width, size[1] - block_width, separation)
    if num_blocks > most:
        raise InfeasibleWorldError(
            f"{num_blocks} blocks cannot be placed: centres {separation:.3g} m apart fit at most "
            f"{most} blocks in bounds {list(bounds)}"
        )

    for _ in range(max_tries):
        centres = _place_centres(rng, lo, hi, block_width, num_blocks, separation, max_tries)
        if centres is None:
            continue
        blocks = tuple(
            Block(
                extents=(
                    cx - block_width / 2, cx + block_width / 2,
                    cy - block_width / 2, cy + block_width / 2,
                    lo[2], lo[2] + block_height,
                ),
            )
            for cx, cy in centres
        )
        world = World(bounds=bounds, blocks=blocks, start=lo, goal=lo, name=name)
        endpoints = _place_endpoints(
            rng, world, clearance, min_start_goal_m, resolution, margin, max_tries
        )
        if endpoints is not None:
            return replace(world.with_endpoints(*endpoints), family="random")
    raise InfeasibleWorldError(
        f"could not place {num_blocks} blocks of width {block_width} m (centres "
        f"{separation:.3g} m apart) with a connected start and goal in bounds {list(bounds)} "
        f"within {max_tries} tries"
    )


def _max_separated_points(width: float, depth: float, separation: float) -> int:
    """Groemer's bound on how many points ``separation`` apart fit in a rectangle."""
    area_term = 2 * width * depth / (math.sqrt(3) * separation**2)
    return int(area_term + (width + depth) / separation + 1)


def _place_centres(
    rng: np.random.Generator,
    lo: Point,
    hi: Point,
    width: float,
    count: int,
    separation: float,
    max_tries: int,
) -> list[tuple[float, float]] | None:
    """Sequentially sample pillar centres at least ``separation`` apart, or ``None``."""
    centres: list[tuple[float, float]] = []
    low = np.array([lo[0] + width / 2, lo[1] + width / 2])
    high = np.array([hi[0] - width / 2, hi[1] - width / 2])
    for _ in range(count):
        for _ in range(max_tries):
            candidate = rng.uniform(low, high)
            if all(math.dist(candidate, c) >= separation for c in centres):
                centres.append((float(candidate[0]), float(candidate[1])))
                break
        else:
            return None
    return centres


def _place_endpoints(
    rng: np.random.Generator,
    world: World,
    clearance: float,
    min_distance: float,
    resolution: float,
    margin: float,
    max_tries: int,
) -> tuple[Point, Point] | None:
    """Sample a start and goal meeting every constraint of the paper's generator, or ``None``."""
    grid = VoxelGrid.from_world(world, resolution=resolution, margin=margin)
    low, high = world.lower + clearance, world.upper - clearance

    def sample() -> Point | None:
        for _ in range(max_tries):
            p = _as_point(rng.uniform(low, high))
            if world.distance_to_blocks(p) >= clearance and not grid.is_occupied_point(p):
                return p
        return None

    for _ in range(max_tries):
        start, goal = sample(), sample()
        if start is None or goal is None:
            return None
        if math.dist(start, goal) <= min_distance:
            continue
        try:
            astar(grid, grid.point_to_index(start), grid.point_to_index(goal))
        except QuadnavError:
            continue
        return start, goal
    return None


def random_family(
    size: WorldSize, rng: np.random.Generator, *, max_tries: int = 1000
) -> World:
    """The family ``random``: :func:`random_block` with the arguments of ``size``."""
    return random_block(
        size.lower, size.upper, size.block_width, size.block_height, size.num_blocks,
        seed=rng, max_tries=max_tries, name=f"random-{size.name}",
    )
