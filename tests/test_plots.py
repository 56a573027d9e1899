"""The shared world picture: ticks that stay readable on short and flat axes."""

from __future__ import annotations

from quadnav.plots import plot_world
from quadnav.worlds import Block, World


def _ticks(world: World) -> list[list[float]]:
    fig = plot_world(world)
    ax = fig.axes[0]
    fig.canvas.draw()
    inside = []
    for axis, (lo, hi) in zip((ax.xaxis, ax.yaxis, ax.zaxis),
                              zip(world.lower, world.upper, strict=True), strict=True):
        inside.append([t for t in axis.get_majorticklocs() if lo - 1e-9 <= t <= hi + 1e-9])
    return inside


def test_a_short_axis_gets_fewer_ticks_and_a_flat_one_only_its_top() -> None:
    tall = World((0, 12, 0, 10, 0, 3), (Block((4, 5, 0, 8, 0, 3)),), (1, 1, 1), (11, 1, 1))
    x, y, z = _ticks(tall)
    assert 3 <= len(z) < len(x) and len(y) <= len(x)
    flat = World((0, 10, 0, 10, 0, 0.5), (Block((4, 5, 0, 8, 0, 0.5)),), (1, 1, 0.25),
                 (9, 1, 0.25))
    assert _ticks(flat)[2] == [0.5]
    fig = plot_world(flat)
    assert fig.axes[0].zaxis.get_label_text() == "z (m, from 0)"


def test_the_inflated_points_leave_out_the_voxels_past_the_bounds() -> None:
    # 8.4 x 6.8 m: the last y layer's centres lie past the bounds and are occupied
    # (docs/design.md, Grid), but they are no block's margin and are not drawn as one.
    from quadnav.grid import VoxelGrid

    world = World((0, 8.4, 0, 6.8, 0, 2.0), (Block((2, 3, 2, 3, 0, 2)),))
    grid = VoxelGrid.from_world(world)
    assert grid.occupied[:, -1].all()
    fig = plot_world(world, grid=grid, show_inflated=True)
    points = next(c for c in fig.axes[0].collections
                  if str(c.get_label()).startswith("inflated voxels"))
    ys = points._offsets3d[1]
    assert len(ys) and max(ys) <= 6.8  # the margin round the block only
