"""The fit after each episode: Adam on mini-batches of the whole training set (SPEC §5).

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
    One numba kernel that runs whole epochs (forward, backward, Adam, the
    epoch loss and the early-stopping rule) on the module's own parameter and
    Adam-state memory, so the torch module is always in sync. It follows the
    torch arithmetic step by step in float32 (same mini-batches, the same Adam
    update order); only the summation order of the dot products differs, so the
    two agree to float32 rounding (see ``tests/test_agents_fit.py``).

Both draw each chunk of ``chunk_epochs`` shuffles at once from the generator, so
they consume the random stream identically.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
import torch

from quadnav.agents.qnetwork import QNetwork

__all__ = ["FitResult", "Fitter", "StopReason"]

StopReason = Literal["tolerance", "patience", "max_epochs", "empty"]
_REASONS: dict[int, StopReason] = {1: "tolerance", 2: "patience"}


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
        self.optimizer = torch.optim.Adam(network.parameters(), lr=self.learning_rate,
                                          foreach=False)
        self.steps = 0
        self._init_state()

    # ---------------------------------------------------------------- state
    def _init_state(self) -> None:
        """Create Adam's state up front (torch would do it lazily) so the fused kernel
        can work on the same tensors."""
        for p in self.network.parameters():
            state = self.optimizer.state[p]
            if len(state) == 0:
                state["step"] = torch.tensor(0.0)
                state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        self.steps = int(self.optimizer.state[next(self.network.parameters())]["step"].item())

    def load_optimizer_state(self, state_dict: dict) -> None:
        """Restore Adam's state (from :meth:`torch.optim.Optimizer.state_dict`)."""
        self.optimizer.load_state_dict(state_dict)
        self._init_state()

    def _fused_views(self) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
        params = self.network.numpy_weights()
        states = [self.optimizer.state[p] for p in self.network.parameters()]
        return (params, [s["exp_avg"].numpy() for s in states],
                [s["exp_avg_sq"].numpy() for s in states])

    # ------------------------------------------------------------------ fit
    def fit(self, inputs: np.ndarray, targets: np.ndarray) -> FitResult:
        """Train on ``(n, 23)`` float32 inputs and ``(n,)`` targets until a stop rule fires."""
        x = np.ascontiguousarray(inputs, dtype=np.float32)
        y = np.ascontiguousarray(targets, dtype=np.float32)
        n = len(y)
        if n == 0 or self.max_epochs == 0:
            reason: StopReason = "empty" if n == 0 else "max_epochs"
            return FitResult(0, np.empty(0), reason, 0)
        losses = np.empty(self.max_epochs, dtype=np.float64)
        best, since, done, code = np.inf, 0, 0, 0
        steps_before = self.steps
        identity = np.arange(n, dtype=np.int64)
        if self.backend == "fused":
            params, means, squares = self._fused_views()
        while done < self.max_epochs and code == 0:
            count = min(self.chunk_epochs, self.max_epochs - done)
            orders = self.rng.permuted(np.broadcast_to(identity, (count, n)), axis=1)
            out = losses[done: done + count]
            if self.backend == "fused":
                ran, code, self.steps, best, since = _fit_epochs(  # type: ignore[call-arg]
                    x, y, orders, *params, *means, *squares, self.steps, self.learning_rate,
                    0.9, 0.999, 1e-8, self.batch_size, self.loss_tolerance, self.patience,
                    best, since, out)
            else:
                ran, code, best, since = self._torch_epochs(x, y, orders, best, since, out)
            done += ran
        if self.backend == "fused":
            for p in self.network.parameters():
                self.optimizer.state[p]["step"].fill_(float(self.steps))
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
                code, best, since = _stop_rule(out[e], best, since, self.loss_tolerance,
                                               self.patience)
                if code:
                    return e + 1, code, best, since
            return len(orders), 0, best, since
        finally:
            torch.set_num_threads(threads)


@numba.njit(cache=True)
def _stop_rule(loss: float, best: float, since: int, tolerance: float,
               patience: int) -> tuple[int, float, int]:
    """Early stopping after an epoch: ``(code, best, since)``, code 1 = below
    tolerance, 2 = best loss not improved for ``patience`` epochs, 0 = go on."""
    if loss < tolerance:
        return 1, min(best, loss), 0
    if loss < best:
        return 0, loss, 0
    since += 1
    return (2 if since >= patience else 0), best, since


@numba.njit(cache=True, inline="always")
def _adam(p: np.ndarray, g: np.ndarray, m: np.ndarray, v: np.ndarray, neg_step: np.float32,
          bc2_sqrt: np.float32, beta1: np.float32, beta2: np.float32,
          eps: np.float32) -> None:
    # The single-tensor torch.optim.Adam update, element by element, in float32.
    one = np.float32(1.0)
    w1 = one - beta1
    w2 = one - beta2
    p, g, m, v = p.reshape(-1), g.reshape(-1), m.reshape(-1), v.reshape(-1)
    for k in range(p.size):
        mk = m[k] + w1 * (g[k] - m[k])             # exp_avg.lerp_(grad, 1 - beta1)
        vk = v[k] * beta2 + w2 * g[k] * g[k]        # exp_avg_sq.mul_(b2).addcmul_(g, g, 1 - b2)
        m[k] = mk
        v[k] = vk
        denom = np.sqrt(vk) / bc2_sqrt + eps
        p[k] = p[k] + neg_step * mk / denom         # param.addcdiv_(exp_avg, denom, -step_size)


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _fit_epochs(x, y, orders, w1, b1, w2, b2, w3, b3, m_w1, m_b1, m_w2, m_b2, m_w3, m_b3,
                v_w1, v_b1, v_w2, v_b2, v_w3, v_b3, step, lr, beta1, beta2, eps, batch_size,
                tolerance, patience, best, since, losses):  # pragma: no cover - compiled
    """Run the epochs of ``orders`` (one shuffle per row) until a stop rule fires.

    Returns ``(epochs_run, stop_code, adam_step, best, since)``.
    """
    n, d = x.shape
    h = w1.shape[0]
    bmax = min(batch_size, n)
    f32 = np.float32
    h1 = np.empty((bmax, h), np.float32)
    h2 = np.empty((bmax, h), np.float32)
    g1 = np.empty((bmax, h), np.float32)
    g2 = np.empty((bmax, h), np.float32)
    out = np.empty(bmax, np.float32)
    go = np.empty(bmax, np.float32)
    gw1 = np.empty_like(w1)
    gb1 = np.empty_like(b1)
    gw2 = np.empty_like(w2)
    gb2 = np.empty_like(b2)
    gw3 = np.empty_like(w3)
    gb3 = np.empty_like(b3)
    fb1, fb2, feps = f32(beta1), f32(beta2), f32(eps)
    code = 0
    for e in range(orders.shape[0]):
        order = orders[e]
        total = 0.0
        for start in range(0, n, batch_size):
            bn = min(batch_size, n - start)
            # forward
            for r in range(bn):
                row = order[start + r]
                for j in range(h):
                    acc = f32(0.0)
                    for i in range(d):
                        acc += x[row, i] * w1[j, i]
                    acc += b1[j]
                    h1[r, j] = acc if acc > 0 else f32(0.0)
                for k in range(h):
                    acc = f32(0.0)
                    for j in range(h):
                        acc += h1[r, j] * w2[k, j]
                    acc += b2[k]
                    h2[r, k] = acc if acc > 0 else f32(0.0)
                acc = f32(0.0)
                for k in range(h):
                    acc += h2[r, k] * w3[0, k]
                out[r] = acc + b3[0]
            # MSE loss and its gradient 2 (q - y) / bn
            sq = f32(0.0)
            norm = f32(2.0 / bn)
            for r in range(bn):
                diff = out[r] - y[order[start + r]]
                sq += diff * diff
                go[r] = norm * diff
            total += float(sq / f32(bn)) * bn
            # backward
            gw1[:] = 0
            gb1[:] = 0
            gw2[:] = 0
            gb2[:] = 0
            gw3[:] = 0
            gb3[:] = 0
            for r in range(bn):
                row = order[start + r]
                gb3[0] += go[r]
                for k in range(h):
                    gw3[0, k] += go[r] * h2[r, k]
                    g2[r, k] = go[r] * w3[0, k] if h2[r, k] > 0 else f32(0.0)
                    gb2[k] += g2[r, k]
                for j in range(h):
                    g1[r, j] = f32(0.0)
                for k in range(h):
                    gk = g2[r, k]
                    if gk != 0:
                        for j in range(h):
                            gw2[k, j] += gk * h1[r, j]
                            g1[r, j] += gk * w2[k, j]
                for j in range(h):
                    gj = g1[r, j] if h1[r, j] > 0 else f32(0.0)
                    if gj != 0:
                        gb1[j] += gj
                        for i in range(d):
                            gw1[j, i] += gj * x[row, i]
            # Adam
            step += 1
            bc1 = 1.0 - beta1**step
            neg_step = f32(-(lr / bc1))
            bc2_sqrt = f32(np.sqrt(1.0 - beta2**step))
            _adam(w1, gw1, m_w1, v_w1, neg_step, bc2_sqrt, fb1, fb2, feps)
            _adam(b1, gb1, m_b1, v_b1, neg_step, bc2_sqrt, fb1, fb2, feps)
            _adam(w2, gw2, m_w2, v_w2, neg_step, bc2_sqrt, fb1, fb2, feps)
            _adam(b2, gb2, m_b2, v_b2, neg_step, bc2_sqrt, fb1, fb2, feps)
            _adam(w3, gw3, m_w3, v_w3, neg_step, bc2_sqrt, fb1, fb2, feps)
            _adam(b3, gb3, m_b3, v_b3, neg_step, bc2_sqrt, fb1, fb2, feps)
        losses[e] = total / n
        code, best, since = _stop_rule(losses[e], best, since, tolerance, patience)
        if code:
            return e + 1, code, step, best, since
    return orders.shape[0], code, step, best, since
