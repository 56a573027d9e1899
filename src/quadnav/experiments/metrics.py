"""Scores of a training run, as the paper reports them.

A success is an episode that reached the goal (docs/design.md, "Departures": the
original's persistent counter, which only counted collision-free episodes, is not
reproduced). The
paper's success rate is computed over consecutive blocks of 5 episodes.

>>> success_per_block([True, False, True, True, True, False, False], block=5)
array([0.8, 0. ])
>>> first_success([False, False, True]), success_rate_last([False, True, True], 2)
(2, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["first_success", "mean_std", "success_per_block", "success_rate_last"]


def success_per_block(reached: Sequence[bool], block: int = 5) -> np.ndarray:
    """Fraction of successful episodes in each block of ``block`` consecutive episodes.

    A last, incomplete block is scored over the episodes it has.

    Parameters
    ----------
    reached
        Whether each episode, in order, reached the goal.
    block
        Episodes per block (the paper: 5).

    Returns
    -------
    numpy.ndarray
        ``ceil(len(reached) / block)`` fractions in [0, 1].
    """
    if block < 1:
        raise ValueError(f"block must be >= 1, got {block}")
    flags = np.asarray(reached, dtype=float)
    return np.array([flags[i:i + block].mean() for i in range(0, len(flags), block)])


def first_success(reached: Sequence[bool]) -> int | None:
    """Position (0-based) of the first episode that reached the goal, ``None`` if none did."""
    for position, flag in enumerate(reached):
        if flag:
            return position
    return None


def success_rate_last(reached: Sequence[bool], count: int = 20) -> float:
    """Fraction of the last ``count`` episodes (or all, if fewer) that reached the goal."""
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    tail = list(reached)[-count:]
    return float(np.mean(tail)) if tail else math.nan


def mean_std(values: Iterable[float | None]) -> tuple[float, float, int]:
    """Mean and population standard deviation of the finite values, and how many there were.

    ``None`` and NaN are left out (e.g. a seed that never reached the goal has no
    first success); with no finite value both statistics are NaN.

    >>> mean_std([1.0, 3.0, None])
    (2.0, 1.0, 2)
    """
    finite = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not finite:
        return math.nan, math.nan, 0
    return float(np.mean(finite)), float(np.std(finite)), len(finite)
