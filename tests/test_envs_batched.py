"""QuadnavVectorEnv agrees step for step with independent QuadnavEnv copies."""

from __future__ import annotations

import numpy as np
import pytest

from quadnav.envs import EnvArgumentError, QuadnavEnv, QuadnavVectorEnv
from quadnav.grid import NULL_ACTION
from quadnav.worldgen import SIZES, random_block


def run_both(num_envs: int, steps: int, seed: int, **kwargs) -> None:
    """Step a batch and ``num_envs`` single envs (reset by hand like NEXT_STEP) in lockstep."""
    batch = QuadnavVectorEnv(num_envs, **kwargs)
    singles = [QuadnavEnv(**kwargs) for _ in range(num_envs)]
    obs_b, info_b = batch.reset(seed=seed)
    firsts = [env.reset(seed=seed) for env in singles]
    np.testing.assert_array_equal(obs_b, np.stack([o for o, _ in firsts]))
    masks = np.stack([info["action_mask"] for _, info in firsts])
    np.testing.assert_array_equal(info_b["action_mask"], masks)
    rng = np.random.default_rng(seed)
    done = np.zeros(num_envs, dtype=bool)
    episodes_ended = 0
    for _ in range(steps):
        actions = rng.integers(0, batch.single_action_space.n, num_envs)
        obs_b, rew_b, term_b, trunc_b, info_b = batch.step(actions)
        for e, env in enumerate(singles):
            if done[e]:
                obs, _ = env.reset()
                reward, terminated, truncated = 0.0, False, False
                mask = env._info(False, False)["action_mask"]
            else:
                obs, reward, terminated, truncated, info = env.step(actions[e])
                mask = info["action_mask"]
                assert info["collided"] == info_b["collided"][e]
                assert info["is_success"] == info_b["is_success"][e]
            np.testing.assert_array_equal(obs_b[e], obs)
            assert rew_b[e] == pytest.approx(float(reward), abs=1e-12)
            assert (term_b[e], trunc_b[e]) == (terminated, truncated)
            np.testing.assert_array_equal(info_b["action_mask"][e], mask)
        done = term_b | trunc_b
        episodes_ended += int(done.sum())
    assert episodes_ended > 0


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"collision": "stay", "max_steps": 40},
        {"observation": "egocentric", "include_null_action": False, "max_steps": 25},
        {"world": random_block(SIZES["medium"].lower, SIZES["medium"].upper, num_blocks=12,
                               block_height=2.5, seed=3), "collision": "stay", "max_steps": 30},
    ],
    ids=["paper", "persistent", "egocentric-26", "medium-world"],
)
def test_batched_and_single_steps_agree_on_random_rollouts(kwargs: dict) -> None:
    run_both(num_envs=6, steps=120, seed=4, **kwargs)


def test_next_step_autoreset_returns_the_start() -> None:
    envs = QuadnavVectorEnv(2)
    start_obs, _ = envs.reset(seed=0)
    obs, reward, terminated, _, _ = envs.step(np.array([26, 22]))  # env 0 collides
    assert terminated.tolist() == [True, False] and reward[0] == -100.0
    obs, reward, terminated, _, _ = envs.step(np.array([22, 22]))
    np.testing.assert_array_equal(obs[0], start_obs[0])  # reset, action ignored
    assert reward[0] == 0.0 and not terminated[0]
    assert envs.voxels.tolist() == [[2, 2, 2], [4, 2, 2]]


def test_batched_truncation_and_step_counter() -> None:
    envs = QuadnavVectorEnv(3, max_steps=4)
    envs.reset(seed=0)
    truncs = [envs.step(np.full(3, NULL_ACTION))[3].tolist() for _ in range(6)]
    assert truncs == [[False] * 3] * 3 + [[True] * 3] + [[False] * 3] * 2


def test_batched_persistent_mask_blocks_a_collided_action_per_env() -> None:
    envs = QuadnavVectorEnv(2, collision="stay")
    _, info0 = envs.reset(seed=0)
    face = 25  # (+1, +1, 0): unsensed, collides from the start
    _, reward, terminated, _, info = envs.step(np.array([face, NULL_ACTION]))
    assert reward[0] == -100.0 and not terminated.any()
    assert info["action_mask"][0, face] == 0 and info["action_mask"][1, face] == 1
    np.testing.assert_array_equal(info["action_mask"][1], info0["action_mask"][1])


def test_returned_batches_are_fresh_arrays() -> None:
    envs = QuadnavVectorEnv(2)
    obs, info = envs.reset(seed=0)
    obs2, _, _, _, info2 = envs.step(np.array([22, 22]))
    assert not np.shares_memory(obs, obs2)
    assert not np.shares_memory(info["action_mask"], info2["action_mask"])
    assert not np.shares_memory(obs2, envs._obs.obs)


def test_info_keys_come_with_gymnasiums_masks() -> None:
    envs = QuadnavVectorEnv(3)
    _, info = envs.reset(seed=0)
    for key in ("action_mask", "collided", "is_success"):
        assert info[f"_{key}"].tolist() == [True, True, True]
    np.testing.assert_array_equal(envs.action_masks(), info["action_mask"].astype(bool))


def test_reset_options_move_every_robot() -> None:
    envs = QuadnavVectorEnv(2)
    grid = envs.task.grid
    obs, _ = envs.reset(seed=0, options={"start": grid.index_to_point((4, 2, 2))})
    assert obs[:, :3].tolist() == [[4.0, 2.0, 2.0]] * 2


def test_batched_bad_input() -> None:
    with pytest.raises(EnvArgumentError, match="fixed world"):
        QuadnavVectorEnv(2, "random")
    with pytest.raises(EnvArgumentError, match="num_envs"):
        QuadnavVectorEnv(0)
    envs = QuadnavVectorEnv(2)
    envs.reset(seed=0)
    with pytest.raises(EnvArgumentError, match="2 integers"):
        envs.step(np.array([1, 2, 3]))
    with pytest.raises(EnvArgumentError, match=r"0\.\.26"):
        envs.step(np.array([0, 27]))
