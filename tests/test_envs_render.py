"""rgb_array frames: shape, dtype, and that they show the episode."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from quadnav.envs import ENV_IDS, QuadnavEnv


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_every_render_mode_returns_an_rgb_frame(env_id: str) -> None:
    env = gymnasium.make(env_id, render_mode="rgb_array")
    for mode in env.metadata["render_modes"]:
        assert mode == "rgb_array"
    env.reset(seed=1)
    first = env.render()
    assert isinstance(first, np.ndarray)
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape == (360, 480, 3)
    env.step(env.action_space.sample())
    assert env.render().shape == first.shape
    env.close()
    env.close()  # closing twice is allowed


def test_frames_follow_the_robot_and_the_world() -> None:
    env = QuadnavEnv(render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    for action in (22, 22, 10):  # (+1, 0, 0) twice, then (0, -1, 0): all free
        assert not env.step(action)[4]["collided"]
    after = env.render()
    assert not np.array_equal(before, after)
    assert len(np.unique(after.reshape(-1, 3), axis=0)) > 20  # a drawing, not a flat image
    env.reset(seed=0)
    np.testing.assert_array_equal(env.render(), before)  # same state, same picture


def test_random_worlds_are_redrawn_on_reset() -> None:
    env = QuadnavEnv("random", render_mode="rgb_array")
    env.reset(seed=0)
    a = env.render()
    env.reset(seed=1)
    assert not np.array_equal(a, env.render())


def test_render_without_a_mode_returns_none() -> None:
    env = QuadnavEnv()
    env.reset(seed=0)
    assert env.render() is None
