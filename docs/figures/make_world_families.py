"""Draw one world of each family (medium size, 10×8×3 m) with its A* path: world_families.png.

Run from the repository root: ``.venv/bin/python docs/figures/make_world_families.py``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from quadnav.grid import VoxelGrid
from quadnav.planners import astar
from quadnav.plots import draw_world, new_figure, save_figure
from quadnav.worldgen import FAMILIES, generate_world

VIEWS = {"floors": 22, "traps": 60, "maze": 60}
"""Elevation of the view per family, degrees (default 42)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--size", default="medium", help="world size (default: medium)")
    parser.add_argument("--seed", type=int, default=4, help="seed of every world (default: 4)")
    parser.add_argument("-o", "--output", default=str(Path(__file__).with_name(
        "world_families.png")), help="output PNG")
    args = parser.parse_args()

    names = list(FAMILIES)
    cols = 4
    rows = math.ceil(len(names) / cols)
    fig, axes = new_figure(rows, cols, figsize=(5.0 * cols, 4.4 * rows),
                           subplot_kw={"projection": "3d"})
    for ax, name in zip(np.ravel(axes), names, strict=False):
        world = generate_world(name, args.size, seed=args.seed)
        grid = VoxelGrid.from_world(world)
        start, goal = world.endpoints()
        plan = astar(grid, grid.point_to_index(start), grid.point_to_index(goal),
                     start_point=start, goal_point=goal)
        draw_world(ax, world, block_alpha=0.45)
        ax.plot(*plan.metric_path.T, "-", color="tab:blue", lw=2, label="A* path")
        ax.set_title(f"{name}: {len(world.blocks)} blocks, A* {plan.cost_m:.1f} m",
                     fontsize=12)
        # Levels show from the side, traps and mazes from above.
        ax.view_init(elev=VIEWS.get(name, 42), azim=-62)
        ax.tick_params(labelsize=7)
        for label in (ax.xaxis.label, ax.yaxis.label, ax.zaxis.label):
            label.set_fontsize(8)
    spare = np.ravel(axes)[len(names):]
    for ax in spare:
        ax.set_axis_off()
    if len(spare):
        spare[0].text2D(0.05, 0.5, f"quadnav.worldgen families\nsize {args.size!r}, seed "
                        f"{args.seed}\n\ngreen dot: start\ngold star: goal\nblue: A* path "
                        f"(0.25 m grid,\n0.2 m margin)", transform=spare[0].transAxes,
                        fontsize=12, va="center")
    fig.tight_layout()
    save_figure(fig, args.output, dpi=90)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
