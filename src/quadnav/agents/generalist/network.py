"""The generalist's Q-network: an MLP over the belief window and the goal features.

The input is the observation of :mod:`quadnav.envs.belief`: the 7 × 7 × 5 belief
and visit windows (490), the 14 rays and the goal's direction and distance (22),
and the coarse 21 × 21 × 9-voxel window (441). Each part goes through its own
layer (local geometry, where to go, the wider map), and a shared trunk maps their
sum to the 26 move values.
"""

from __future__ import annotations

import torch
from torch import nn

from quadnav.envs.belief import FINE_SIZE, NUM_ACTIONS, OBS_SIZE

__all__ = ["GeneralistNet"]

_WINDOW_INPUTS = 490


class GeneralistNet(nn.Module):
    """Q-values of the 26 moves from the belief-map observation.

    Parameters
    ----------
    hidden
        Width of the trunk's two hidden layers.
    """

    def __init__(self, hidden: int = 256) -> None:
        super().__init__()
        self.hidden = hidden
        self.window = nn.Linear(_WINDOW_INPUTS, hidden)
        self.goal = nn.Linear(FINE_SIZE - _WINDOW_INPUTS, hidden)
        self.coarse = nn.Linear(OBS_SIZE - FINE_SIZE, hidden)
        self.trunk = nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                                   nn.Linear(hidden, NUM_ACTIONS))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(batch, OBS_SIZE)`` observations → ``(batch, 26)`` move values."""
        x = (self.window(obs[:, :_WINDOW_INPUTS]) + self.goal(obs[:, _WINDOW_INPUTS:FINE_SIZE])
             + self.coarse(obs[:, FINE_SIZE:]))
        out: torch.Tensor = self.trunk(x)
        return out
