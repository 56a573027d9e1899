"""What a flight leaves behind: the data as CSV, tracking plots, a 3D plot, a video.

Every file is written atomically (:func:`quadnav.io.atomic_path`). Figures use
matplotlib's Agg backend through :mod:`quadnav.plots`; the animation reuses one
figure and streams its frames to imageio-ffmpeg (mp4) or Pillow (GIF).
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from quadnav.flight.judge import FlightResult
from quadnav.flight.simulate import FlightData
from quadnav.io import atomic_path
from quadnav.plots import draw_world, new_figure, save_figure
from quadnav.worlds import World

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "CSV_COLUMNS",
    "plot_flight",
    "plot_tracking",
    "write_animation",
    "write_csv",
]

CSV_COLUMNS: tuple[str, ...] = (
    "time_s",
    "x_m", "y_m", "z_m",
    "vx_m_s", "vy_m_s", "vz_m_s",
    "qx", "qy", "qz", "qw",
    "wx_rad_s", "wy_rad_s", "wz_rad_s",
    "rotor1_rad_s", "rotor2_rad_s", "rotor3_rad_s", "rotor4_rad_s",
    "x_des_m", "y_des_m", "z_des_m",
    "vx_des_m_s", "vy_des_m_s", "vz_des_m_s",
    "cmd_rotor1_rad_s", "cmd_rotor2_rad_s", "cmd_rotor3_rad_s", "cmd_rotor4_rad_s",
    "cmd_thrust_n", "cmd_mx_n_m", "cmd_my_n_m", "cmd_mz_n_m",
    "wind_x_m_s", "wind_y_m_s", "wind_z_m_s",
)
"""Columns of the flight CSV: state, desired flat outputs, commands and wind, SI units."""

ARM_DRAWN_M = 0.15
"""Shortest drawn arm length of the quadrotor in the animation, m (the Crazyflie's is
0.043 m, drawn ×3.5; the Hummingbird's 0.17 m arms are drawn to scale)."""


def write_csv(data: FlightData, path: str | os.PathLike[str]) -> None:
    """Write the flight data as CSV with the header :data:`CSV_COLUMNS`, one row per step."""
    table = np.column_stack([
        data.time_s, data.position_m, data.velocity_m_s, data.quaternion,
        data.angular_velocity_rad_s, data.rotor_speeds_rad_s, data.desired_position_m,
        data.desired_velocity_m_s, data.cmd_motor_speeds_rad_s, data.cmd_thrust_n,
        data.cmd_moment_n_m, data.wind_m_s,
    ])
    buffer = io.StringIO()
    np.savetxt(buffer, table, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
               fmt="%.9g")
    with atomic_path(path) as tmp:
        tmp.write_text(buffer.getvalue())


def plot_tracking(result: FlightResult) -> Figure:
    """Position and velocity, actual (solid) against desired (dashed), over time."""
    data = result.data
    fig, axes = new_figure(2, 1, figsize=(9, 6.5), sharex=True)
    colors = ("tab:red", "tab:green", "tab:blue")
    rows = ((data.position_m, data.desired_position_m, "position (m)"),
            (data.velocity_m_s, data.desired_velocity_m_s, "velocity (m/s)"))
    for ax, (actual, desired, label) in zip(axes, rows, strict=True):
        for k, axis in enumerate("xyz"):
            ax.plot(data.time_s, actual[:, k], color=colors[k], lw=1.6, label=f"{axis}")
            ax.plot(data.time_s, desired[:, k], color=colors[k], lw=1.2, ls="--",
                    label=f"{axis} desired")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(ncol=3, fontsize=8, loc="best")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(f"{_headline(result)}: tracking of the min-snap trajectory "
                      f"({result.trajectory_speed_m_s:.2g} m/s mean)")
    fig.tight_layout()
    return fig


def _headline(result: FlightResult) -> str:
    if result.success:
        return f"clean flight, {result.flight_time_s:.1f} s"
    return "COLLISION" if result.collided else "goal missed"


def _draw_plan(ax: Any, result: FlightResult) -> None:
    ax.plot(*result.path.T, color="0.35", lw=1.0, ls=":", marker=".", ms=3,
            label="planned path")
    ax.plot(*result.waypoints.T, ls="none", marker="D", ms=5, color="tab:purple",
            mec="k", mew=0.5, label=f"waypoints ({len(result.waypoints)})")


def _draw_top_view(ax: Any, world: World, result: FlightResult, *, flown: bool = True,
                   legend: bool = True) -> None:
    from matplotlib.patches import FancyBboxPatch, Rectangle

    radius = result.settings.collision_radius_m
    for i, block in enumerate(world.blocks):
        x0, x1, y0, y1 = block.extents[:4]
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=(*block.color, 0.45), lw=0))
        # A rectangle padded by a disc of the robot radius: where the centre must not go.
        ax.add_patch(FancyBboxPatch(
            (x0, y0), x1 - x0, y1 - y0, boxstyle=f"round,pad={radius}", fill=False,
            ls="--", lw=0.8, ec="0.3", label=f"robot radius {radius:g} m" if i == 0 else None))
    ax.plot(*result.path[:, :2].T, color="0.35", lw=1.0, ls=":", marker=".", ms=3,
            label="planned path")
    ax.plot(*result.waypoints[:, :2].T, ls="none", marker="D", ms=5, color="tab:purple",
            mec="k", mew=0.5, label="waypoints")
    if flown:
        ax.plot(*result.data.position_m[:, :2].T, color="tab:blue", lw=2, label="flown")
    start, goal = world.endpoints()
    ax.plot(*start[:2], "o", color="tab:green", mec="k", ms=8, label="start")
    ax.plot(*goal[:2], "*", color="gold", mec="k", ms=12, label="goal")
    if flown and result.first_collision_m is not None:
        ax.plot(*result.first_collision_m[:2], "X", color="red", ms=10, label="first collision")
    lo, hi = world.lower, world.upper
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    if legend:
        ax.set_title("top view (x–y)")
        ax.legend(fontsize=7, loc="best")
    else:
        ax.set_title(f"top view (x–y); dashed: robot radius {radius:g} m", fontsize=9)


def plot_flight(world: World, result: FlightResult, *, title: str | None = None) -> Figure:
    """The world, planned path, waypoints and flown trajectory: in 3D and from above."""
    from quadnav.plots import _pyplot

    fig = _pyplot().figure(figsize=(13, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    draw_world(ax, world)
    _draw_plan(ax, result)
    ax.plot(*result.data.position_m.T, color="tab:blue", lw=2, label="flown")
    if result.first_collision_m is not None:
        ax.scatter(*result.first_collision_m, s=90, c="red", marker="X", depthshade=False,
                   label="first collision")
    ax.legend(loc="upper left", fontsize=7)
    ax.view_init(elev=35, azim=-60)
    _draw_top_view(fig.add_subplot(1, 2, 2), world, result)
    fig.suptitle(title or f"{world.name}: {_headline(result)}, {result.flight_distance_m:.2f} m "
                          f"flown at {result.trajectory_speed_m_s:.2g} m/s mean, min clearance "
                          f"{result.min_clearance_m:.3f} m")
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.1, top=0.9, wspace=0.12)
    return fig


def save_plots(world: World, result: FlightResult, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write ``tracking.png`` and ``flight_3d.png`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    tracking, flight = out / "tracking.png", out / "flight_3d.png"
    save_figure(plot_tracking(result), tracking)
    save_figure(plot_flight(world, result), flight)
    return [tracking, flight]


def _frame_times(duration_s: float, fps: float, max_frames: int) -> np.ndarray:
    """Sim times of the frames: ``fps`` per simulated second, at most ``max_frames``."""
    count = min(max_frames, int(np.floor(duration_s * fps)) + 1)
    return np.linspace(0.0, duration_s, max(count, 2))


def write_animation(
    world: World,
    result: FlightResult,
    path: str | os.PathLike[str],
    *,
    fps: float = 20.0,
    max_frames: int = 300,
    size_px: tuple[int, int] = (960, 432),
    progress: bool = False,
) -> int:
    """Write an mp4 (or a GIF, by the suffix) of the quadrotor flying; return the frame count.

    One frame per ``1 / fps`` s of simulated time, fewer when that exceeds
    ``max_frames`` (the video then plays faster than real time). The arms are
    drawn at least :data:`ARM_DRAWN_M` long, turned by the flown attitude, with a trail;
    a top view beside the 3D view shows the clearance to the blocks (the dashed
    outline is the robot radius). ``size_px`` should be multiples of 16 for mp4.
    """
    import imageio.v2 as imageio
    from scipy.spatial.transform import Rotation

    from quadnav.plots import _pyplot

    data = result.data
    times = _frame_times(float(data.time_s[-1]), fps, max_frames)
    steps = np.clip(np.searchsorted(data.time_s, times), 0, len(data) - 1)
    dpi = 80
    fig = _pyplot().figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    ax = fig.add_subplot(1, 2, 1, projection="3d", position=(0.0, 0.02, 0.58, 0.9))
    draw_world(ax, world)
    _draw_plan(ax, result)
    top = fig.add_axes((0.64, 0.12, 0.34, 0.76))
    _draw_top_view(top, world, result, flown=False, legend=False)
    top_trail, = top.plot([], [], color="tab:blue", lw=2, animated=True)
    top_body, = top.plot([], [], ls="none", marker="o", ms=6, color="tab:orange", mec="k",
                         animated=True)
    trail, = ax.plot([], [], [], color="tab:blue", lw=2, label="flown", animated=True)
    arms = [ax.plot([], [], [], color="k", lw=2.5, animated=True)[0] for _ in range(2)]
    arm_m = max(ARM_DRAWN_M, result.settings.vehicle_model.arm_m)
    scale = arm_m / result.settings.vehicle_model.arm_m
    body, = ax.plot([], [], [], ls="none", marker="o", ms=5, color="tab:orange",
                    mec="k", label=f"{result.settings.vehicle}" + (
                        "" if scale == 1.0 else f" (arms ×{scale:.1f})"), animated=True)
    ax.legend(loc="upper left", fontsize=6)
    ax.view_init(elev=35, azim=-60)
    title = fig.suptitle("", fontsize=10, animated=True)
    # The view never moves: draw the world once and blit the moving artists over it.
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    tips = arm_m / np.sqrt(2) * np.array([[1, 1, 0], [-1, -1, 0], [1, -1, 0], [-1, 1, 0]])
    rotations = Rotation.from_quat(data.quaternion[steps]).as_matrix()
    suffix = Path(path).suffix.lower()
    options: dict[str, Any] = (
        {"duration": 1000.0 / fps, "loop": 0} if suffix == ".gif"
        else {"fps": fps, "codec": "libx264", "quality": 7, "macro_block_size": 16,
              "ffmpeg_log_level": "error"}
    )
    frames = range(len(steps))
    if progress:
        from tqdm import tqdm

        frames = tqdm(frames, desc="rendering", unit="frame", leave=False, disable=None)
    try:
        with atomic_path(path) as tmp, imageio.get_writer(tmp, mode="I", **options) as writer:
            for f in frames:
                i = steps[f]
                p = data.position_m[i]
                trail.set_data_3d(*data.position_m[: i + 1].T)
                ends = p + tips @ rotations[f].T
                for arm, (a, b) in zip(arms, ((0, 1), (2, 3)), strict=True):
                    arm.set_data_3d(*np.stack([ends[a], ends[b]]).T)
                body.set_data_3d([p[0]], [p[1]], [p[2]])
                top_trail.set_data(data.position_m[: i + 1, 0], data.position_m[: i + 1, 1])
                top_body.set_data([p[0]], [p[1]])
                title.set_text(f"{world.name}: t = {times[f]:4.1f} s of {times[-1]:.1f} s, "
                               f"{result.trajectory_speed_m_s:.2g} m/s mean — {_headline(result)}")
                fig.canvas.restore_region(background)
                for artist in (trail, *arms, body):
                    ax.draw_artist(artist)
                top.draw_artist(top_trail)
                top.draw_artist(top_body)
                fig.draw_artist(title)
                writer.append_data(  # type: ignore[attr-defined, unused-ignore]  # typed in newer imageio
                    np.asarray(fig.canvas.buffer_rgba())[..., :3])
    finally:
        _pyplot().close(fig)
    return len(steps)
