"""The generalist's DQN fine-tuning stage: its rewards and targets, the dueling
Q-function, starting from trained weights, and resume ⇒ the same weights."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from quadnav.agents.generalist import (
    DEFAULT_WEIGHTS,
    GeneralistAgent,
    GeneralistNet,
    GeneralistSettings,
    TrainingError,
    load_generalist,
    train_generalist,
)
from quadnav.agents.generalist.fine_tuning import collect_transitions, fit_td, teacher_values
from quadnav.agents.generalist.training import build_pool
from quadnav.envs.belief import MOVES, NUM_ACTIONS, OBS_SIZE
from quadnav.envs.multiworld import MultiWorldVectorEnv
from quadnav.planners import cost_to_go

TINY = GeneralistSettings(seed=1, pool_size=12, num_envs=16, rollout_steps=8, rounds=4,
                          rounds_per_checkpoint=2, beta_rounds=2, minibatch=64,
                          sizes=("paper",), hidden=32, fine_tune_rounds=5, value_rounds=2)


def _weights(path: Path) -> dict[str, torch.Tensor]:
    state: dict[str, torch.Tensor] = torch.load(path, weights_only=True)["state_dict"]
    return state


def _equal(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_the_dueling_q_of_the_best_allowed_move_is_the_value() -> None:
    torch.manual_seed(0)
    net = GeneralistNet(32, value_head=True)
    obs = torch.rand(20, OBS_SIZE) * 2 - 1
    allowed = torch.rand(20, NUM_ACTIONS) < 0.5
    allowed[:, 3] = True
    q, v = net.dueling(obs, allowed)
    adv = net(obs)
    np.testing.assert_allclose(q.masked_fill(~allowed, -1e9).amax(dim=1).detach(), v.detach(),
                               atol=1e-5)
    # Q and A differ by a per-state constant: the same argmax, the same decisions.
    diff = (q - adv).detach()
    np.testing.assert_allclose(diff, diff[:, :1].expand_as(diff), atol=1e-5)
    with pytest.raises(ValueError, match="value head"):
        GeneralistNet(8).dueling(obs, allowed)


def test_transitions_carry_the_path_cost_rewards_and_the_teacher_values() -> None:
    settings = dataclasses.replace(TINY, epsilon=0.3, rollout_steps=40, max_steps=30)
    pool = build_pool(settings)
    envs = MultiWorldVectorEnv(settings.num_envs, pool, collision="stay",
                               max_steps=settings.max_steps)
    obs, info = envs.reset(seed=3)
    c = teacher_values(envs)
    for e in range(settings.num_envs):  # −C(s) read at each robot's own voxel
        w, p = envs.state.world[e], envs.state.pos[e]
        full = cost_to_go(pool.occupancy(w), tuple(pool.arrays.goal[w]))
        assert c[e] == pytest.approx(-full[tuple(p)], rel=1e-6)
    net = load_generalist("default").net  # reaches goals: terminal transitions occur
    _, _, stats = collect_transitions(envs, net, settings, np.random.default_rng(0), obs,
                                      info["action_mask"])
    s, allowed, act, rew, nxt, nxt_allowed, boot, values, teacher = stats["data"]
    assert teacher.shape == (len(act), NUM_ACTIONS) and np.all(teacher <= 1e-4)
    length = np.linalg.norm(MOVES[act], axis=1)
    extra = -rew - length
    assert np.allclose(extra[extra > 1e-6], settings.collision_cost)  # collisions only
    assert (extra > 1e-6).any() and np.all(values <= 0)
    # No bootstrap exactly where the goal was reached (a truncation bootstraps).
    assert np.all((boot == 0) | (boot == 1))
    assert stats["successes"] > 0 and (boot == 0).sum() == stats["successes"]
    assert stats["episodes"] > stats["successes"]
    # An episode's last state (final_obs) has no mask: every move counts as allowed.
    assert not nxt_allowed[boot == 0].any() and nxt_allowed[boot == 1].any(axis=1).mean() > 0.9
    assert s.shape == nxt.shape == (settings.num_envs * 40, OBS_SIZE)
    assert allowed[np.arange(len(act)), act].mean() > 0.4  # behaviour: mostly allowed moves


def test_td_targets_of_terminal_moves_are_their_rewards() -> None:
    torch.manual_seed(0)
    net = GeneralistNet(32, value_head=True)
    rng = np.random.default_rng(0)
    n = 256
    obs = rng.uniform(-1, 1, (n, OBS_SIZE)).astype(np.float32)
    allowed = np.ones((n, NUM_ACTIONS), dtype=bool)
    act = rng.integers(0, NUM_ACTIONS, n)
    rew = -np.linalg.norm(MOVES[act], axis=1).astype(np.float32)
    data = (obs, allowed, act, rew, obs.copy(), allowed, np.zeros(n, np.float32),
            np.zeros(n, np.float32), np.zeros((n, NUM_ACTIONS), np.float32))
    settings = dataclasses.replace(TINY, epochs=300, minibatch=n, teacher_weight=0.0)
    optimizer = torch.optim.Adam(net.parameters(), lr=3e-3)
    fit_td(net, optimizer, settings, data, torch.Generator().manual_seed(0))
    q, _ = net.dueling(torch.from_numpy(obs), torch.from_numpy(allowed))
    taken = q.gather(1, torch.from_numpy(act)[:, None])[:, 0].detach().numpy()
    assert np.abs(taken - rew).mean() < 0.1


def test_fine_tuning_resumes_to_the_same_weights(tmp_path: Path) -> None:
    pool = build_pool(TINY)
    whole = train_generalist(TINY, tmp_path / "whole", pool=pool)
    rows = (tmp_path / "whole" / "progress.csv").read_text().splitlines()[1:]
    assert [r.split(",")[-1] for r in rows] == ["teacher"] * 4 + ["value"] * 2 + ["td"] * 3
    broken = tmp_path / "broken"
    for stop in (4, 6):  # at the stage boundary, then inside the TD stage
        assert not train_generalist(TINY, broken, pool=pool, stop_after_rounds=stop).exists()
    resumed = train_generalist(TINY, broken, pool=pool)
    assert _equal(_weights(whole), _weights(resumed))
    assert "value.weight" in _weights(whole)
    # The teacher's rounds are those of a run without fine-tuning.
    plain = train_generalist(dataclasses.replace(TINY, fine_tune_rounds=0), tmp_path / "plain",
                             pool=pool)
    fine = load_generalist(whole)
    assert fine.net.value is not None
    assert not _equal(_weights(plain), {k: v for k, v in _weights(whole).items()
                                        if not k.startswith("value.")})


def test_fine_tuning_the_shipped_agent_starts_from_its_weights(tmp_path: Path) -> None:
    settings = dataclasses.replace(TINY, rounds=0, init="default", hidden=256,
                                   fine_tune_rounds=2, value_rounds=1, num_envs=8)
    pool = build_pool(settings)
    weights = train_generalist(settings, tmp_path, pool=pool)
    shipped = _weights(DEFAULT_WEIGHTS)
    tuned = _weights(weights)
    assert set(tuned) == set(shipped) | {"value.weight", "value.bias"}
    moved = [k for k in shipped if not torch.equal(shipped[k], tuned[k])]
    assert moved  # the TD round changed the move values
    close = [k for k in shipped if (shipped[k] - tuned[k]).abs().max() < 0.05]
    assert close == list(shipped)  # ... by a small step from the shipped ones
    agent = GeneralistAgent(*_load(weights))
    assert agent.setting("plan_weight") == 3.0


def _load(path: Path) -> tuple[GeneralistNet, dict[str, object]]:
    from quadnav.agents.generalist.training import load_weights

    return load_weights(path)


def test_fine_tuning_settings_are_checked(tmp_path: Path) -> None:
    with pytest.raises(TrainingError, match="rounds may be 0 only"):
        GeneralistSettings(rounds=0)
    with pytest.raises(TrainingError, match="gamma"):
        GeneralistSettings(gamma=1.5)
    with pytest.raises(TrainingError, match="fine_tune_rounds"):
        GeneralistSettings(fine_tune_rounds=-1)
    missing = dataclasses.replace(TINY, init=str(tmp_path / "nothing"))
    with pytest.raises(TrainingError, match="init must be"):
        train_generalist(missing, tmp_path / "run", pool=build_pool(TINY))
    wrong = dataclasses.replace(TINY, init="default", hidden=32)
    with pytest.raises(TrainingError, match="hidden=256"):
        train_generalist(wrong, tmp_path / "run2", pool=build_pool(TINY))
