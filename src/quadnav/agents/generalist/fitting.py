"""What the teacher's and the fine-tuning stages of
:mod:`quadnav.agents.generalist.training` share: the behaviour's random moves, the
episode tally of a round, and minibatch passes over its samples."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from quadnav.agents.generalist.network import GeneralistNet
from quadnav.agents.generalist.settings import GeneralistSettings

__all__ = ["EpisodeTally", "explore", "minibatch_passes"]


def explore(actions: np.ndarray, mask: np.ndarray, epsilon: float,
            rng: np.random.Generator) -> None:
    """Replace each of ``actions`` with probability ``epsilon`` by a random allowed move
    (``mask`` nonzero), in place."""
    chosen = rng.random(len(actions)) < epsilon
    if chosen.any():
        scores = rng.random((int(chosen.sum()), mask.shape[1])) + (mask[chosen] != 0)
        actions[chosen] = np.argmax(scores, axis=1)


class EpisodeTally:
    """Episodes ended, goals reached and collisions of those episodes, over one round."""

    def __init__(self, n: int) -> None:
        self.episodes = self.successes = self.collisions = 0
        self._hits = np.zeros(n, dtype=np.int64)

    def step(self, done: np.ndarray, info: dict[str, Any]) -> None:
        """Count one step of every robot (``done``: its episode ended at this step)."""
        self._hits += info["collided"]
        if done.any():
            self.episodes += int(done.sum())
            self.successes += int((info["is_success"] & done).sum())
            self.collisions += int(self._hits[done].sum())
            self._hits[done] = 0

    def stats(self) -> dict[str, Any]:
        return {"episodes": self.episodes, "successes": self.successes,
                "collisions": self.collisions}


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
