"""The fit: fused kernel == PyTorch, early stopping on both rules, sync with the module."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from quadnav.agents import Fitter, QNetwork, state_action_matrix
from quadnav.errors import QuadnavError
from quadnav.navigation import NavigationTask
from quadnav.worlds import paper_world


def paper_rows(count: int = 130) -> tuple[np.ndarray, np.ndarray]:
    """Real state-action vectors from the paper map with targets on the paper's scale."""
    task = NavigationTask.from_world(paper_world())
    rng = np.random.default_rng(0)
    free = np.argwhere(~task.grid.occupied)
    voxels = free[rng.choice(len(free), size=count // 27 + 1, replace=False)]
    x = np.concatenate([state_action_matrix(task.observe(v)) for v in voxels])[:count]
    y = rng.uniform(-100, 100, size=count).astype(np.float32)
    return x, y


def fitter(backend: str, seed: int = 0, **kwargs: object) -> Fitter:
    net = QNetwork(generator=torch.Generator().manual_seed(seed))
    return Fitter(net, np.random.default_rng(7), backend=backend, **kwargs)  # type: ignore[arg-type]


def params(f: Fitter) -> list[np.ndarray]:
    return [p.detach().numpy().copy() for p in f.network.parameters()]


@pytest.mark.parametrize("epochs", [1, 15])
def test_fused_fit_equals_torch_fit(epochs: int) -> None:
    x, y = paper_rows()
    fused, plain = (fitter(b, max_epochs=epochs, loss_tolerance=-1.0, patience=10**6)
                    for b in ("fused", "torch"))
    assert all(np.array_equal(a, b) for a, b in zip(params(fused), params(plain), strict=True))
    r_fused, r_torch = fused.fit(x, y), plain.fit(x, y)
    assert r_fused.epochs == r_torch.epochs == epochs
    assert r_fused.optimizer_steps == r_torch.optimizer_steps == epochs * 7  # ceil(130 / 20)
    np.testing.assert_allclose(r_fused.losses, r_torch.losses, rtol=1e-5)
    tol = 1e-6 if epochs == 1 else 2e-5
    for a, b in zip(params(fused), params(plain), strict=True):
        np.testing.assert_allclose(a, b, atol=tol, rtol=0)
    # Adam's moments and step agree too (the fused kernel writes them back).
    for p_f, p_t in zip(fused.network.parameters(), plain.network.parameters(), strict=True):
        s_f, s_t = fused.optimizer.state[p_f], plain.optimizer.state[p_t]
        assert float(s_f["step"]) == float(s_t["step"]) == epochs * 7
        m_f, m_t = s_f["exp_avg"].numpy(), s_t["exp_avg"].numpy()
        # moments are in gradient units (targets ±100): compare relative to their scale
        np.testing.assert_allclose(m_f, m_t, atol=10 * tol * float(np.abs(m_t).max()) + 1e-9)
    # and a second fit continues from the carried-over weights in both
    r2_fused, r2_torch = fused.fit(x, y), plain.fit(x, y)
    np.testing.assert_allclose(r2_fused.losses, r2_torch.losses, rtol=1e-4)


@pytest.mark.parametrize("backend", ["fused", "torch"])
def test_stops_when_loss_below_tolerance(backend: str) -> None:
    x, y = paper_rows(5)
    result = fitter(backend, loss_tolerance=1e9).fit(x, y)
    assert (result.epochs, result.stop_reason) == (1, "tolerance")
    # a learnable target: the loss really falls below 1e-4 before 2000 epochs
    result = fitter(backend).fit(x[:1], np.array([0.5], np.float32))
    assert result.stop_reason == "tolerance"
    assert result.final_loss < 1e-4 and result.epochs < 2000
    assert np.all(result.losses[:-1] >= 1e-4)


@pytest.mark.parametrize("backend", ["fused", "torch"])
def test_stops_when_best_loss_not_improved_for_patience_epochs(backend: str) -> None:
    # lr = 0: one row, the loss never changes; best set at epoch 1, then 5 without improvement.
    x, y = paper_rows(1)
    result = fitter(backend, learning_rate=0.0, patience=5).fit(x, y)
    assert (result.epochs, result.stop_reason) == (6, "patience")
    assert len(set(result.losses.tolist())) == 1


@pytest.mark.parametrize("backend", ["fused", "torch"])
def test_max_epochs_and_empty(backend: str) -> None:
    x, y = paper_rows(45)
    f = fitter(backend, max_epochs=7, loss_tolerance=-1.0, patience=10**6)
    result = f.fit(x, y)
    assert (result.epochs, result.stop_reason, result.optimizer_steps) == (7, "max_epochs", 21)
    assert len(result.losses) == 7
    empty = f.fit(np.empty((0, 23), np.float32), np.empty(0, np.float32))
    assert (empty.epochs, empty.stop_reason) == (0, "empty") and np.isnan(empty.final_loss)


def test_module_is_in_sync_after_fused_fit() -> None:
    x, y = paper_rows()
    f = fitter("fused", max_epochs=3)
    f.fit(x, y)
    with torch.no_grad():
        q_torch = f.network(torch.from_numpy(x)).numpy()
    np.testing.assert_allclose(f.network.q_numpy(x), q_torch, rtol=1e-5, atol=1e-4)
    loss = float(np.mean((q_torch - y) ** 2))
    assert loss == pytest.approx(f.fit(x, y).losses[0], rel=0.05)


def test_fused_backend_rejects_wide_networks() -> None:
    with pytest.raises(QuadnavError, match="backend='torch'"):
        Fitter(QNetwork(hidden_units=80), np.random.default_rng(0), backend="fused")


def test_the_fused_fit_builds_no_torch_optimizer_and_its_state_loads_into_torch_adam() -> None:
    x, y = paper_rows()
    fused = fitter("fused", max_epochs=3, loss_tolerance=-1.0, patience=10**6)
    fused.fit(x, y)
    assert fused._optimizer is None  # the kernel never needed torch's Adam
    state = fused.optimizer_state_dict()
    plain = fitter("torch", max_epochs=3, loss_tolerance=-1.0, patience=10**6)
    plain.optimizer.load_state_dict(state)  # torch's own loader accepts the layout
    assert plain.optimizer.state_dict()["param_groups"] == state["param_groups"]
    resumed = fitter("fused", max_epochs=3, loss_tolerance=-1.0, patience=10**6)
    resumed.load_optimizer_state(state)
    assert resumed.steps == fused.steps == 3 * 7
    for a, b in zip(resumed._exp_avg_sq, fused._exp_avg_sq, strict=True):
        assert torch.equal(a, b)
