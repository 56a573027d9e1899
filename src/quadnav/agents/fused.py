"""The fused fit kernel: whole epochs of forward, backward and Adam in one numba call.

PyTorch spends ~50–100 µs of per-call overhead on each optimizer step of this
tiny network; the arithmetic is ~200k multiply-adds. This kernel runs the same
float32 arithmetic as ``QNetwork`` + ``MSELoss`` + ``torch.optim.Adam`` (single
tensor update, same operation order per element) over many epochs, with the
epoch loss and the early-stopping rule inside, so a fit costs one Python call
per chunk of epochs.

To let LLVM vectorise every inner loop with compile-time trip counts, the
weights live in a padded layout during a fit: inputs padded to
:data:`D_PAD` = 24 columns, hidden layers to :data:`H_PAD` = 56 units (so the fused
backend takes at most 56 hidden units; use ``backend="torch"`` beyond), all
padding zero. Padded weights get exactly zero gradient (their units are never
active, their inputs are zero), so they stay zero and do not change any real
value; only the summation order of dot products differs from torch's BLAS,
i.e. the two agree to float32 rounding. Layout inside the flat buffer:
``W1ᵀ (24×56) | b1 | W2ᵀ (56×56) | W2 (56×56) | b2 | w3 | b3``; the second copy of
``W2`` serves the backward pass and is refreshed after every step.
"""

from __future__ import annotations

import numba
import numpy as np

from quadnav.errors import QuadnavError

__all__ = ["D_PAD", "H_PAD", "FusedState", "fit_epochs", "stop_rule"]

D_PAD = 24
H_PAD = 56
_O_W1T = 0
_O_B1 = _O_W1T + D_PAD * H_PAD
_O_W2T = _O_B1 + H_PAD
_O_W2N = _O_W2T + H_PAD * H_PAD
_O_B2 = _O_W2N + H_PAD * H_PAD
_O_W3 = _O_B2 + H_PAD
_O_B3 = _O_W3 + H_PAD
_SIZE = _O_B3 + 16


class FusedState:
    """Padded copies of the six parameters and of Adam's two moments.

    ``load`` copies torch-layout arrays ``[W1, b1, W2, b2, W3, b3]`` in;
    ``store`` writes them back into the same arrays (in place).
    """

    def __init__(self, inputs: int, hidden: int) -> None:
        if inputs > D_PAD or hidden > H_PAD:
            raise QuadnavError(f"the fused kernel takes at most {D_PAD} inputs and {H_PAD} "
                             f"hidden units, got {inputs} and {hidden}; use backend='torch'")
        self.inputs, self.hidden = inputs, hidden
        self.params = np.zeros(_SIZE, np.float32)
        self.first = np.zeros(_SIZE, np.float32)
        self.second = np.zeros(_SIZE, np.float32)

    def _views(self, flat: np.ndarray) -> tuple[np.ndarray, ...]:
        d, h = self.inputs, self.hidden
        w1t = flat[_O_W1T:_O_B1].reshape(D_PAD, H_PAD)[:d, :h]
        w2t = flat[_O_W2T:_O_W2N].reshape(H_PAD, H_PAD)[:h, :h]
        w2n = flat[_O_W2N:_O_B2].reshape(H_PAD, H_PAD)[:h, :h]
        return (w1t, flat[_O_B1:_O_B1 + h], w2t, w2n, flat[_O_B2:_O_B2 + h],
                flat[_O_W3:_O_W3 + h], flat[_O_B3:_O_B3 + 1])

    def load(self, arrays: list[list[np.ndarray]]) -> None:
        """Copy ``[params, exp_avg, exp_avg_sq]`` (each torch-layout) in."""
        for flat, (w1, b1, w2, b2, w3, b3) in zip(
                (self.params, self.first, self.second), arrays, strict=True):
            w1t, vb1, w2t, w2n, vb2, vw3, vb3 = self._views(flat)
            w1t[:] = w1.T
            vb1[:] = b1
            w2t[:] = w2.T
            w2n[:] = w2
            vb2[:] = b2
            vw3[:] = w3[0]
            vb3[:] = b3

    def store(self, arrays: list[list[np.ndarray]]) -> None:
        """Write the padded state back into ``[params, exp_avg, exp_avg_sq]`` in place."""
        for flat, (w1, b1, w2, b2, w3, b3) in zip(
                (self.params, self.first, self.second), arrays, strict=True):
            w1t, vb1, w2t, _, vb2, vw3, vb3 = self._views(flat)
            w1[:] = w1t.T
            b1[:] = vb1
            w2[:] = w2t.T
            b2[:] = vb2
            w3[0] = vw3
            b3[:] = vb3

    def pad_inputs(self, x: np.ndarray) -> np.ndarray:
        """``(n, inputs)`` → ``(n, D_PAD)`` float32 with zero padding."""
        out = np.zeros((len(x), D_PAD), np.float32)
        out[:, : self.inputs] = x
        return out


@numba.njit(cache=True, inline="always", error_model="numpy")
def _adam(p, g, m, v, neg_step, bc2_sqrt, beta1, beta2, eps):  # pragma: no cover
    # The single-tensor torch.optim.Adam update, element by element, in float32.
    one = np.float32(1.0)
    w1 = one - beta1
    w2 = one - beta2
    for k in range(p.size):
        gk = g[k]
        mk = m[k] + w1 * (gk - m[k])            # exp_avg.lerp_(grad, 1 - beta1)
        vk = v[k] * beta2 + w2 * gk * gk         # exp_avg_sq.mul_(beta2).addcmul_(g, g, 1 - b2)
        m[k] = mk
        v[k] = vk
        denom = np.sqrt(vk) / bc2_sqrt + eps
        p[k] = p[k] + neg_step * mk / denom      # param.addcdiv_(exp_avg, denom, -step_size)


@numba.njit(cache=True)
def stop_rule(loss: float, best: float, since: int, tolerance: float,
              patience: int) -> tuple[int, float, int]:  # pragma: no cover - compiled
    """Early stopping after an epoch: ``(code, best, since)`` with code 1 = loss below
    ``tolerance``, 2 = best loss not improved for ``patience`` epochs, 0 = go on."""
    if loss < tolerance:
        return 1, min(best, loss), 0
    if loss < best:
        return 0, loss, 0
    since += 1
    return (2 if since >= patience else 0), best, since


@numba.njit(cache=True, fastmath={"reassoc", "contract"}, error_model="numpy", nogil=True)
def fit_epochs(x, y, orders, params, first, second, h, step, lr, beta1, beta2, eps,
               batch_size, tolerance, patience, best, since, losses):  # pragma: no cover
    """Run the epochs of ``orders`` (one shuffle per row) on the padded state until a
    stop rule fires. ``x`` is ``(n, D_PAD)`` padded, ``h`` the real hidden width.

    Returns ``(epochs_run, stop_code, adam_step, best, since)``.
    """
    n = x.shape[0]
    f32 = np.float32
    zero = f32(0.0)
    fb1, fb2, feps = f32(beta1), f32(beta2), f32(eps)
    w1t = params[_O_W1T:_O_B1].reshape(D_PAD, H_PAD)
    b1 = params[_O_B1:_O_W2T]
    w2t = params[_O_W2T:_O_W2N].reshape(H_PAD, H_PAD)
    w2n = params[_O_W2N:_O_B2].reshape(H_PAD, H_PAD)
    b2 = params[_O_B2:_O_W3]
    w3 = params[_O_W3:_O_B3]
    grad = np.zeros(_SIZE, np.float32)
    gw1t = grad[_O_W1T:_O_B1].reshape(D_PAD, H_PAD)
    gb1 = grad[_O_B1:_O_W2T]
    gw2t = grad[_O_W2T:_O_W2N].reshape(H_PAD, H_PAD)
    gb2 = grad[_O_B2:_O_W3]
    gw3 = grad[_O_W3:_O_B3]
    bmax = min(batch_size, n)
    a1 = np.zeros((bmax, H_PAD), np.float32)
    a2 = np.zeros((bmax, H_PAD), np.float32)
    g1 = np.zeros(H_PAD, np.float32)
    g2 = np.zeros(H_PAD, np.float32)
    go = np.zeros(bmax, np.float32)
    code = 0
    for e in range(orders.shape[0]):
        order = orders[e]
        total = 0.0
        for start in range(0, n, batch_size):
            bn = min(batch_size, n - start)
            # forward: a = relu(x Wᵀ + b), accumulated from zero then the bias (as addmm)
            sq = zero
            norm = f32(2.0 / bn)
            for r in range(bn):
                row = order[start + r]
                h1 = a1[r]
                h2 = a2[r]
                for j in range(H_PAD):
                    h1[j] = zero
                for i in range(D_PAD):
                    xi = x[row, i]
                    if xi != zero:
                        for j in range(H_PAD):
                            h1[j] += xi * w1t[i, j]
                for j in range(H_PAD):
                    s = h1[j] + b1[j]
                    h1[j] = s if s > zero else zero
                for k in range(H_PAD):
                    h2[k] = zero
                for j in range(H_PAD):
                    hj = h1[j]
                    if hj != zero:
                        for k in range(H_PAD):
                            h2[k] += hj * w2t[j, k]
                q = zero
                for k in range(H_PAD):
                    s = h2[k] + b2[k]
                    s = s if s > zero else zero
                    h2[k] = s
                    q += s * w3[k]
                diff = (q + params[_O_B3]) - y[row]
                sq += diff * diff
                go[r] = norm * diff          # d MSE / d q = 2 (q - y) / bn
            total += float(sq / f32(bn)) * bn
            # backward
            grad[:] = zero
            for r in range(bn):
                row = order[start + r]
                h1 = a1[r]
                h2 = a2[r]
                gr = go[r]
                grad[_O_B3] += gr
                for k in range(H_PAD):
                    gw3[k] += gr * h2[k]
                    g2[k] = gr * w3[k] if h2[k] > zero else zero
                    gb2[k] += g2[k]
                for j in range(H_PAD):
                    hj = h1[j]
                    if hj > zero:
                        for k in range(H_PAD):
                            gw2t[j, k] += hj * g2[k]
                for j in range(H_PAD):
                    g1[j] = zero
                for k in range(H_PAD):
                    gk = g2[k]
                    if gk != zero:
                        for j in range(H_PAD):
                            g1[j] += gk * w2n[k, j]
                for j in range(H_PAD):
                    g1[j] = g1[j] if h1[j] > zero else zero
                    gb1[j] += g1[j]
                for i in range(D_PAD):
                    xi = x[row, i]
                    if xi != zero:
                        for j in range(H_PAD):
                            gw1t[i, j] += xi * g1[j]
            # Adam (skips the backward copy of W2, refreshed from W2ᵀ below)
            step += 1
            neg_step = f32(-(lr / (1.0 - beta1**step)))
            bc2_sqrt = f32(np.sqrt(1.0 - beta2**step))
            _adam(params[:_O_W2N], grad[:_O_W2N], first[:_O_W2N], second[:_O_W2N],
                  neg_step, bc2_sqrt, fb1, fb2, feps)
            _adam(params[_O_B2:], grad[_O_B2:], first[_O_B2:], second[_O_B2:],
                  neg_step, bc2_sqrt, fb1, fb2, feps)
            for j in range(h):
                for k in range(h):
                    w2n[k, j] = w2t[j, k]
        losses[e] = total / n
        code, best, since = stop_rule(losses[e], best, since, tolerance, patience)
        if code:
            return e + 1, code, step, best, since
    return orders.shape[0], code, step, best, since
