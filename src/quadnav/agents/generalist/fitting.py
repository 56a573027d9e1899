"""Minibatch passes over one round's samples, shared by the teacher's and the
fine-tuning stages of :mod:`quadnav.agents.generalist.training`."""

from __future__ import annotations

from collections.abc import Callable

import torch

from quadnav.agents.generalist.network import GeneralistNet
from quadnav.agents.generalist.settings import GeneralistSettings

__all__ = ["minibatch_passes"]


def minibatch_passes(net: GeneralistNet, optimizer: torch.optim.Optimizer,
                     settings: GeneralistSettings, count: int, gen: torch.Generator,
                     loss_of: Callable[[torch.Tensor], torch.Tensor]) -> float:
    """``settings.epochs`` passes over ``count`` samples in random minibatches of
    ``settings.minibatch`` (the order drawn from ``gen``), one optimiser step on
    ``loss_of(indices)`` each; returns the mean loss. The network is left in eval mode."""
    net.train()
    total, batches = 0.0, 0
    for _ in range(settings.epochs):
        order = torch.randperm(count, generator=gen)
        for lo in range(0, count, settings.minibatch):
            loss = loss_of(order[lo: lo + settings.minibatch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item()
            batches += 1
    net.eval()
    return total / max(batches, 1)
