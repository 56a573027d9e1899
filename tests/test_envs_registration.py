"""Registered ids: gymnasium.make works, check_env is clean, import quadnav.envs registers them."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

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


def test_importing_quadnav_envs_registers_the_ids_without_torch_or_matplotlib() -> None:
    code = (
        "import sys, quadnav.envs, gymnasium\n"
        "env = gymnasium.make('quadnav/PaperMap-v0')\n"
        "print(sorted(m for m in ('torch', 'matplotlib', 'quadnav.envs.navigation_env')"
        " if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    # make() loads the env class (it is the entry point), never torch or matplotlib.
    assert out.stdout.strip() == "['quadnav.envs.navigation_env']"
    bare = subprocess.run(
        [sys.executable, "-c", "import sys, quadnav.envs; print('quadnav.envs.navigation_env' "
         "in sys.modules, 'quadnav/PaperMap-v0' in sys.modules['gymnasium'].registry)"],
        capture_output=True, text=True, check=True,
    )
    assert bare.stdout.strip() == "False True"


def test_import_quadnav_and_its_worlds_load_no_gymnasium() -> None:
    code = "import sys, quadnav, quadnav.worlds; print('gymnasium' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_module_prefix_form_registers_by_itself() -> None:
    code = ("import gymnasium; env = gymnasium.make('quadnav.envs:quadnav/PaperMap-v0'); "
            "print(env.spec.max_episode_steps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "500"


@pytest.mark.parametrize("env_id", IDS)
def test_the_spec_carries_the_papers_step_budget(env_id: str) -> None:
    env = gymnasium.make(env_id)
    assert env.spec is not None and env.spec.max_episode_steps == 500
    env.reset(seed=0)
    null = 13
    steps, truncated = 0, False
    if ENV_IDS[env_id]["collision"] == "stay" or env_id == "quadnav/PaperMap-v0":
        while not truncated:
            truncated = env.step(null)[3]
            steps += 1
        assert steps == 500
    longer = gymnasium.make(env_id, max_episode_steps=700)
    assert longer.spec is not None and longer.spec.max_episode_steps == 700


def test_make_vec_takes_the_spec_budget_and_wrappers_in_sync_mode() -> None:
    envs = gymnasium.make_vec("quadnav/PaperMap-v0", num_envs=2)
    assert envs.unwrapped.settings.max_steps == 500
    wrapped = gymnasium.make_vec("quadnav/PaperMap-v0", num_envs=2, vectorization_mode="sync",
                                 wrappers=[gymnasium.wrappers.RecordEpisodeStatistics])
    obs, _ = wrapped.reset(seed=0)
    assert obs.shape == (2, 20)
    for _ in range(3):
        obs, *_ = wrapped.step(np.array([22, 22]))
    assert obs[:, 0].tolist() == [5.0, 5.0]
