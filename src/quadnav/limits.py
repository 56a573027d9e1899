"""Size guards: what a command will build, estimated from its arguments before anything
is allocated, and refused past a limit that a flag raises.

Every command that builds a grid (and what hangs off it: the 14-ray table, the
transition table, a planner's per-voxel arrays, the learner's network and fit
buffers) calls one check here first, so a ``--resolution 0.002`` or a
``--hidden-units 1000000`` is one line and exit code 2, not minutes of swapping
and a ``MemoryError``. The defaults keep a command under about 4 GB:

- :data:`DEFAULT_MAX_VOXELS` grid voxels (``--max-voxels``);
- :data:`DEFAULT_MAX_MEMORY_GB` of estimated arrays (``--max-memory-gb``);
- :data:`DEFAULT_MAX_DRAWN_BLOCKS` blocks in a 3D picture (``--max-blocks``);
- :data:`DEFAULT_MAX_SIM_STEPS` steps of a RotorPy flight (``--max-sim-steps``).

The voxel count is the one :meth:`quadnav.grid.VoxelGrid.from_world` builds,
``prod(ceil(extent / resolution))``, computed in floating point so that absurd
arguments cannot overflow on the way to the refusal.

>>> check_grid([0, 0, 0], [5, 4, 2], 0.25, Limits())
2560
>>> check_grid([0, 0, 0], [5, 4, 2], 0.002, Limits())  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
quadnav.errors.SizeLimitError: the grid would have 5,000,000,000 voxels (2500 x 2000 x ...
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from quadnav.errors import SizeLimitError

__all__ = [
    "ASTAR_BYTES_PER_VOXEL",
    "DEFAULT_MAX_DRAWN_BLOCKS",
    "DEFAULT_MAX_MEMORY_GB",
    "DEFAULT_MAX_SIM_STEPS",
    "DEFAULT_MAX_VOXELS",
    "DSTAR_BYTES_PER_VOXEL",
    "GENERALIST_BYTES_PER_VOXEL",
    "GRID_BYTES_PER_VOXEL",
    "LEARNER_BYTES_PER_VOXEL",
    "Limits",
    "check_blocks",
    "check_flight",
    "check_grid",
    "check_learner",
    "check_memory",
    "fit_bytes",
    "grid_shape",
    "network_bytes",
]

DEFAULT_MAX_VOXELS = 30_000_000
"""Grid voxels at most (30 M voxels: 30 MB of occupancy, ~0.5 GB under A*)."""

DEFAULT_MAX_MEMORY_GB = 3.0
"""Estimated arrays at most, GB (10^9 bytes): with the interpreter, torch and
numba, a command stays under about 4 GB."""

DEFAULT_MAX_DRAWN_BLOCKS = 20_000
"""Blocks drawn in one 3D picture at most (about 4 s with matplotlib)."""

DEFAULT_MAX_SIM_STEPS = 1_000_000
"""Simulation steps of one flight at most: 10^4 s at 100 Hz, ~0.4 GB of records."""

GRID_BYTES_PER_VOXEL = 1
"""The occupancy grid: one bool per voxel."""

RAYS_BYTES_PER_VOXEL = 14
"""The 14-ray table: one uint8 distance per ray and voxel."""

ASTAR_BYTES_PER_VOXEL = GRID_BYTES_PER_VOXEL + 1 + 8 + 4
"""A*: occupancy, the padded node state (uint8), g (float64) and the parent (int32)."""

DSTAR_BYTES_PER_VOXEL = GRID_BYTES_PER_VOXEL + RAYS_BYTES_PER_VOXEL + 1 + 8 * 4 + 1 + 2 * 24
"""D* Lite: occupancy, rays, the known map, g, rhs and the two keys (float64), the
queue flag, and a heap of capacity 2n of (k1, k2, vertex)."""

GENERALIST_BYTES_PER_VOXEL = (2 * GRID_BYTES_PER_VOXEL + 1 + (1 + 8 * 4 + 1 + 2 * 24)
                              + (1 + 1 + 8 + 4 + 3 * (8 + 4)))
"""The generalist on one world: occupancy (the grid and its pool's copy), the belief
row, its plan's D* Lite search (the known map, g, rhs and the two keys, the queue
flag, a heap of capacity 2n) and the first search's Dijkstra (the occupancy it
reads, the padded node state, g, the parent and three FIFO queues of keys and
nodes)."""

LEARNER_BYTES_PER_VOXEL = (GRID_BYTES_PER_VOXEL + RAYS_BYTES_PER_VOXEL
                           + 27 * (8 + 8 + 4) + 1 + 20 * 4)
"""The learner's task and the envs: occupancy, rays, the transition table (next
voxel int64, reward float64 and four bools for each of the 27 moves, a filled
flag) and a float32 observation of 20 values."""

_INPUT_SIZE = 23
"""The Q-network's input: the paper's 20-value state and the 3-value action."""


@dataclass(frozen=True)
class Limits:
    """The limits a command's arguments are checked against (the CLI's flags)."""

    max_voxels: int = DEFAULT_MAX_VOXELS
    """Grid voxels at most (``--max-voxels``)."""
    max_memory_gb: float = DEFAULT_MAX_MEMORY_GB
    """Estimated arrays at most, GB (``--max-memory-gb``)."""
    max_blocks: int = DEFAULT_MAX_DRAWN_BLOCKS
    """Blocks drawn in one picture at most (``--max-blocks``)."""
    max_sim_steps: int = DEFAULT_MAX_SIM_STEPS
    """Simulation steps of a flight at most (``--max-sim-steps``)."""

    @property
    def max_bytes(self) -> float:
        """``max_memory_gb`` in bytes."""
        return self.max_memory_gb * 1e9


def _voxels_per_axis(lower: Iterable[float], upper: Iterable[float],
                     resolution: float) -> list[float]:
    # The tolerance is VoxelGrid.from_world's: 5.0 / 0.25 stays 20 voxels.
    return [max(1.0, float(math.ceil((float(u) - float(lo)) / resolution - 1e-9)))
            if math.isfinite((float(u) - float(lo)) / resolution) else math.inf
            for lo, u in zip(lower, upper, strict=True)]


def grid_shape(lower: Iterable[float], upper: Iterable[float],
               resolution: float) -> tuple[int, int, int]:
    """Voxels per axis of the grid covering ``[lower, upper]`` at ``resolution`` m.

    >>> grid_shape([0, 0, 0], [5, 4, 2], 0.25)
    (20, 16, 8)
    """
    n = _voxels_per_axis(lower, upper, resolution)
    return (int(n[0]), int(n[1]), int(n[2]))


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:,.1f} GB" if nbytes >= 1e8 else f"{nbytes / 1e6:,.0f} MB"


def check_memory(nbytes: float, limits: Limits, what: str) -> None:
    """Refuse ``what`` (a phrase: "the learner's tables and network") if it needs
    more than ``limits.max_memory_gb``."""
    if not nbytes <= limits.max_bytes:
        shown = "more than 10^15 bytes" if not nbytes < 1e15 else f"about {_gb(nbytes)}"
        raise SizeLimitError(
            f"{what} would need {shown}, more than --max-memory-gb "
            f"{limits.max_memory_gb:g}; ask for less or raise --max-memory-gb")


def check_grid(lower: Iterable[float], upper: Iterable[float], resolution: float,
               limits: Limits, *, bytes_per_voxel: float = GRID_BYTES_PER_VOXEL,
               extra_bytes: float = 0.0, what: str = "the grid and its tables",
               smaller: str = "a coarser --resolution") -> int:
    """The voxel count of the grid a command will build; refused past the limits.

    ``bytes_per_voxel`` (e.g. :data:`LEARNER_BYTES_PER_VOXEL`) and ``extra_bytes``
    (e.g. :func:`network_bytes`) make the memory estimate that
    ``limits.max_memory_gb`` bounds. A non-positive resolution is left to the
    grid's own check. ``smaller`` is what the message suggests asking for instead.
    """
    if not (math.isfinite(resolution) and resolution > 0):
        return 0
    n = _voxels_per_axis(lower, upper, resolution)
    voxels = n[0] * n[1] * n[2]
    if not voxels <= limits.max_voxels:
        shape = " x ".join(f"{int(v)}" if v < 1e15 else f"{v:.3g}" for v in n)
        count = f"{voxels:,.0f}" if voxels < 1e15 else "more than 10^15"
        raise SizeLimitError(
            f"the grid would have {count} voxels ({shape} at {resolution:g} m), more than "
            f"--max-voxels {limits.max_voxels:,}; use {smaller} or raise --max-voxels")
    check_memory(voxels * bytes_per_voxel + extra_bytes, limits,
                 f"{what} ({int(voxels):,} voxels at {resolution:g} m)")
    return int(voxels)


def network_bytes(hidden_units: int, batch_size: int) -> float:
    """Memory of the Q-network's fit: weights, gradients and Adam's two moments
    (float32), and the activations of a mini-batch.

    >>> network_bytes(50, 20) < 1e5
    True
    """
    h = float(hidden_units)
    params = _INPUT_SIZE * h + h + h * h + h + h + 1
    return 4.0 * (4 * params + 4 * float(batch_size) * h)


def fit_bytes(max_epochs: int) -> float:
    """Memory of the per-epoch losses one fit preallocates (float64)."""
    return 8.0 * float(max_epochs)


def check_learner(lower: Iterable[float], upper: Iterable[float], resolution: float,
                  limits: Limits, *, hidden_units: int, batch_size: int,
                  max_epochs: int, runs: int = 1) -> int:
    """Refuse a learner (``runs`` of them at once, e.g. ``reproduce --jobs``) whose
    network, fit buffers, grid and tables would pass the limits; returns the voxels.
    """
    model = network_bytes(hidden_units, batch_size)
    check_memory(runs * model, limits, f"a Q-network of {hidden_units:,} hidden units")
    fit = fit_bytes(max_epochs)
    check_memory(runs * (model + fit), limits, f"a fit of up to {max_epochs:,} epochs")
    return check_grid(lower, upper, resolution, limits,
                      bytes_per_voxel=runs * LEARNER_BYTES_PER_VOXEL,
                      extra_bytes=runs * (model + fit),
                      what="the learner's grid, tables, network and fit"
                           + (f" for {runs} runs at once" if runs > 1 else ""))


def check_blocks(count: int, limits: Limits, what: str = "the picture") -> None:
    """Refuse to draw more than ``limits.max_blocks`` blocks (matplotlib's time grows
    with every face)."""
    if count > limits.max_blocks:
        raise SizeLimitError(
            f"{what} would draw {count:,} blocks, more than --max-blocks "
            f"{limits.max_blocks:,} (about 4 s per 20,000); raise --max-blocks")


def check_flight(length_m: float, speed_m_s: float, max_acceleration_m_s2: float,
                 sim_rate_hz: float, settle_time_s: float, limits: Limits,
                 max_jerk_m_s3: float = math.inf) -> float:
    """Refuse a flight whose simulation would take more than ``limits.max_sim_steps``
    steps; returns the shortest possible flight time, s.

    The trajectory flies ``length_m`` at ``speed_m_s`` at most, from rest to rest
    with at most ``max_acceleration_m_s2`` (which needs ``2 sqrt(L / a)`` at
    least) and ``max_jerk_m_s3`` (``(32 L / j)^(1/3)`` at least: jerk ``±j`` for a
    quarter of the time each), and the simulation runs ``settle_time_s`` beyond it
    at ``sim_rate_hz``: a lower bound, known before the trajectory is solved.

    >>> round(check_flight(5.0, 1.0, 3.0, 100.0, 5.0, Limits()), 3)
    10.0
    """
    length = max(float(length_m), 0.0)
    duration = length / speed_m_s
    if math.isfinite(max_acceleration_m_s2):
        duration = max(duration, 2.0 * math.sqrt(length / max_acceleration_m_s2))
    if math.isfinite(max_jerk_m_s3):
        duration = max(duration, (32.0 * length / max_jerk_m_s3) ** (1.0 / 3.0))
    duration += settle_time_s
    steps = duration * sim_rate_hz
    if not steps <= limits.max_sim_steps:
        raise SizeLimitError(
            f"the flight would take at least {steps:,.0f} simulation steps ({duration:,.0f} s "
            f"of flight at {sim_rate_hz:g} Hz), more than --max-sim-steps "
            f"{limits.max_sim_steps:,}; ask for a higher --max-acceleration-m-s2, "
            "--max-jerk-m-s3 or --speed, "
            "a lower --sim-rate-hz, or raise --max-sim-steps")
    return duration
