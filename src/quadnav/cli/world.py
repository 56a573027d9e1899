"""``quadnav world new`` and ``quadnav world show``."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadnav.cli.options import finite_float, positive_int
from quadnav.errors import QuadnavError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid
from quadnav.worldgen import SIZES, random_block
from quadnav.worlds import World, paper_world

__all__ = ["load_world", "register"]


def load_world(spec: str) -> World:
    """``fixed`` (or ``paper``) for the paper map, else a world JSON file."""
    if spec in ("fixed", "paper"):
        return paper_world()
    if not Path(spec).is_file():
        raise QuadnavError(f"world file not found: {spec!r} (expected a JSON file or 'fixed')")
    return World.from_file(spec)


def register(subparsers: argparse._SubParsersAction) -> None:
    world = subparsers.add_parser("world", help="make or draw worlds")
    sub = world.add_subparsers(dest="world_command", metavar="ACTION")
    sub.required = True

    new = sub.add_parser("new", help="write a world JSON (RotorPy format)")
    new.add_argument("--kind", choices=["fixed", "random"], default="fixed",
                     help="the paper's fixed map or a random block map (default: fixed)")
    new.add_argument("--size", choices=sorted(SIZES), default="paper",
                     help="size preset of a random world (default: paper, 5x4x2 m)")
    new.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    new.add_argument("--blocks", type=int, default=None, help="number of blocks (size preset)")
    new.add_argument("--block-width", type=finite_float, default=None, help="block width, m")
    new.add_argument("--block-height", type=finite_float, default=None, help="block height, m")
    new.add_argument("--robot-radius", type=finite_float, default=0.25,
                     help="robot radius, m (default: 0.25)")
    new.add_argument("--margin", type=finite_float, default=PAPER_MARGIN_M,
                     help="safety margin, m (default: 0.2)")
    new.add_argument("--max-tries", type=positive_int, default=1000,
                     help="generator budget of tries (default: 1000)")
    new.add_argument("-o", "--output", required=True, help="output world JSON")
    new.set_defaults(handler=_new)

    show = sub.add_parser("show", help="draw a world as a 3D PNG")
    show.add_argument("world", help="world JSON file or 'fixed'")
    show.add_argument("-o", "--output", default=None, help="output PNG (default: WORLD.png)")
    show.add_argument("--inflated", action="store_true", help="draw the inflated voxels")
    show.add_argument("--resolution", type=finite_float, default=PAPER_RESOLUTION_M,
                      help="voxel size for --inflated, m (default: 0.25)")
    show.add_argument("--margin", type=finite_float, default=PAPER_MARGIN_M,
                      help="inflation margin for --inflated, m (default: 0.2)")
    show.set_defaults(handler=_show)


def _new(args: argparse.Namespace) -> int:
    if args.kind == "fixed":
        world = paper_world()
    else:
        size = SIZES[args.size]
        world = random_block(
            size.lower, size.upper,
            size.block_width if args.block_width is None else args.block_width,
            size.block_height if args.block_height is None else args.block_height,
            size.num_blocks if args.blocks is None else args.blocks,
            args.robot_radius, args.margin,
            seed=args.seed, max_tries=args.max_tries, name=f"{args.size}-{args.seed}",
        )
    world.to_file(args.output)
    print(f"wrote {args.output}: {len(world.blocks)} blocks in {list(world.size_m)} m, "
          f"start {list(world.start)}, goal {list(world.goal)}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from quadnav.plots import plot_world, save_figure

    world = load_world(args.world)
    grid = VoxelGrid.from_world(world, args.resolution, args.margin) if args.inflated else None
    output = args.output or f"{Path(args.world).stem}.png"
    save_figure(plot_world(world, grid=grid, show_inflated=args.inflated), output)
    print(f"wrote {output}")
    return 0
