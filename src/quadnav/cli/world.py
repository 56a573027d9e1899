"""``quadnav world new`` and ``quadnav world show``."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from quadnav.cli.options import (
    add_endpoint_options,
    add_limit_options,
    apply_endpoints,
    finite_float,
    limits_from_args,
    nonnegative_int,
    positive_int,
)
from quadnav.errors import QuadnavError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid, with_free_endpoints
from quadnav.io import OutputError, check_output_file
from quadnav.limits import ASTAR_BYTES_PER_VOXEL, check_blocks, check_grid
from quadnav.worlds import World, paper_world

__all__ = ["FIGURE_SUFFIXES", "load_world", "register"]

FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
"""Picture formats ``world show -o`` writes (matplotlib's, by the file's suffix)."""

_SHOW_BYTES_PER_VOXEL = 50
"""``world show --inflated``: the grid and, per occupied voxel, its index and centre."""


def load_world(spec: str) -> World:
    """``fixed`` (or ``paper``) for the paper map, else a world JSON file."""
    if spec in ("fixed", "paper"):
        return paper_world()
    if not Path(spec).is_file():
        raise QuadnavError(f"world file not found: {spec!r} (expected a JSON file or 'fixed')")
    return World.from_file(spec)


@dataclass(frozen=True, eq=False)
class PathProblem:
    """What a command that writes a path (``plan``, ``navigate``) starts from."""

    output: Path
    """The path JSON to write (the PNG goes beside it)."""
    world: World
    grid: VoxelGrid
    start: tuple[int, int, int]
    goal: tuple[int, int, int]


def path_problem(args: argparse.Namespace, default_output: str, *, bytes_per_voxel: int,
                 what: str) -> PathProblem:
    """The output name (``-o``, refusing a PNG name), the world with ``--start/--goal``
    applied, and its grid, sized against the limits before it is built."""
    output = check_output_file(args.output if args.output is not None else default_output)
    if output.suffix.lower() == ".png":
        raise OutputError(f"-o/--output {str(output)!r}: expected the path JSON's name "
                          "(the PNG goes beside it)")
    world = apply_endpoints(load_world(args.world), args)
    check_grid(world.lower, world.upper, args.resolution, limits_from_args(args),
               bytes_per_voxel=bytes_per_voxel, what=what)
    grid = VoxelGrid.from_world(world, args.resolution, args.margin)
    world = with_free_endpoints(world, grid)  # one within the margin moves to a free voxel
    return PathProblem(output, world, grid, grid.check_free_point(world.start, "start"),
                       grid.check_free_point(world.goal, "goal"))


def register(subparsers: argparse._SubParsersAction) -> None:
    # The generators load here, not at import: other commands import load_world.
    from quadnav.worldgen import FAMILIES, SIZES

    world = subparsers.add_parser("world", help="make or draw worlds")
    sub = world.add_subparsers(dest="world_command", metavar="ACTION")
    sub.required = True

    new = sub.add_parser(
        "new", help="write a world JSON (RotorPy format)",
        description="Write a world JSON: the paper's fixed map, or one world of a generator "
                    "family (seeded; start and goal joined by a path on the 0.25 m grid).")
    new.add_argument("--kind", choices=["fixed", *FAMILIES], default="fixed",
                     help="the paper's fixed map or a world family (default: fixed)")
    new.add_argument("--size", default="paper", metavar="SIZE",
                     help=f"one of {', '.join(SIZES)} or WxDxH in m, e.g. 12x8x3 "
                          f"(default: paper, 5x4x2 m)")
    new.add_argument("--seed", type=nonnegative_int, default=0,
                     help="random seed (default: 0)")
    new.add_argument("--max-tries", type=positive_int, default=1000,
                     help="generator budget of tries (default: 1000)")
    paper = new.add_argument_group("--kind random only (the paper's generator)")
    paper.add_argument("--blocks", type=int, default=None, help="number of blocks (size preset)")
    paper.add_argument("--block-width", type=finite_float, default=None, help="block width, m")
    paper.add_argument("--block-height", type=finite_float, default=None,
                       help="block height, m")
    paper.add_argument("--robot-radius", type=finite_float, default=None,
                       help="robot radius, m (default: 0.25)")
    paper.add_argument("--margin", type=finite_float, default=None,
                       help="safety margin, m (default: 0.2)")
    new.add_argument("-o", "--output", required=True, help="output world JSON")
    add_limit_options(new)
    new.set_defaults(handler=_new)

    show = sub.add_parser("show", help="draw a world as a 3D PNG")
    show.add_argument("world", help="world JSON file or 'fixed'")
    show.add_argument("-o", "--output", default=None,
                      help="output picture, .png, .pdf, .svg or .jpg (default: WORLD.png)")
    show.add_argument("--inflated", action="store_true", help="draw the inflated voxels")
    show.add_argument("--resolution", type=finite_float, default=PAPER_RESOLUTION_M,
                      help="voxel size for --inflated, m (default: 0.25)")
    show.add_argument("--margin", type=finite_float, default=PAPER_MARGIN_M,
                      help="inflation margin for --inflated, m (default: 0.2)")
    add_endpoint_options(show)
    add_limit_options(show, blocks=True)
    show.set_defaults(handler=_show)


_PAPER_ONLY = ("blocks", "block_width", "block_height", "robot_radius", "margin")


def _new(args: argparse.Namespace) -> int:
    from quadnav.worldgen import generate_world, random_block, resolve_size

    check_output_file(args.output)
    given = [f"--{k.replace('_', '-')}" for k in _PAPER_ONLY if getattr(args, k) is not None]
    if given and args.kind != "random":
        raise QuadnavError(f"{', '.join(given)} apply to --kind random only, "
                           f"not to --kind {args.kind}")
    if args.kind != "fixed":
        # Every generated world is checked by A* on the paper's grid: size that first.
        size = resolve_size(args.size)
        check_grid(size.lower, size.upper, PAPER_RESOLUTION_M, limits_from_args(args),
                   bytes_per_voxel=ASTAR_BYTES_PER_VOXEL,
                   what="the generator's A* check at 0.25 m", smaller="a smaller --size")
    if args.kind == "fixed":
        if args.size != "paper":
            raise QuadnavError(f"--size {args.size!r} applies to the generated kinds, not to "
                               "--kind fixed (the paper's 5x4x2 m map)")
        world = paper_world()
    elif args.kind == "random" and any(getattr(args, k) is not None for k in _PAPER_ONLY):
        size = resolve_size(args.size)
        world = random_block(
            size.lower, size.upper,
            size.block_width if args.block_width is None else args.block_width,
            size.block_height if args.block_height is None else args.block_height,
            size.num_blocks if args.blocks is None else args.blocks,
            0.25 if args.robot_radius is None else args.robot_radius,
            PAPER_MARGIN_M if args.margin is None else args.margin,
            seed=args.seed, max_tries=args.max_tries, name=f"random-{size.name}-{args.seed}",
        )
    else:
        world = generate_world(args.kind, args.size, args.seed, max_tries=args.max_tries)
    world.to_file(args.output)
    start, goal = world.endpoints()
    print(f"wrote {args.output}: {args.kind}, {len(world.blocks)} blocks in "
          f"{list(world.size_m)} m, start {list(start)}, goal {list(goal)}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from quadnav.plots import plot_world, save_figure

    output = args.output if args.output is not None else f"{Path(args.world).stem}.png"
    check_output_file(output, suffixes=FIGURE_SUFFIXES)
    world = apply_endpoints(load_world(args.world), args, required=False)
    limits = limits_from_args(args)
    check_blocks(len(world.blocks), limits, f"world {world.name!r}")
    if args.inflated:
        check_grid(world.lower, world.upper, args.resolution, limits,
                   bytes_per_voxel=_SHOW_BYTES_PER_VOXEL, what="the inflated voxels")
    grid = VoxelGrid.from_world(world, args.resolution, args.margin) if args.inflated else None
    save_figure(plot_world(world, grid=grid, show_inflated=args.inflated), output)
    print(f"wrote {output}")
    return 0
