"""RGB frames of an episode: the world in 3D, the path flown so far and the 14 rays.

One matplotlib figure (Agg canvas, not registered with pyplot, so many envs never
trigger pyplot's open-figure warning) is kept per env; a new world redraws the
static part, each frame only moves the path, the robot marker and the rays.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadnav.navigation import NavigationTask
from quadnav.sensing import RAY_DIRECTIONS

__all__ = ["FrameRenderer"]


class FrameRenderer:
    """Draws frames of one env as ``(height, width, 3)`` uint8 arrays.

    Parameters
    ----------
    width, height
        Frame size in pixels.
    """

    def __init__(self, width: int = 480, height: int = 360) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 80
        self.figure = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        self.figure.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.95)
        self.ax: Any = self.figure.add_subplot(projection="3d")
        self.task: NavigationTask | None = None
        self._path: Any = None
        self._robot: Any = None
        self._rays: Any = None

    def _draw_static(self, task: NavigationTask) -> None:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        from quadnav.plots import draw_world

        ax = self.ax
        ax.clear()
        if task.world is not None:
            draw_world(ax, task.world, grid=task.grid)
        (self._path,) = ax.plot([], [], [], "-", color="tab:blue", lw=2, label="path")
        (self._robot,) = ax.plot([], [], [], "o", color="tab:blue", ms=6, mec="k")
        self._rays = Line3DCollection([], linewidths=1.0)
        ax.add_collection3d(self._rays, autolim=False)
        ax.view_init(elev=35, azim=-60)
        ax.legend(loc="upper left", fontsize=7)
        self.task = task

    def frame(self, task: NavigationTask, path: np.ndarray) -> np.ndarray:
        """A frame of ``task``'s world with the voxel ``path`` (``(n, 3)``, last = robot)."""
        if task is not self.task:
            self._draw_static(task)
        grid = task.grid
        points = grid.index_to_point(np.asarray(path, dtype=np.int64).reshape(-1, 3))
        self._path.set_data_3d(points[:, 0], points[:, 1], points[:, 2])
        here = points[-1]
        self._robot.set_data_3d([here[0]], [here[1]], [here[2]])
        readings = task.sensor.read(path[-1]).astype(float)
        hit = readings > 0
        reach = np.where(hit, readings, task.sensor.max_range) * grid.resolution
        ends = here + RAY_DIRECTIONS * reach[:, None]
        self._rays.set_segments([[here, end] for end in ends])
        self._rays.set_color(["tab:red" if h else "0.6" for h in hit])
        self.ax.set_title(f"step {len(path) - 1}", fontsize=9)
        self.canvas.draw()
        rgba = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[..., :3])

    def close(self) -> None:
        """Drop the figure."""
        self.figure.clear()
        self.task = None
