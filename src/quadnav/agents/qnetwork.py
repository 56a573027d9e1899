"""The paper's Q-network: a 23 → 50 → 50 → 1 ReLU MLP on state-action vectors.

The input is the 20-number state of :meth:`~quadnav.navigation.NavigationTask.observe`
(position, 14 rays, goal) followed by the action's offset (3). The 27 action
values of a state come from one batched forward pass over a ``(27, 23)`` matrix.

>>> import torch
>>> net = QNetwork(generator=torch.Generator().manual_seed(0))
>>> net(torch.zeros(27, INPUT_SIZE)).shape
torch.Size([27])
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from quadnav.grid import ACTIONS
from quadnav.navigation import STATE_SIZE, NavigationTask

__all__ = ["INPUT_SIZE", "QNetwork", "StateActionCache", "state_action_matrix"]

INPUT_SIZE = STATE_SIZE + 3
"""Length of a state-action vector: state (20) + action offset (3)."""

_ACTION_OFFSETS = ACTIONS.astype(np.float32)


def state_action_matrix(state: np.ndarray) -> np.ndarray:
    """The ``(27, 23)`` float32 matrix of one state paired with each of the 27 actions."""
    matrix = np.empty((len(ACTIONS), INPUT_SIZE), dtype=np.float32)
    matrix[:, :STATE_SIZE] = state
    matrix[:, STATE_SIZE:] = _ACTION_OFFSETS
    return matrix


class QNetwork(nn.Module):
    """``Q(x, a)``: 23 inputs, two ReLU hidden layers, one output (float32).

    Parameters
    ----------
    hidden_units
        Width of each hidden layer (paper: 50).
    generator
        Torch generator for the initial weights, drawn like :class:`torch.nn.Linear`'s
        default (uniform in ±1/√fan_in) but without touching torch's global RNG.
    """

    def __init__(self, hidden_units: int = 50, generator: torch.Generator | None = None) -> None:
        super().__init__()
        self.hidden1 = nn.Linear(INPUT_SIZE, hidden_units)
        self.hidden2 = nn.Linear(hidden_units, hidden_units)
        self.output = nn.Linear(hidden_units, 1)
        self.reset_parameters(generator)

    @torch.no_grad()
    def reset_parameters(self, generator: torch.Generator | None = None) -> None:
        """Draw every weight and bias from U(−1/√fan_in, 1/√fan_in)."""
        for layer in (self.hidden1, self.hidden2, self.output):
            bound = 1.0 / math.sqrt(layer.in_features)
            layer.weight.uniform_(-bound, bound, generator=generator)
            layer.bias.uniform_(-bound, bound, generator=generator)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Q values of an ``(n, 23)`` batch of state-action vectors, shape ``(n,)``."""
        h = torch.relu(self.hidden1(x))
        h = torch.relu(self.hidden2(h))
        return self.output(h).squeeze(-1)

    def layers(self) -> tuple[nn.Linear, nn.Linear, nn.Linear]:
        """The three linear layers, input first."""
        return (self.hidden1, self.hidden2, self.output)

    def numpy_weights(self) -> list[np.ndarray]:
        """``[W1, b1, W2, b2, W3, b3]`` as numpy arrays SHARING memory with the parameters.

        Writing into them changes the module (this is how the fused fit keeps the
        module in sync without copies); the module's own updates show through.
        """
        out = []
        for layer in self.layers():
            out.append(layer.weight.detach().numpy())
            out.append(layer.bias.detach().numpy())
        return out

    def q_numpy(self, matrix: np.ndarray) -> np.ndarray:
        """Forward pass in numpy float32 on the current weights (equals :meth:`forward`
        to float32 rounding); avoids torch's per-call overhead for 27-row batches."""
        w1, b1, w2, b2, w3, b3 = self.numpy_weights()
        h = matrix @ w1.T
        h += b1
        np.maximum(h, 0.0, out=h)
        h2 = h @ w2.T
        h2 += b2
        np.maximum(h2, 0.0, out=h2)
        return (h2 @ w3[0]) + b3[0]


class StateActionCache:
    """Per-voxel state-action matrices of one task, and their Q values while the
    weights stay fixed (during an episode); :meth:`invalidate` after each fit.
    Voxels are flat indices of the task's transition table."""

    def __init__(self, task: NavigationTask, network: QNetwork) -> None:
        self.task = task
        self.network = network
        self._matrices: dict[int, np.ndarray] = {}
        self._q: dict[int, np.ndarray] = {}

    def matrix(self, voxel: int) -> np.ndarray:
        """The ``(27, 23)`` state-action matrix at a flat voxel (read-only, cached)."""
        found = self._matrices.get(voxel)
        if found is None:
            found = state_action_matrix(self.task.observe(self.task.table.index(voxel)))
            found.setflags(write=False)
            self._matrices[voxel] = found
        return found

    def q_values(self, voxel: int) -> np.ndarray:
        """The 27 action values at a flat voxel under the current weights (cached)."""
        found = self._q.get(voxel)
        if found is None:
            found = self.network.q_numpy(self.matrix(voxel))
            found.setflags(write=False)
            self._q[voxel] = found
        return found

    def invalidate(self) -> None:
        """Forget the Q values (the weights changed); keep the matrices."""
        self._q.clear()
