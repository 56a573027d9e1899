"""The fit after each episode: Adam on mini-batches of the whole training set.

See docs/design.md, "The learner".

Up to ``max_epochs`` epochs over the set, shuffled by a seeded numpy generator,
in mini-batches of ``batch_size``; stop early when an epoch's loss falls below
``loss_tolerance`` or when the best epoch loss of this fit has not improved for
``patience`` epochs. The loss of an epoch is the mean squared error over its
rows, each measured in its mini-batch just before that batch's update (the
running training loss PyTorch loops report). Weights and Adam's moments carry
over from one fit to the next.

Two backends compute the same fit in float32:

``"torch"``
    Plain PyTorch: ``QNetwork`` forward, ``MSELoss``, ``backward``,
    ``torch.optim.Adam(foreach=False)``, one Python iteration per mini-batch.
``"fused"``
    One numba kernel (:mod:`quadnav.agents.fused`) that runs whole epochs
    (forward, backward, Adam, the epoch loss and the early-stopping rule). The
    module's weights and Adam's moments are copied into the kernel's padded
    layout at the start of a fit and written back into the same torch tensors
    at its end, so the torch module is in sync whenever a fit is not running.
    It follows the torch arithmetic step by step in float32 (same mini-batches,
    the same Adam update order); only the summation order of the dot products
    differs, so the two agree to float32 rounding (``tests/test_agents_fit.py``).
    The vectorised sums depend on the CPU's vector width: same seed ⇒ identical
    results on one machine, float32-rounding-level differences across machines.

Both draw each chunk of ``chunk_epochs`` shuffles at once from the generator, so
they consume the random stream identically. Both run with denormals flushed to
zero (``torch.set_flush_denormal``, switched off again after the fit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch

from quadnav.agents.fused import FusedState, fit_epochs, stop_rule
from quadnav.agents.qnetwork import INPUT_SIZE, QNetwork

__all__ = ["FitResult", "Fitter", "StopReason"]

StopReason = Literal["tolerance", "patience", "max_epochs", "empty"]
_REASONS: dict[int, StopReason] = {1: "tolerance", 2: "patience"}
_BETA1, _BETA2, _EPS = 0.9, 0.999, 1e-8  # torch.optim.Adam's defaults


@dataclass(frozen=True)
class FitResult:
    """What one fit did."""

    epochs: int
    losses: np.ndarray
    """``(epochs,)`` float64 loss of every epoch (MSE)."""
    stop_reason: StopReason
    optimizer_steps: int

    @property
    def final_loss(self) -> float:
        """Loss of the last epoch (NaN when no epoch ran)."""
        return float(self.losses[-1]) if len(self.losses) else float("nan")


class Fitter:
    """Fits a :class:`QNetwork` with Adam, keeping the optimizer state between fits.

    Parameters
    ----------
    network
        The module to train in place.
    rng
        Generator of the epoch shuffles.
    backend
        ``"fused"`` (numba kernel) or ``"torch"``.
    """

    def __init__(
        self,
        network: QNetwork,
        rng: np.random.Generator,
        *,
        learning_rate: float = 1e-3,
        batch_size: int = 20,
        max_epochs: int = 2000,
        loss_tolerance: float = 1e-4,
        patience: int = 30,
        backend: Literal["fused", "torch"] = "fused",
        chunk_epochs: int = 32,
    ) -> None:
        self.network = network
        self.rng = rng
        self.learning_rate = float(learning_rate)
        self.batch_size = int(batch_size)
        self.max_epochs = int(max_epochs)
        self.loss_tolerance = float(loss_tolerance)
        self.patience = int(patience)
        self.backend = backend
        self.chunk_epochs = int(chunk_epochs)
        self._fused = FusedState(INPUT_SIZE, network.hidden1.out_features)
        self.steps = 0
        """Optimizer steps taken so far (Adam's step count)."""
        # Adam's moments live here; torch's optimizer, which the fused kernel never
        # uses, is built only when asked for (its construction imports torch's
        # compiler stack, seconds of a short run).
        params = list(network.parameters())
        self._exp_avg = [torch.zeros_like(p) for p in params]
        self._exp_avg_sq = [torch.zeros_like(p) for p in params]
        self._optimizer: torch.optim.Adam | None = None

    # ---------------------------------------------------------------- state
    @property
    def optimizer(self) -> torch.optim.Adam:
        """``torch.optim.Adam(foreach=False)`` over the network, sharing this fitter's
        moments and step count (built on first use)."""
        if self._optimizer is None:
            optimizer = torch.optim.Adam(self.network.parameters(), lr=self.learning_rate,
                                         betas=(_BETA1, _BETA2), eps=_EPS, foreach=False)
            for p, m, v in zip(self.network.parameters(), self._exp_avg, self._exp_avg_sq,
                               strict=True):
                optimizer.state[p] = {"step": torch.tensor(float(self.steps)),
                                      "exp_avg": m, "exp_avg_sq": v}
            self._optimizer = optimizer
        return self._optimizer

    def moments(self) -> list[torch.Tensor]:
        """Adam's first moments, then its second moments (the tensors themselves)."""
        return [*self._exp_avg, *self._exp_avg_sq]

    def optimizer_state_dict(self) -> dict:
        """Adam's state in :meth:`torch.optim.Optimizer.state_dict`'s layout (loadable
        by ``torch.optim.Adam`` and by :meth:`load_optimizer_state`)."""
        count = len(self._exp_avg)
        return {
            "state": {i: {"step": torch.tensor(float(self.steps)),
                          "exp_avg": self._exp_avg[i].clone(),
                          "exp_avg_sq": self._exp_avg_sq[i].clone()} for i in range(count)},
            "param_groups": [{
                "lr": self.learning_rate, "betas": (_BETA1, _BETA2), "eps": _EPS,
                "weight_decay": 0, "amsgrad": False, "maximize": False, "foreach": False,
                "capturable": False, "differentiable": False, "fused": None,
                "decoupled_weight_decay": False, "params": list(range(count))}],
        }

    def load_optimizer_state(self, state_dict: dict) -> None:
        """Restore Adam's state (from :meth:`optimizer_state_dict` or a torch Adam's
        ``state_dict()``)."""
        states = state_dict["state"]
        with torch.no_grad():
            for i, (m, v) in enumerate(zip(self._exp_avg, self._exp_avg_sq, strict=True)):
                if i in states:
                    m.copy_(states[i]["exp_avg"])
                    v.copy_(states[i]["exp_avg_sq"])
        self.steps = int(float(states[0]["step"])) if 0 in states else 0
        self._sync_torch_steps()

    def _sync_torch_steps(self) -> None:
        if self._optimizer is not None:
            for p in self.network.parameters():
                self._optimizer.state[p]["step"].fill_(float(self.steps))

    def _fused_views(self) -> list[list[np.ndarray]]:
        """The parameters and Adam's moments as numpy views of the torch tensors."""
        return [self.network.numpy_weights(), [m.numpy() for m in self._exp_avg],
                [v.numpy() for v in self._exp_avg_sq]]

    # ------------------------------------------------------------------ fit
    def fit(self, inputs: np.ndarray, targets: np.ndarray) -> FitResult:
        """Train on ``(n, 23)`` float32 inputs and ``(n,)`` targets until a stop rule fires."""
        x = np.ascontiguousarray(inputs, dtype=np.float32)
        y = np.ascontiguousarray(targets, dtype=np.float32)
        n = len(y)
        if n == 0 or self.max_epochs == 0:
            reason: StopReason = "empty" if n == 0 else "max_epochs"
            return FitResult(0, np.empty(0), reason, 0)
        # Flush denormals to zero for the fit (both backends): Adam's first moment of
        # a dead unit decays geometrically into the denormal range, where every
        # float op costs ~100x (4x slower fits measured). The values flushed are
        # below 1e-38, so the results do not move.
        torch.set_flush_denormal(True)
        try:
            return self._fit(x, y)
        finally:
            torch.set_flush_denormal(False)

    def _fit(self, x: np.ndarray, y: np.ndarray) -> FitResult:
        n = len(y)
        losses = np.empty(self.max_epochs, dtype=np.float64)
        best, since, done, code = np.inf, 0, 0, 0
        steps_before = self.steps
        identity = np.arange(n, dtype=np.int64)
        fused = self.backend == "fused"
        if fused:
            views = self._fused_views()
            self._fused.load(views)
            x = self._fused.pad_inputs(x)
        while done < self.max_epochs and code == 0:
            count = min(self.chunk_epochs, self.max_epochs - done)
            orders = np.ascontiguousarray(
                self.rng.permuted(np.broadcast_to(identity, (count, n)), axis=1))
            out = losses[done: done + count]
            if fused:
                ran, code, self.steps, best, since = fit_epochs(
                    x, y, orders, self._fused.params, self._fused.first, self._fused.second,
                    self._fused.hidden, self.steps, self.learning_rate, _BETA1, _BETA2, _EPS,
                    self.batch_size, self.loss_tolerance, self.patience, best, since, out)
            else:
                ran, code, best, since = self._torch_epochs(x, y, orders, best, since, out)
            done += ran
        if fused:
            self._fused.store(views)
            self._sync_torch_steps()
        reason = _REASONS.get(code, "max_epochs")
        return FitResult(done, losses[:done].copy(), reason, self.steps - steps_before)

    def _torch_epochs(self, x: np.ndarray, y: np.ndarray, orders: np.ndarray, best: float,
                      since: int, out: np.ndarray) -> tuple[int, int, float, int]:
        """Plain PyTorch epochs with the same shuffles and stop rule as the kernel."""
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # tiny matrices: threading only adds overhead
        try:
            xt, yt = torch.from_numpy(x), torch.from_numpy(y)
            loss_fn = torch.nn.MSELoss()
            n, b = len(y), self.batch_size
            for e, order in enumerate(orders):
                index = torch.from_numpy(order)
                total = 0.0
                for start in range(0, n, b):
                    rows = index[start: start + b]
                    self.optimizer.zero_grad(set_to_none=False)
                    loss = loss_fn(self.network(xt[rows]), yt[rows])
                    loss.backward()
                    self.optimizer.step()
                    self.steps += 1
                    total += loss.item() * len(rows)
                out[e] = total / n
                code, best, since = stop_rule(out[e], best, since, self.loss_tolerance,
                                               self.patience)
                if code:
                    return e + 1, code, best, since
            return len(orders), 0, best, since
        finally:
            torch.set_num_threads(threads)
