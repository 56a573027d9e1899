"""The learner's whole training state, for resuming a run after a crash or a kill.

:func:`training_state` captures everything the next episode depends on: the
weights, Adam's moments and step count, the training set in row order, the
warm-up rows, every record so far, the loss history, the best path, and the
states of the two random generators (exploration, epoch shuffles). The initial
weights' generator is used once, at construction, and needs no state.
:func:`restore_training_state` puts it back into a learner built with the same
task and settings, so that the run continues exactly as if it had never
stopped: the same episodes, the same losses, the same final weights.

The state holds only tensors, lists, dicts and numbers, so ``torch.load(...,
weights_only=True)`` reads it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from quadnav.errors import QuadnavError
from quadnav.io import atomic_path

if TYPE_CHECKING:
    from quadnav.agents.learner import EpisodeRecord, QLearner

__all__ = [
    "STATE_VERSION",
    "load_training_state",
    "records_of",
    "restore_training_state",
    "save_training_state",
    "training_state",
    "write_training_state",
]

STATE_VERSION = 2


def _records_state(records: list[EpisodeRecord]) -> dict[str, Any]:
    """The records as columns: one list per scalar field, the voxel paths joined into
    one tensor with their lengths (a few tensors serialise far faster than many)."""
    from quadnav.agents.learner import EpisodeRecord

    names = [f.name for f in dataclasses.fields(EpisodeRecord) if f.name != "voxel_path"]
    paths = [np.asarray(r.voxel_path, dtype=np.int64).reshape(-1, 3) for r in records]
    # The scalar columns as one JSON string (exact for floats, NaN included): the
    # serialiser visits each Python object it is given, thousands of them otherwise.
    return {
        "columns": json.dumps({name: [getattr(r, name) for r in records] for name in names}),
        "path_lengths": [len(p) for p in paths],
        "paths": torch.from_numpy(np.concatenate(paths) if paths else np.empty((0, 3),
                                                                              np.int64)),
    }


def records_of(state: dict[str, Any]) -> list[EpisodeRecord]:
    """The :class:`~quadnav.agents.EpisodeRecord` list saved by :func:`training_state`."""
    from quadnav.agents.learner import EpisodeRecord

    columns, lengths = json.loads(state["columns"]), state["path_lengths"]
    ends = np.cumsum(lengths)
    paths = np.split(state["paths"].numpy(), ends[:-1]) if lengths else []
    return [EpisodeRecord(**{name: values[i] for name, values in columns.items()},
                          voxel_path=paths[i].copy()) for i in range(len(lengths))]


def _flat(tensors: list[torch.Tensor]) -> torch.Tensor:
    return torch.cat([t.detach().reshape(-1) for t in tensors])


def _tensor(array: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.array(array, copy=True))


def training_state(learner: QLearner) -> dict[str, Any]:
    """Everything needed to continue ``learner``'s training where it stands: a snapshot
    (copies, not views of the learner's arrays)."""
    best = learner.best_path
    return {
        "state_version": STATE_VERSION,
        "settings": learner.settings.to_dict(),
        # weights and Adam's moments as one flat tensor: each tensor costs the
        # serialiser ~0.1 ms, and the state is written after every episode
        "weights": _flat(list(learner.network.parameters()) + learner.fitter.moments()),
        "optimizer_steps": learner.fitter.steps,
        "training_inputs": _tensor(learner.training_set.inputs),
        "training_targets": _tensor(learner.training_set.targets),
        "fixed_inputs": _tensor(learner._fixed_inputs),
        "fixed_targets": _tensor(learner._fixed_targets),
        "warmed_up": learner._warmed_up,
        "records": _records_state(learner.records),
        "epoch_losses": torch.tensor(learner.epoch_losses, dtype=torch.float64),
        "pretrain_losses": torch.tensor(learner.pretrain_losses, dtype=torch.float64),
        "best_path": None if best is None else _tensor(best),
        "best_length": learner.best_length,
        "explore_rng": learner._rng.bit_generator.state,
        "shuffle_rng": learner.fitter.rng.bit_generator.state,
    }


def restore_training_state(learner: QLearner, state: dict[str, Any]) -> None:
    """Put ``state`` (from :func:`training_state`) into ``learner``, which must have
    been built with the same task and settings."""
    if state.get("state_version") != STATE_VERSION:
        raise QuadnavError(f"training state version {state.get('state_version')!r}, "
                           f"expected {STATE_VERSION}")
    if state["settings"] != learner.settings.to_dict():
        raise QuadnavError("the saved training state was made with other settings; "
                           "start over (--overwrite) or rerun with the original settings")
    targets = list(learner.network.parameters()) + learner.fitter.moments()
    flat, start = state["weights"], 0
    with torch.no_grad():
        for tensor in targets:
            tensor.copy_(flat[start: start + tensor.numel()].view_as(tensor))
            start += tensor.numel()
    learner.fitter.steps = int(state["optimizer_steps"])
    learner.fitter._sync_torch_steps()
    inputs = state["training_inputs"].numpy()
    for vector, target in zip(inputs, state["training_targets"].numpy(), strict=True):
        learner.training_set.add(vector, float(target))
    learner._fixed_inputs = state["fixed_inputs"].numpy().copy()
    learner._fixed_targets = state["fixed_targets"].numpy().copy()
    learner._warmed_up = bool(state["warmed_up"])
    learner.records = records_of(state["records"])
    learner.epoch_losses = state["epoch_losses"].tolist()
    learner.pretrain_losses = state["pretrain_losses"].tolist()
    best = state["best_path"]
    learner.best_path = None if best is None else best.numpy().astype(np.int64)
    learner._best_length = state["best_length"]
    learner._rng.bit_generator.state = state["explore_rng"]
    learner.fitter.rng.bit_generator.state = state["shuffle_rng"]
    learner._cache.invalidate()


def save_training_state(learner: QLearner, path: str | os.PathLike[str]) -> None:
    """Write :func:`training_state` to ``path`` atomically."""
    write_training_state(training_state(learner), path)


def write_training_state(state: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """Write a :func:`training_state` snapshot to ``path`` atomically (the snapshot owns
    its arrays, so another thread may write it while the learner goes on)."""
    with atomic_path(path) as tmp:
        # the legacy layout writes small tensors faster than the zip one
        torch.save(state, tmp, _use_new_zipfile_serialization=False)


def load_training_state(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a state written by :func:`save_training_state` (``weights_only=True``)."""
    source = Path(path)
    try:
        state: dict[str, Any] = torch.load(source, weights_only=True)
    except (RuntimeError, EOFError, pickle.UnpicklingError, OSError, ValueError) as error:
        raise QuadnavError(f"cannot read the training state {str(source)!r}: {error}") from None
    if not isinstance(state, dict) or "records" not in state:
        raise QuadnavError(f"{str(source)!r} is not a quadnav training state")
    return state
