"""The generalist's Q-network: an MLP over the belief window and the goal features.

The input is the observation of :mod:`quadnav.envs.belief`: the 7 × 7 × 5 belief
and visit windows (490), the 14 rays and the goal's direction and distance (22),
and the coarse 21 × 21 × 9-voxel window (441). Each part goes through its own
layer (local geometry, where to go, the wider map), and a shared trunk maps their
sum to the 26 move values. With ``value_head`` a second output, the state's value
``V(s)``, turns the move values into a dueling Q-function for the DQN fine-tuning
stage (:mod:`quadnav.agents.generalist.fine_tuning`); decisions read only the move
values, whose argmax is the same.
"""

from __future__ import annotations

import torch
from torch import nn

from quadnav.envs.belief import FINE_SIZE, NUM_ACTIONS, OBS_SIZE

__all__ = ["VALUE_SCALE", "GeneralistNet"]

_WINDOW_INPUTS = 490
VALUE_SCALE = 10.0
"""The value head's output is multiplied by this (values are path costs of tens to
hundreds of voxels; the head's own output stays of order one)."""


class GeneralistNet(nn.Module):
    """Q-values of the 26 moves from the belief-map observation.

    Parameters
    ----------
    hidden
        Width of the trunk's two hidden layers.
    value_head
        Also a state-value output on the trunk's last hidden layer (:meth:`dueling`).
    """

    def __init__(self, hidden: int = 256, value_head: bool = False) -> None:
        super().__init__()
        self.hidden = hidden
        self.window = nn.Linear(_WINDOW_INPUTS, hidden)
        self.goal = nn.Linear(FINE_SIZE - _WINDOW_INPUTS, hidden)
        self.coarse = nn.Linear(OBS_SIZE - FINE_SIZE, hidden)
        self.trunk = nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                                   nn.Linear(hidden, NUM_ACTIONS))
        self.value = nn.Linear(hidden, 1) if value_head else None

    def hidden_layer(self, obs: torch.Tensor) -> torch.Tensor:
        """The trunk's last hidden layer (``(batch, hidden)``), before the move values."""
        x = (self.window(obs[:, :_WINDOW_INPUTS]) + self.goal(obs[:, _WINDOW_INPUTS:FINE_SIZE])
             + self.coarse(obs[:, FINE_SIZE:]))
        h: torch.Tensor = self.trunk[:3](x)
        return h

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(batch, OBS_SIZE)`` observations → ``(batch, 26)`` move values."""
        out: torch.Tensor = self.trunk[3](self.hidden_layer(obs))
        return out

    def dueling(self, obs: torch.Tensor, allowed: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        """``(Q, V)``: ``Q(s, a) = V(s) + A(s, a) − max_allowed A(s, ·)`` with ``A`` the move
        values (``(batch, 26)``) and ``V`` the value head's (``(batch,)``), so that the
        best allowed move's ``Q`` is ``V``. ``allowed`` is ``(batch, 26)`` bool."""
        h = self.hidden_layer(obs)
        return self.dueling_from(h, self.trunk[3](h), allowed)

    def dueling_from(self, h: torch.Tensor, adv: torch.Tensor, allowed: torch.Tensor
                     ) -> tuple[torch.Tensor, torch.Tensor]:
        """:meth:`dueling` from the trunk's last hidden layer ``h`` and the move values."""
        if self.value is None:
            raise ValueError("this network has no value head (value_head=False)")
        best = adv.masked_fill(~allowed, float("-inf")).amax(dim=1, keepdim=True)
        v = VALUE_SCALE * self.value(h)
        return v + adv - best, v[:, 0]
