"""A real client: Stable-Baselines3's DQN trains on the env."""

from __future__ import annotations

import warnings

import gymnasium
import torch
from stable_baselines3 import DQN
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import quadnav  # noqa: F401  (registers the ids)


def test_sb3_env_checker_accepts_every_fixed_map() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for env_id in ("quadnav/PaperMap-v0", "quadnav/PaperMapPersistent-v0"):
            sb3_check_env(gymnasium.make(env_id).unwrapped, warn=True)


def test_dqn_trains_a_few_thousand_steps_and_predicts_finite_values() -> None:
    env = gymnasium.make("quadnav/PaperMap-v0")
    model = DQN(
        "MlpPolicy", env, learning_starts=500, train_freq=4, target_update_interval=500,
        buffer_size=5_000, batch_size=32, exploration_fraction=0.5, seed=0, device="cpu",
        policy_kwargs={"net_arch": [50, 50]},  # the paper's two hidden layers of 50
    )
    before = [p.detach().clone() for p in model.q_net.parameters()]
    model.learn(total_timesteps=3_000)
    assert model.num_timesteps == 3_000
    assert model._n_updates > 0
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(action))
    with torch.no_grad():
        q = model.q_net(torch.as_tensor(obs[None], dtype=torch.float32))
    assert q.shape == (1, 27) and bool(torch.isfinite(q).all())
    after = list(model.q_net.parameters())
    assert any(not torch.equal(b, a) for b, a in zip(before, after, strict=True))
