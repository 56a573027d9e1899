"""The learner's training set: one row per distinct state-action vector.

See docs/design.md, "The learner".

A repeated state-action pair overwrites its target. Lookup is O(1) through a
dict keyed on the vector's bytes; rows live in preallocated arrays that double
when full (the original scanned a Python list for every update).

>>> import numpy as np
>>> ts = TrainingSet(width=3)
>>> ts.add(np.array([1, 2, 3], np.float32), 5.0)
0
>>> ts.add(np.array([1, 2, 3], np.float32), 7.0)  # same pair: overwrite
0
>>> len(ts), float(ts.targets[0])
(1, 7.0)
"""

from __future__ import annotations

import numpy as np

__all__ = ["TrainingSet"]


class TrainingSet:
    """Deduplicated rows ``(inputs, target)`` in float32.

    Parameters
    ----------
    width
        Length of an input vector (23 for the Q-network).
    capacity
        Rows allocated up front; the arrays double when full.
    """

    def __init__(self, width: int, capacity: int = 1024) -> None:
        self.width = int(width)
        self._inputs = np.empty((max(1, capacity), self.width), dtype=np.float32)
        self._targets = np.empty(max(1, capacity), dtype=np.float32)
        self._rows: dict[bytes, int] = {}
        self._size = 0

    def __len__(self) -> int:
        return self._size

    @property
    def inputs(self) -> np.ndarray:
        """``(n, width)`` view of the stored input vectors (valid until the next add)."""
        return self._inputs[: self._size]

    @property
    def targets(self) -> np.ndarray:
        """``(n,)`` view of the stored targets (valid until the next add)."""
        return self._targets[: self._size]

    def add(self, vector: np.ndarray, target: float) -> int:
        """Store ``target`` for ``vector`` (overwriting an equal vector's); returns its row."""
        row_vector = np.ascontiguousarray(vector, dtype=np.float32)
        if row_vector.shape != (self.width,):
            raise ValueError(f"vector must have shape ({self.width},), got {row_vector.shape}")
        key = row_vector.tobytes()
        row = self._rows.get(key)
        if row is None:
            row = self._size
            if row == len(self._targets):
                self._grow()
            self._inputs[row] = row_vector
            self._rows[key] = row
            self._size += 1
        self._targets[row] = target
        return row

    def row_of(self, vector: np.ndarray) -> int | None:
        """Row holding ``vector``, or None."""
        return self._rows.get(np.ascontiguousarray(vector, dtype=np.float32).tobytes())

    def _grow(self) -> None:
        capacity = 2 * len(self._targets)
        inputs = np.empty((capacity, self.width), dtype=np.float32)
        targets = np.empty(capacity, dtype=np.float32)
        inputs[: self._size] = self._inputs[: self._size]
        targets[: self._size] = self._targets[: self._size]
        self._inputs, self._targets = inputs, targets
