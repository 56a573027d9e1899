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
