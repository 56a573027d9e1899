"""The generalist's Q-network: an MLP over the belief window and the goal features.

The input is the 512-number observation of :mod:`quadnav.envs.belief`: the
7 × 7 × 5 belief and visit windows (490), the 14 rays and the goal's direction and
distance (22). The window goes through its own layer (local geometry), the rest
through another (where to go), and a shared trunk maps both to the 26 move values.
"""

from __future__ import annotations

import torch
from torch import nn

from quadnav.envs.belief import NUM_ACTIONS, OBS_SIZE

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
        self.goal = nn.Linear(OBS_SIZE - _WINDOW_INPUTS, hidden)
        self.trunk = nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                                   nn.Linear(hidden, NUM_ACTIONS))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(batch, 512)`` observations → ``(batch, 26)`` move values."""
        x = self.window(obs[:, :_WINDOW_INPUTS]) + self.goal(obs[:, _WINDOW_INPUTS:])
        out: torch.Tensor = self.trunk(x)
        return out
