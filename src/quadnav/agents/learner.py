"""The paper's Q-learner (Algorithm 1, SPEC §5): one learner, two collision policies.

Each decision evaluates the 27 action values of the current state in one
batched forward pass (cached per voxel while the weights are fixed, i.e. for
the whole episode), picks an ε-greedy action, moves, and stores the target

* goal reached: ``goal_value`` (100, terminal);
* collision: ``Q + α (collision_reward + γ · collision_next_value − Q)``
  (= 0.7 Q − 57 with the paper's constants);
* otherwise: ``Q + α (r + γ max_b Q(y, b) − Q)`` with ``r = ρ (Dc − Dn) / Dc``;

in the deduplicated training set. After the episode the network is fitted on
the whole set (:mod:`quadnav.agents.fit`).

``approach="standard"`` ends the episode at a collision (back to the start).
``approach="persistent"`` keeps the robot where it is, bans the colliding action
at that voxel until the robot next moves, and goes on until the goal or the step
limit. ``max_b Q(y, b)`` is taken over the whole action set in both modes, as in
the original code (SPEC §7): bans only apply at the voxel where the collision
happened and are lifted when the robot moves, so at the next state ``y`` of a
move nothing is banned yet; the colliding actions' values are pushed down by
their stored −100-ish targets instead. The null move (when allowed) is a move
that does not change the voxel: reward 0, bans kept.

Success means reaching the goal; the path length is the length of the path
actually flown, in voxels (SPEC §7).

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
from quadnav.grid import ACTION_COSTS, ACTIONS, IndexLike, action_set
from quadnav.io import atomic_path
from quadnav.navigation import NavigationTask, StepOutcome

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
    """Q-learning with a neural network on one navigation task (SPEC §5).

    Parameters
    ----------
    task
        The problem; it must have been built with ``settings``' resolution,
        margin, ray range and ρ (use :meth:`LearnerSettings.make_task`).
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
        self._allowed[action_set(settings.include_null_action)] = True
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
        rows = warmup_rows(self.task, self.settings.include_null_action)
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
        s = self.settings
        episode = len(self.records)
        epsilon = s.epsilon(episode)
        began = time.perf_counter()
        persistent = s.approach == "persistent"
        rng, cache, allowed_base = self._rng, self._cache, self._allowed
        here: Index = self.task.start
        path = [here]
        banned = np.zeros(len(ACTIONS), dtype=bool)
        steps = collisions = 0
        length = 0.0
        reached = False
        while steps < s.max_steps:
            q = cache.q_values(here)
            choices = np.flatnonzero(allowed_base & ~banned)
            if choices.size == 0:  # boxed in with every move banned
                break
            if rng.random() < epsilon:
                action = int(choices[rng.integers(choices.size)])
            else:
                action = int(choices[np.argmax(q[choices])])
            outcome = self.task.step(here, action)
            steps += 1
            self.training_set.add(cache.matrix(here)[action], self._target(q, action, outcome))
            if outcome.collided:
                collisions += 1
                if not persistent:
                    break
                banned[action] = True
                continue
            if outcome.next_index != here:
                length += float(ACTION_COSTS[action])
                here = outcome.next_index
                path.append(here)
                banned[:] = False
            if outcome.reached_goal:
                reached = True
                break
        fit_began = time.perf_counter()
        result = self._fit()
        now = time.perf_counter()
        voxel_path = np.asarray(path, dtype=np.int64).reshape(-1, 3)
        record = EpisodeRecord(
            episode=episode, epsilon=epsilon, steps=steps, collisions=collisions,
            reached_goal=reached, path_length=length,
            training_set_size=len(self.training_set) + len(self._fixed_targets),
            epochs=result.epochs,
            final_loss=result.final_loss, seconds=now - began, voxel_path=voxel_path,
            fit_seconds=now - fit_began, optimizer_steps=result.optimizer_steps)
        self.records.append(record)
        best = self.best_length
        if reached and (best is None or length < best):
            self.best_path = voxel_path
            self._best_length = length
        return record

    def _target(self, q: np.ndarray, action: int, outcome: StepOutcome) -> float:
        s = self.settings
        q_xa = float(q[action])
        if outcome.reached_goal:
            return s.goal_value
        if outcome.collided:
            return q_xa + s.alpha * (s.collision_reward + s.gamma * s.collision_next_value - q_xa)
        q_next = float(np.max(self._cache.q_values(outcome.next_index)[self._allowed]))
        return q_xa + s.alpha * (outcome.reward + s.gamma * q_next - q_xa)

    def target(self, index: IndexLike, action: int) -> tuple[float, StepOutcome]:
        """The Q-learning target of taking ``action`` at voxel ``index`` under the
        current weights, and what the move does (nothing is stored)."""
        voxel = self.task.grid.check_free(index, "voxel")
        outcome = self.task.step(voxel, action)
        return self._target(self._cache.q_values(voxel), action, outcome), outcome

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
        return self._cache.q_values(voxel).copy()

    def greedy_path(self, max_steps: int | None = None) -> np.ndarray:
        """Voxels visited from the start by the greedy policy (no exploration).

        It stops at the goal, after ``max_steps`` decisions, at a collision in
        the standard approach (the persistent one bans the action and goes on),
        and as soon as the policy would loop (a null move or a revisited voxel).
        """
        limit = self.settings.max_steps if max_steps is None else int(max_steps)
        persistent = self.settings.approach == "persistent"
        here: Index = self.task.start
        path, seen = [here], {here}
        banned = np.zeros(len(ACTIONS), dtype=bool)
        for _ in range(limit):
            choices = np.flatnonzero(self._allowed & ~banned)
            if choices.size == 0:
                break
            action = int(choices[np.argmax(self._cache.q_values(here)[choices])])
            outcome = self.task.step(here, action)
            if outcome.collided:
                if not persistent:
                    break
                banned[action] = True
                continue
            if outcome.next_index == here or outcome.next_index in seen:
                break
            here = outcome.next_index
            path.append(here)
            seen.add(here)
            banned[:] = False
            if outcome.reached_goal:
                break
        return np.asarray(path, dtype=np.int64).reshape(-1, 3)

    # --------------------------------------------------------- checkpoints
    def save_checkpoint(self, path: str | os.PathLike[str]) -> None:
        """Write ``{"state_dict", "settings", "version", "optimizer"}`` atomically."""
        from quadnav import __version__

        data = {"state_dict": self.network.state_dict(), "settings": self.settings.to_dict(),
                "version": __version__, "checkpoint_version": CHECKPOINT_VERSION,
                "optimizer": self.fitter.optimizer.state_dict()}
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
    """The task must be the one these settings describe (ρ, rays, voxels)."""
    mismatches = []
    if task.rho != settings.rho:
        mismatches.append(f"rho {task.rho} vs {settings.rho}")
    if task.sensor.max_range != settings.ray_range:
        mismatches.append(f"ray_range {task.sensor.max_range} vs {settings.ray_range}")
    if abs(task.grid.resolution - settings.resolution) > 1e-12:
        mismatches.append(f"resolution {task.grid.resolution} vs {settings.resolution}")
    if abs(task.grid.margin - settings.margin) > 1e-12:
        mismatches.append(f"margin {task.grid.margin} vs {settings.margin}")
    if mismatches:
        raise QuadnavError("task does not match the learner settings (task vs settings): "
                           + ", ".join(mismatches) + "; build it with settings.make_task(world)")
