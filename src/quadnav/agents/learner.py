"""The paper's Q-learner (its Algorithm 1, docs/design.md "The learner"): one learner,
two collision rules.

Episodes run through :class:`~quadnav.navigation.NavigationEpisode`, the same rules the
envs step through; this module keeps only the algorithm. Each decision evaluates the 27
action values of the current state in one batched forward pass (cached per voxel while
the weights are fixed, i.e. for the whole episode), picks an ε-greedy action, moves, and
stores the target

* goal reached: the move's reward (``goal_reward``, 100: terminal);
* collision: ``Q + α (r + γ · collision_next_value − Q)`` with ``r`` the
  collision reward (= 0.7 Q − 57 with the paper's constants);
* otherwise: ``Q + α (r + γ max_b Q(y, b) − Q)`` with ``r = ρ (Dc − Dn) / Dc``;

in the deduplicated training set. After the episode the network is fitted on
the whole set (:mod:`quadnav.agents.fit`).

``approach="standard"`` ends the episode at a collision (back to the start).
``approach="persistent"`` keeps the robot where it is, bans the colliding action
at that voxel until the robot next moves, and goes on until the goal or the step
limit. ``max_b Q(y, b)`` is taken over the whole action set in both modes, as in
the original code (docs/design.md, "Departures"): bans only apply at the voxel where the collision
happened and are lifted when the robot moves, so at the next state ``y`` of a
move nothing is banned yet; the colliding actions' values are pushed down by
their stored −100-ish targets instead. The null move (when allowed) is a move
that does not change the voxel: reward 0, bans kept.

Success means reaching the goal; the path length is the length of the path
actually flown, in voxels.

>>> from quadnav.worlds import paper_world
>>> settings = LearnerSettings.paper(max_steps=20, max_epochs=5)
>>> learner = QLearner(settings.make_task(paper_world()), settings, seed=0)
>>> record = learner.run_episode()
>>> record.episode, record.epsilon, record.epochs <= 5
(0, 0.8, True)
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from quadnav.agents.fit import FitResult, Fitter
from quadnav.agents.qnetwork import INPUT_SIZE, QNetwork, StateActionCache
from quadnav.agents.settings import LearnerSettings
from quadnav.agents.training_set import TrainingSet
from quadnav.agents.warmup import ORIGINAL_EXTRA_COPIES, ORIGINAL_EXTRA_LABEL, warmup_rows
from quadnav.errors import QuadnavError
from quadnav.grid import ACTIONS, IndexLike
from quadnav.io import atomic_path
from quadnav.navigation import NavigationEpisode, NavigationTask, Transition

__all__ = ["CHECKPOINT_VERSION", "EpisodeRecord", "QLearner"]

CHECKPOINT_VERSION = 1
Index = tuple[int, int, int]


@dataclass(frozen=True, eq=False)
class EpisodeRecord:
    """One episode and the fit after it."""

    episode: int
    epsilon: float
    steps: int
    """Decisions taken, collisions included."""
    collisions: int
    reached_goal: bool
    path_length: float
    """Length of the path actually flown, voxels."""
    training_set_size: int
    """Rows the fit after this episode trained on (with ``warmup="original"`` its
    fixed extra copies included)."""
    epochs: int
    final_loss: float
    seconds: float
    """Wall time of the episode and its fit, s."""
    voxel_path: np.ndarray
    """``(n, 3)`` voxels visited, start first (null moves and collisions add none)."""
    fit_seconds: float = 0.0
    """Wall time of the fit alone, s."""
    optimizer_steps: int = 0

    def to_row(self) -> dict[str, Any]:
        """The scalar fields as a dict (for CSV), without ``voxel_path``."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name != "voxel_path"}

    def same_outcome(self, other: EpisodeRecord) -> bool:
        """Equal in everything but wall times (what a fixed seed must reproduce)."""
        mine, theirs = self.to_row(), other.to_row()
        for timing in ("seconds", "fit_seconds"):
            mine.pop(timing)
            theirs.pop(timing)
        same_loss = (mine.pop("final_loss") == theirs.pop("final_loss")
                     or (np.isnan(self.final_loss) and np.isnan(other.final_loss)))
        return (same_loss and mine == theirs
                and np.array_equal(self.voxel_path, other.voxel_path))


def _seed_sequence(seed: int | np.random.Generator) -> np.random.SeedSequence:
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(seed.integers(0, 2**63, size=4).tolist())
    return np.random.SeedSequence(int(seed))


class QLearner:
    """Q-learning with a neural network on one navigation task.

    Parameters
    ----------
    task
        The problem; it must have been built with ``settings.navigation``
        (use :meth:`LearnerSettings.make_task`).
    settings
        Every constant; :meth:`LearnerSettings.paper` is the paper's.
    seed
        Seeds the initial weights, the exploration and the epoch shuffles
        (three independent streams); same seed ⇒ identical records.
    """

    def __init__(self, task: NavigationTask, settings: LearnerSettings,
                 seed: int | np.random.Generator = 0) -> None:
        _check_task(task, settings)
        self.task = task
        self.settings = settings
        explore, shuffle, init = _seed_sequence(seed).spawn(3)
        self._rng = np.random.default_rng(explore)
        torch_seed = int(init.generate_state(1, np.uint64)[0] >> np.uint64(1))
        self.network = QNetwork(settings.hidden_units, torch.Generator().manual_seed(torch_seed))
        self.fitter = Fitter(
            self.network, np.random.default_rng(shuffle), learning_rate=settings.learning_rate,
            batch_size=settings.batch_size, max_epochs=settings.max_epochs,
            loss_tolerance=settings.loss_tolerance, patience=settings.patience,
            backend=settings.backend, chunk_epochs=settings.fit_chunk_epochs)
        self.training_set = TrainingSet(INPUT_SIZE)
        self._cache = StateActionCache(task, self.network)
        self._allowed = np.zeros(len(ACTIONS), dtype=bool)
        self._allowed[task.actions] = True
        self._fixed_inputs = np.empty((0, INPUT_SIZE), np.float32)
        self._fixed_targets = np.empty(0, np.float32)
        self._warmed_up = settings.warmup == "off"
        self.records: list[EpisodeRecord] = []
        self.epoch_losses: list[float] = []
        self.pretrain_losses: list[float] = []
        self.best_path: np.ndarray | None = None
        self._best_length: float | None = None

    # ------------------------------------------------------------- warm-up
    def _warm_up(self) -> None:
        rows = warmup_rows(self.task, self.settings.navigation.include_null_action)
        if self.settings.warmup == "pretrain":
            self.pretrain_losses.extend(self.fitter.fit(rows.inputs, rows.targets).losses)
            self._cache.invalidate()
        else:  # "original": labelled rows join the set; the extra copies stay fixed
            for vector, target in zip(rows.inputs, rows.targets, strict=True):
                self.training_set.add(vector, float(target))
            self._fixed_inputs = np.repeat(rows.path_inputs, ORIGINAL_EXTRA_COPIES, axis=0)
            self._fixed_targets = np.full(len(self._fixed_inputs), ORIGINAL_EXTRA_LABEL,
                                          np.float32)
        self._warmed_up = True

    # ------------------------------------------------------------- episodes
    def run_episode(self) -> EpisodeRecord:
        """One ε-greedy episode from the start, then the fit on the whole training set."""
        if not self._warmed_up:
            self._warm_up()
        episode_number = len(self.records)
        epsilon = self.settings.epsilon(episode_number)
        began = time.perf_counter()
        rng, cache = self._rng, self._cache
        episode = NavigationEpisode(self.task)
        while not episode.done:
            here = episode.voxel
            q = cache.q_values(here)
            choices = episode.allowed_actions()
            if choices.size == 0:  # boxed in with every move banned
                break
            if rng.random() < epsilon:
                action = int(choices[rng.integers(choices.size)])
            else:
                action = int(choices[np.argmax(q[choices])])
            transition = episode.step(action)
            self.training_set.add(cache.matrix(here)[action], self._target(q, transition))
        fit_began = time.perf_counter()
        result = self._fit()
        now = time.perf_counter()
        voxel_path = episode.voxel_path()
        reached = episode.reached_goal
        record = EpisodeRecord(
            episode=episode_number, epsilon=epsilon, steps=episode.steps,
            collisions=episode.collisions, reached_goal=reached, path_length=episode.length,
            training_set_size=len(self.training_set) + len(self._fixed_targets),
            epochs=result.epochs,
            final_loss=result.final_loss, seconds=now - began, voxel_path=voxel_path,
            fit_seconds=now - fit_began, optimizer_steps=result.optimizer_steps)
        self.records.append(record)
        best = self.best_length
        if reached and (best is None or episode.length < best):
            self.best_path = voxel_path
            self._best_length = episode.length
        return record

    def _target(self, q: np.ndarray, t: Transition) -> float:
        s = self.settings
        q_xa = float(q[t.action])
        if t.reached_goal:
            return t.reward
        if t.collided:
            return q_xa + s.alpha * (t.reward + s.gamma * s.collision_next_value - q_xa)
        q_next = float(np.max(self._cache.q_values(t.next_voxel)[self._allowed]))
        return q_xa + s.alpha * (t.reward + s.gamma * q_next - q_xa)

    def target(self, index: IndexLike, action: int) -> tuple[float, Transition]:
        """The Q-learning target of taking ``action`` at voxel ``index`` under the
        current weights, and the transition (nothing is stored)."""
        voxel = self.task.grid.check_free(index, "voxel")
        episode = NavigationEpisode(self.task, start=voxel)
        transition = episode.step(action)
        return self._target(self._cache.q_values(transition.voxel), transition), transition

    def _fit(self) -> FitResult:
        inputs, targets = self.training_set.inputs, self.training_set.targets
        if len(self._fixed_targets):
            inputs = np.concatenate([inputs, self._fixed_inputs])
            targets = np.concatenate([targets, self._fixed_targets])
        result = self.fitter.fit(inputs, targets)
        self._cache.invalidate()
        self.epoch_losses.extend(result.losses.tolist())
        return result

    def train(self, episodes: int | None = None,
              callback: Callable[[EpisodeRecord], None] | None = None) -> list[EpisodeRecord]:
        """Run ``episodes`` more episodes (default ``settings.episodes``); returns their records."""
        count = self.settings.episodes if episodes is None else int(episodes)
        if count < 0:
            raise QuadnavError(f"episodes must be >= 0, got {count}")
        done = []
        for _ in range(count):
            record = self.run_episode()
            done.append(record)
            if callback is not None:
                callback(record)
        return done

    @property
    def best_length(self) -> float | None:
        """Length in voxels of :attr:`best_path` (None before the first success)."""
        return self._best_length

    # ------------------------------------------------------------ queries
    def q_values(self, index: IndexLike) -> np.ndarray:
        """The 27 action values (float32) at a free voxel under the current weights."""
        voxel = self.task.grid.check_free(index, "voxel")
        return self._cache.q_values(self.task.table.flat(voxel)).copy()

    def greedy_path(self, max_steps: int | None = None) -> np.ndarray:
        """Voxels visited from the start by the greedy policy (no exploration).

        It stops at the goal, after ``max_steps`` decisions (default: the step
        budget), at a collision in the standard approach (the persistent one bans
        the action and goes on), and as soon as the policy would loop (a null
        move or a revisited voxel).
        """
        limit = self.task.settings.max_steps if max_steps is None else int(max_steps)
        episode = NavigationEpisode(self.task, max_steps=limit)
        table, seen = self.task.table, {episode.voxel}
        while not episode.done:
            choices = episode.allowed_actions()
            if choices.size == 0:
                break
            here = episode.voxel
            action = int(choices[np.argmax(self._cache.q_values(here)[choices])])
            there = int(table.next[here, action])
            if not table.collided[here, action] and (there == here or there in seen):
                break
            episode.step(action)
            seen.add(episode.voxel)
        return episode.voxel_path()

    # --------------------------------------------------------- checkpoints
    def save_checkpoint(self, path: str | os.PathLike[str]) -> None:
        """Write ``{"state_dict", "settings", "version", "optimizer"}`` atomically."""
        from quadnav import __version__

        data = {"state_dict": self.network.state_dict(), "settings": self.settings.to_dict(),
                "version": __version__, "checkpoint_version": CHECKPOINT_VERSION,
                "optimizer": self.fitter.optimizer_state_dict()}
        with atomic_path(path) as tmp:
            torch.save(data, tmp)

    @classmethod
    def load_checkpoint(cls, path: str | os.PathLike[str], task: NavigationTask) -> QLearner:
        """A learner with the weights, Adam state and settings of a checkpoint
        (read with ``weights_only=True``); its records start empty."""
        source = Path(path)
        if not source.is_file():
            raise QuadnavError(f"checkpoint not found: {str(source)!r}")
        try:
            data = torch.load(source, weights_only=True)
            settings = LearnerSettings.from_dict(dict(data["settings"]))
        except (RuntimeError, KeyError, TypeError, ValueError, EOFError,
                pickle.UnpicklingError) as error:
            raise QuadnavError(f"not a quadnav checkpoint: {str(source)!r} ({error})") from None
        learner = cls(task, settings)
        learner.network.load_state_dict(data["state_dict"])
        if "optimizer" in data:
            learner.fitter.load_optimizer_state(data["optimizer"])
        learner._cache.invalidate()
        return learner


def _check_task(task: NavigationTask, settings: LearnerSettings) -> None:
    """The task must be the one these settings describe (its navigation settings)."""
    if task.settings != settings.navigation:
        mine, theirs = task.settings.to_dict(), settings.navigation.to_dict()
        diffs = [f"{k} {mine[k]!r} vs {theirs[k]!r}" for k in mine if mine[k] != theirs[k]]
        raise QuadnavError("task does not match the learner settings (task vs settings): "
                           + ", ".join(diffs) + "; build it with settings.make_task(world)")
