"""Registered ids: gymnasium.make works, check_env is clean, import quadnav registers them."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import quadnav  # noqa: F401  (registers the ids)
from quadnav.envs import ENV_IDS, QuadnavEnv, QuadnavVectorEnv

IDS = sorted(ENV_IDS)


def test_the_documented_ids_are_registered() -> None:
    assert IDS == sorted([
        "quadnav/PaperMap-v0",
        "quadnav/PaperMapPersistent-v0",
        "quadnav/RandomBlocks-v0",
        "quadnav/RandomBlocksMedium-v0",
        "quadnav/RandomBlocksLarge-v0",
    ])
    for env_id in IDS:
        assert env_id in gymnasium.registry


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_any_warning(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(env_id)
        check_env(env.unwrapped)
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_make_builds_the_configured_env(env_id: str) -> None:
    env = gymnasium.make(env_id)
    inner = env.unwrapped
    assert isinstance(inner, QuadnavEnv)
    kwargs = ENV_IDS[env_id]
    assert inner.observation == kwargs["observation"]
    assert inner.collision == kwargs["collision"]
    assert inner.random_world == (kwargs["world"] == "random")
    assert env.action_space == gymnasium.spaces.Discrete(27)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)


def test_make_passes_overrides_to_the_env() -> None:
    env = gymnasium.make("quadnav/RandomBlocks-v0", observation="paper", include_null_action=False)
    assert env.unwrapped.observation == "paper"
    assert env.action_space == gymnasium.spaces.Discrete(26)


@pytest.mark.parametrize("env_id", ["quadnav/PaperMap-v0", "quadnav/PaperMapPersistent-v0"])
def test_make_vec_uses_the_batched_env(env_id: str) -> None:
    envs = gymnasium.make_vec(env_id, num_envs=3)
    assert isinstance(envs.unwrapped, QuadnavVectorEnv)
    obs, info = envs.reset(seed=0)
    assert obs.shape == (3, 20) and info["action_mask"].shape == (3, 27)
    assert envs.unwrapped.collision == ENV_IDS[env_id]["collision"]


def test_random_ids_fall_back_to_a_sync_vector_env() -> None:
    envs = gymnasium.make_vec("quadnav/RandomBlocks-v0", num_envs=2)
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, 20)
    assert not np.array_equal(obs[0], obs[1])  # two seeds, two worlds


def test_import_quadnav_registers_the_ids_without_torch_or_matplotlib() -> None:
    code = (
        "import sys, quadnav, gymnasium\n"
        "env = gymnasium.make('quadnav/PaperMap-v0')\n"
        "print(sorted(m for m in ('torch', 'matplotlib', 'quadnav.envs.navigation_env')"
        " if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    # make() loads the env class (it is the entry point), never torch or matplotlib.
    assert out.stdout.strip() == "['quadnav.envs.navigation_env']"
    bare = subprocess.run(
        [sys.executable, "-c", "import sys, quadnav; print('quadnav.envs.navigation_env' in "
         "sys.modules, 'quadnav/PaperMap-v0' in sys.modules['gymnasium'].registry)"],
        capture_output=True, text=True, check=True,
    )
    assert bare.stdout.strip() == "False True"
