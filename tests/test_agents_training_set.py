"""The deduplicated training set: overwrite, growth, O(1) lookup against a dict oracle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadnav.agents import TrainingSet


def test_repeated_pair_overwrites_its_target() -> None:
    ts = TrainingSet(width=2)
    a, b = np.array([1.0, 2.0], np.float32), np.array([2.0, 1.0], np.float32)
    assert ts.add(a, 1.0) == 0
    assert ts.add(b, 2.0) == 1
    assert ts.add(a, -5.0) == 0
    assert len(ts) == 2
    assert ts.targets.tolist() == [-5.0, 2.0]
    assert ts.inputs.tolist() == [[1.0, 2.0], [2.0, 1.0]]
    assert ts.row_of(b) == 1 and ts.row_of(np.array([9.0, 9.0])) is None


def test_growth_keeps_rows() -> None:
    ts = TrainingSet(width=1, capacity=2)
    for k in range(9):
        ts.add(np.array([k], np.float32), float(10 * k))
    assert len(ts) == 9
    assert ts.inputs[:, 0].tolist() == list(range(9))
    assert ts.targets.tolist() == [10.0 * k for k in range(9)]


def test_wrong_width_is_rejected() -> None:
    with pytest.raises(ValueError, match="shape"):
        TrainingSet(width=3).add(np.zeros(2, np.float32), 0.0)


@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4), st.floats(-100, 100, width=32)),
                max_size=60))
def test_matches_a_dict_oracle(updates: list[tuple[int, int, float]]) -> None:
    ts = TrainingSet(width=2, capacity=1)
    oracle: dict[tuple[int, int], float] = {}
    for x, y, target in updates:
        ts.add(np.array([x, y], np.float32), target)
        oracle[(x, y)] = target
    assert len(ts) == len(oracle)
    stored = {(int(r[0]), int(r[1])): float(t)
              for r, t in zip(ts.inputs, ts.targets, strict=True)}
    assert stored == oracle
    # rows appear in the order their pair was first seen
    assert [tuple(int(v) for v in r) for r in ts.inputs] == list(oracle)
