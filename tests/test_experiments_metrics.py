"""Scores of a run: success per block of 5, first success, last-20 rate, mean ± std."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadnav.experiments.metrics import (
    first_success,
    mean_std,
    success_per_block,
    success_rate_last,
)


def test_success_per_block_exact() -> None:
    flags = [True] * 5 + [False, True, False, True, False] + [True, True]
    assert success_per_block(flags, 5).tolist() == [1.0, 0.4, 1.0]
    assert success_per_block([], 5).tolist() == []
    with pytest.raises(ValueError, match="block"):
        success_per_block(flags, 0)


def test_first_success_and_last_rate() -> None:
    assert first_success([False, False, False]) is None
    assert first_success([False, True, True]) == 1
    flags = [False] * 80 + [True] * 15 + [False] * 5
    assert success_rate_last(flags, 20) == 0.75
    assert success_rate_last([True, False], 20) == 0.5
    assert math.isnan(success_rate_last([], 20))
    with pytest.raises(ValueError, match="count"):
        success_rate_last(flags, 0)


def test_mean_std_skips_missing() -> None:
    assert mean_std([2.0, 4.0, None, math.nan]) == (3.0, 1.0, 2)
    mean, std, count = mean_std([None])
    assert math.isnan(mean) and math.isnan(std) and count == 0


@given(st.lists(st.booleans(), max_size=60), st.integers(1, 9))
def test_block_rates_add_up_to_the_successes(flags: list[bool], block: int) -> None:
    rates = success_per_block(flags, block)
    sizes = [len(flags[i:i + block]) for i in range(0, len(flags), block)]
    assert len(rates) == len(sizes)
    assert np.all((rates >= 0) & (rates <= 1))
    assert round(float(np.dot(rates, sizes))) == sum(flags)
