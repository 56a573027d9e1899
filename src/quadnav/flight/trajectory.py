"""Waypoints to a smooth trajectory: RotorPy's minimum-snap polynomials.

The trajectory is RotorPy's :class:`~rotorpy.trajectories.minsnap.MinSnap`
(Mellinger & Kumar 2011), 7th-order pieces timed by a constant mean speed.
Sparse waypoints give long pieces, and a min-snap piece can bow far from its
straight segment (half a metre on the paper map). :func:`safe_trajectory`
therefore samples the trajectory and, for every piece that leaves the free
voxels or comes closer than ``robot_radius + tracking_margin`` to a block,
restores the dropped path waypoint in the middle of that piece and solves
again — the fix of Richter, Bry & Roy (2016) for polynomial trajectories. A
piece between two neighbouring path points gets the midpoint of their straight
segment as a waypoint instead, and one that cannot be split further has its
neighbours split: a short piece beside a long one bows under the long one's
pull.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadnav.errors import QuadnavError
from quadnav.worlds import World

__all__ = [
    "MIN_SEGMENT_M",
    "SafeTrajectory",
    "TrajectoryError",
    "block_distances",
    "min_snap",
    "safe_trajectory",
    "sample_positions",
]


class TrajectoryError(QuadnavError):
    """RotorPy's min-snap solver built no trajectory through the waypoints."""


MIN_SEGMENT_M = 0.1
"""RotorPy's MinSnap drops waypoints closer than this to the previous one (m)."""

SAMPLE_DT_S = 0.01
"""Time step at which trajectories are checked, s."""


def block_distances(world: World, points: np.ndarray) -> np.ndarray:
    """Distance (m) from each of ``points`` (``(N, 3)``) to the nearest block (inf if none).

    >>> from quadnav.worlds import paper_world
    >>> block_distances(paper_world(), np.array([[-1.25, -0.75, 1.0], [-2.0, -0.75, 1.0]])).tolist()
    [0.0, 0.5]
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if not world.blocks:
        return np.full(len(pts), np.inf)
    lower = np.array([b.lower for b in world.blocks])
    upper = np.array([b.upper for b in world.blocks])
    gaps = np.maximum(0.0, np.maximum(lower[None] - pts[:, None], pts[:, None] - upper[None]))
    distances: np.ndarray = np.linalg.norm(gaps, axis=-1).min(axis=1)
    return distances


def min_snap(waypoints: np.ndarray, speed_m_s: float) -> object:
    """RotorPy's minimum-snap trajectory through ``waypoints`` (``(n, 3)``, m).

    Pieces last ``length / speed_m_s``; the speed at each piece's midpoint is
    capped at 3 × ``speed_m_s``, or, where RotorPy's QP finds no solution with that
    cap (a short last piece after a long one, say), at 10 × and then 1000 ×
    (the caller's checks slow a trajectory down that accelerates too hard); the
    trajectory starts and ends at rest with zero yaw. Waypoints closer than
    :data:`MIN_SEGMENT_M` to the previous one are merged first (RotorPy's MinSnap
    mis-times pieces when it drops them itself).

    >>> traj = min_snap(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]]), 0.5)
    >>> traj.t_keyframes.tolist()
    [0.0, 2.0]
    """
    from rotorpy.trajectories.minsnap import MinSnap

    points = merge_close(np.asarray(waypoints, dtype=float))
    for cap in _SPEED_CAPS:
        try:
            return MinSnap(points, v_avg=speed_m_s, v_max=cap * speed_m_s, verbose=False)
        except TypeError:
            continue  # the QP had no solution: RotorPy indexes the solver's None
        except (ValueError, ArithmeticError) as exc:  # cvxopt: a singular, ill-scaled problem
            raise TrajectoryError(f"RotorPy's min-snap solver failed at {speed_m_s:.3g} m/s "
                                  f"({exc}); try another --speed, --max-acceleration-m-s2 "
                                  "or --max-jerk-m-s3") from None
    raise TrajectoryError(f"RotorPy's min-snap problem has no solution through these "
                          f"{len(points)} waypoints at {speed_m_s:.3g} m/s; try another --speed")


_SPEED_CAPS = (3.0, 10.0, 1000.0)
"""Midpoint speed caps tried in turn, × the average speed."""


def merge_close(points: np.ndarray) -> np.ndarray:
    """``points`` (``(n, 3)``, m) without those closer than :data:`MIN_SEGMENT_M` to the
    previous kept one; the first and last points are always kept.

    >>> merge_close(np.array([[0.0, 0, 0], [0.05, 0, 0], [1.0, 0, 0], [1.02, 0, 0]])).tolist()
    [[0.0, 0.0, 0.0], [1.02, 0.0, 0.0]]
    """
    pts = np.asarray(points, dtype=float)
    return pts[_merge_close_indices(pts, np.arange(len(pts)))]


def _merge_close_indices(points: np.ndarray, kept: np.ndarray) -> np.ndarray:
    out = [int(kept[0])]
    for i in kept[1:]:
        if np.linalg.norm(points[i] - points[out[-1]]) >= MIN_SEGMENT_M:
            out.append(int(i))
    if len(kept) > 1 and out[-1] != kept[-1]:
        # The goal replaces the last kept point when the two are too close.
        if len(out) > 1:
            out[-1] = int(kept[-1])
        else:
            out.append(int(kept[-1]))
    return np.array(out, dtype=np.int64)


def duration_s(trajectory: object) -> float:
    """Length in time of a RotorPy MinSnap trajectory, s (0 for a single point)."""
    keyframes = getattr(trajectory, "t_keyframes", None)
    return 0.0 if keyframes is None else float(keyframes[-1])


def sample_positions(
    trajectory: object, dt_s: float = SAMPLE_DT_S
) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and desired positions (m) of a trajectory every ``dt_s``, end included."""
    end = duration_s(trajectory)
    times = np.append(np.arange(0.0, end, dt_s), end)
    update = trajectory.update  # type: ignore[attr-defined]
    return times, np.array([update(t)["x"] for t in times])


@dataclass(frozen=True, eq=False)
class SafeTrajectory:
    """A trajectory and the path waypoints it passes through.

    Attributes
    ----------
    trajectory
        The RotorPy MinSnap object (``update(t)`` gives the flat outputs).
    waypoints
        ``(m, 3)`` waypoints it interpolates, m.
    keep
        Their positions along the path (float): ``i`` for path point ``i``,
        ``i + 0.5`` for the midpoint of the segment from point ``i`` to ``i + 1``.
    speed_m_s
        The mean speed it was timed with, m/s: the one asked for, or lower when
        that asked for more than the acceleration limit.
    safe
        Whether the sampled trajectory stays inside the bounds and clear of the
        blocks by the requested clearance; False when even all restored
        waypoints could not achieve it.
    min_clearance_m
        Smallest distance from the sampled trajectory to a block, m.
    peak_acceleration_m_s2
        Largest desired acceleration along it, m/s².
    peak_jerk_m_s3
        Largest desired jerk along it, m/s³.
    """

    trajectory: object
    waypoints: np.ndarray
    keep: np.ndarray
    speed_m_s: float
    safe: bool
    min_clearance_m: float
    peak_acceleration_m_s2: float
    peak_jerk_m_s3: float


@dataclass(frozen=True)
class _Check:
    unsafe: set[int]
    min_clearance_m: float
    peak_acceleration_m_s2: float
    peak_jerk_m_s3: float


def _check(world: World, trajectory: object, clearance_m: float, bounds_margin_m: float
           ) -> _Check:
    end = duration_s(trajectory)
    times = np.append(np.arange(0.0, end, SAMPLE_DT_S), end)
    update = trajectory.update  # type: ignore[attr-defined]
    flats = [update(t) for t in times]
    points = np.array([f["x"] for f in flats])
    acceleration = max(float(np.linalg.norm(f["x_ddot"])) for f in flats)
    jerk = max(float(np.linalg.norm(f["x_dddot"])) for f in flats)
    keyframes = trajectory.t_keyframes  # type: ignore[attr-defined]
    clearance = block_distances(world, points)
    inside = np.all((points >= np.add(world.lower, bounds_margin_m))
                    & (points <= np.subtract(world.upper, bounds_margin_m)), axis=1)
    bad = ~inside | (clearance < clearance_m)
    piece = np.clip(np.searchsorted(keyframes, times[bad], side="right") - 1, 0,
                    len(keyframes) - 2)
    return _Check({int(p) for p in piece}, float(clearance.min(initial=np.inf)), acceleration,
                  jerk)


def _splits(dense: np.ndarray, kept: np.ndarray, p: int) -> list[int]:
    """The waypoints (indices in ``dense``) to restore for the unsafe piece ``p``: its
    own split point, or, when it cannot be split further, its neighbours'. A min-snap
    piece bows under its neighbours' pull too (the trajectory is smooth through each
    waypoint), so a short piece beside a long one can stay unsafe however finely it
    is split, and splitting the long one cures it."""
    own = _split_point(dense, int(kept[p]), int(kept[p + 1]))
    if own >= 0:
        return [own]
    return [c for q in (p - 1, p + 1) if 0 <= q < len(kept) - 1
            for c in [_split_point(dense, int(kept[q]), int(kept[q + 1]))] if c >= 0]


def _split_point(dense: np.ndarray, a: int, b: int) -> int:
    """The waypoint (index in ``dense``) that splits the piece from ``dense[a]`` to
    ``dense[b]``, or −1 when it cannot be split.

    The path point halfway between the two by index, or the one nearest to it that
    RotorPy keeps (at least :data:`MIN_SEGMENT_M` from both ends: a path that loops
    back can put the halfway point onto an end); between neighbouring path points
    the midpoint of their segment.
    """

    def kept_apart(c: int) -> bool:
        return bool(min(np.linalg.norm(dense[c] - dense[a]),
                        np.linalg.norm(dense[b] - dense[c])) >= MIN_SEGMENT_M)

    half = (a + b) // 4 * 2  # path points are the even indices
    if half <= a:
        half += 2
    for offset in range(0, b - a, 2):
        for c in (half - offset, half + offset) if offset else (half,):
            if a < c < b and kept_apart(c):
                return c
    if b - a == 2 and a % 2 == 0 and kept_apart(a + 1):
        return a + 1
    return -1


def safe_trajectory(
    world: World,
    path: np.ndarray,
    keep: np.ndarray,
    speed_m_s: float,
    clearance_m: float,
    max_acceleration_m_s2: float = np.inf,
    max_rounds: int = 30,
    bounds_margin_m: float = 0.0,
    max_jerk_m_s3: float = np.inf,
) -> SafeTrajectory:
    """A min-snap trajectory through ``path[keep]`` refined until it is safe and feasible.

    Each round restores, for every unsafe piece, the path waypoint halfway
    between the piece's two ends by index (or the nearest one RotorPy keeps); a
    piece between neighbouring path points gets the midpoint of their segment (on
    the path's straight line, so as clear of the blocks as the path itself there),
    and its halves cannot be split further: for such a piece its neighbours are
    split instead (:func:`_splits`). ``clearance_m`` is the distance to keep
    from every block (robot radius plus a tracking margin), ``bounds_margin_m`` the
    distance to keep inside the world's bounds (the judge counts a flown point out
    of bounds, so the tracking margin alone). Once the geometry is safe (or no
    piece can be split further), a trajectory whose desired acceleration exceeds
    ``max_acceleration_m_s2`` (or whose jerk exceeds ``max_jerk_m_s3``) is slowed
    down as a whole: acceleration grows with the square of a time scaling and jerk
    with its cube, and the curve itself stays unchanged.

    At most ``max_rounds`` refinements; the result always describes the trajectory
    it returns (the last one built and checked), even when the rounds run out.
    """
    points = np.asarray(path, dtype=float)
    speed = float(speed_m_s)
    if len(keep) < 2:
        kept = np.asarray(keep, dtype=np.int64)
        return SafeTrajectory(min_snap(points[kept], speed), points[kept],
                              kept.astype(float), speed, True,
                              world.distance_to_blocks(points[kept[0]]), 0.0, 0.0)
    # The path with the midpoint of every segment between its points: path point i is
    # dense[2 i], the midpoint of segment i dense[2 i + 1].
    dense = np.empty((2 * len(points) - 1, 3))
    dense[0::2] = points
    dense[1::2] = 0.5 * (points[:-1] + points[1:])
    kept = 2 * np.asarray(keep, dtype=np.int64)
    for round_ in range(max_rounds + 1):
        kept = _merge_close_indices(dense, kept)
        trajectory = min_snap(dense[kept], speed)
        check = _check(world, trajectory, clearance_m, bounds_margin_m)
        if round_ == max_rounds:
            break
        added = np.array([c for p in check.unsafe for c in _splits(dense, kept, p)],
                         dtype=np.int64)
        refined = _merge_close_indices(dense, np.union1d(kept, added))
        if not np.array_equal(refined, kept):
            kept = refined
            continue
        # The geometry is as safe as the path allows (a trajectory that cannot keep the
        # clearance is still slowed: a larger vehicle's tracking lag needs it most).
        scale = 1.0
        if check.peak_acceleration_m_s2 > max_acceleration_m_s2 * (1 + 1e-6):
            scale = float(np.sqrt(max_acceleration_m_s2 / check.peak_acceleration_m_s2))
        if check.peak_jerk_m_s3 > max_jerk_m_s3 * (1 + 1e-6):
            scale = min(scale, float(np.cbrt(max_jerk_m_s3 / check.peak_jerk_m_s3)))
        if scale == 1.0:
            break
        # 1 % below the exact factor so that sampling does not leave it just above.
        speed *= 0.99 * scale
    return SafeTrajectory(trajectory, dense[kept], kept / 2.0, speed, not check.unsafe,
                          check.min_clearance_m, check.peak_acceleration_m_s2,
                          check.peak_jerk_m_s3)
