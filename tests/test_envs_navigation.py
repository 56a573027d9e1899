"""QuadnavEnv against NavigationTask (the oracle of moves, collisions and rewards)."""

from __future__ import annotations

import itertools

import gymnasium
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadnav.envs import ENV_IDS, EnvArgumentError, QuadnavEnv
from quadnav.grid import ACTIONS, NULL_ACTION, action_set
from quadnav.navigation import NavigationTask
from quadnav.planners import astar
from quadnav.sensing import RAY_DIRECTIONS
from quadnav.worlds import Block, World, paper_world

ACTION_OF_OFFSET = {tuple(int(c) for c in offset): a for a, offset in enumerate(ACTIONS)}


def free_voxels(task: NavigationTask) -> np.ndarray:
    return np.argwhere(~task.grid.occupied)


def reference_step(task: NavigationTask, index, action: int) -> tuple:
    """The rules as docs/design.md states them, written out independently of the table."""
    here = np.asarray(index)
    target = here + ACTIONS[action]
    s = task.settings
    if not task.grid.is_free(target):
        return tuple(int(c) for c in here), True, False, s.collision_reward
    there = tuple(int(c) for c in target)
    if there == task.goal:
        return there, False, True, s.goal_reward
    goal = np.asarray(task.goal, dtype=float)
    d_c = float(np.sqrt(np.sum((here - goal) ** 2)))
    d_n = float(np.sqrt(np.sum((target - goal) ** 2)))
    return there, False, False, (0.0 if d_c == 0 else s.rho * (d_c - d_n) / d_c)


def start_at(env: QuadnavEnv, index) -> tuple:
    """Reset ``env`` with the robot at voxel ``index`` (through the public options)."""
    point = env.task.grid.index_to_point(index)
    return env.reset(seed=0, options={"start": tuple(point), "goal": env.task.world.goal})


def test_paper_observation_is_navigation_task_observe_at_every_voxel() -> None:
    env = QuadnavEnv()
    env.reset(seed=0)
    task = env.task
    for index in free_voxels(task)[::7]:
        obs, _ = start_at(env, index)
        np.testing.assert_array_equal(obs, env.task.observe(index))
        assert env.observation_space.contains(obs)


def test_egocentric_observation_by_hand() -> None:
    env = QuadnavEnv(observation="egocentric")
    obs, _ = env.reset(seed=0)
    # Start (2, 2, 2) on the 20×16×8 grid, goal (16, 8, 6), range 20.
    rays = [18, 3, 1, 3, 6, 3, 1, 1, 3, 3, 1, 1, 3, 3]
    expected = [2 / 19, 2 / 15, 2 / 7, *[r / 21 for r in rays], 14 / 19, 6 / 15, 4 / 7]
    np.testing.assert_allclose(obs, np.array(expected, dtype=np.float32), rtol=1e-6)
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("collision", ["end", "stay"])
def test_every_env_step_follows_the_written_rules(collision: str) -> None:
    env = QuadnavEnv(collision=collision)
    env.reset(seed=0)
    task = env.task
    for index in free_voxels(task)[::13]:
        for action in range(27):
            start_at(env, index)
            obs, reward, terminated, truncated, info = env.step(action)
            there, collided, reached, expected = reference_step(env.task, index, action)
            assert tuple(obs[:3].astype(int)) == there
            assert (info["collided"], info["is_success"]) == (collided, reached)
            assert terminated == (reached or (collided and collision == "end"))
            assert not truncated
            assert reward == pytest.approx(expected, abs=1e-12)


def test_the_table_holds_the_written_rules_for_every_free_voxel_and_action() -> None:
    task = NavigationTask.from_world(paper_world())
    table = task.table
    table.fill_all()
    for index in free_voxels(task):
        v = table.flat(index)
        for a in range(27):
            there, collided, reached, reward = reference_step(task, index, a)
            assert table.index(int(table.next[v, a])) == there
            assert (table.collided[v, a], table.reached[v, a]) == (collided, reached)
            assert table.terminal[v, a] == (reached or collided)
            assert table.reward[v, a] == pytest.approx(reward, abs=1e-12)
            assert task.step(index, a).reward == table.reward[v, a]


def test_following_the_astar_path_reaches_the_goal_with_the_goal_reward() -> None:
    env = QuadnavEnv()
    env.reset(seed=0)
    task = env.task
    path = astar(task.grid, task.start, task.goal).voxel_path
    total, expected = 0.0, 100.0
    for here, there in itertools.pairwise(path):
        offset = tuple(int(c) for c in np.asarray(there) - np.asarray(here))
        obs, reward, terminated, truncated, info = env.step(ACTION_OF_OFFSET[offset])
        total += float(reward)
        if tuple(there) != task.goal:
            expected += reference_step(task, here, ACTION_OF_OFFSET[offset])[3]
        assert not truncated and info["collided"] is False
    assert terminated and info["is_success"] and float(reward) == 100.0
    assert total == pytest.approx(expected, abs=1e-9)
    assert tuple(obs[:3].astype(int)) == task.goal
    np.testing.assert_array_equal(env.path, np.asarray(path))


def test_collision_ends_the_standard_episode() -> None:
    env = QuadnavEnv()
    obs0, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(26)  # (+1, +1, +1) into the first pillar
    assert (reward, terminated, truncated, info["collided"]) == (-100.0, True, False, True)
    np.testing.assert_array_equal(obs, obs0)
    env.reset(seed=0)
    face = ACTION_OF_OFFSET[(1, 1, 0)]  # unsensed; once it has collided it is known
    assert env.step(face)[4]["action_mask"][face] == 0


def test_persistent_collision_stays_and_masks_the_action_until_the_robot_moves() -> None:
    env = QuadnavEnv(collision="stay")
    obs0, info0 = env.reset(seed=0)
    # (+1, +1, 0) is a face diagonal: no ray sees it, so only the collision reveals it.
    face = ACTION_OF_OFFSET[(1, 1, 0)]
    assert info0["action_mask"][face] == 1
    obs, reward, terminated, _, info = env.step(face)
    assert (reward, terminated, info["collided"]) == (-100.0, False, True)
    np.testing.assert_array_equal(obs, obs0)
    assert info["action_mask"][face] == 0
    expected = info0["action_mask"].copy()
    expected[face] = 0
    np.testing.assert_array_equal(info["action_mask"], expected)
    _, _, _, _, info = env.step(NULL_ACTION)  # not a move: the mask is kept
    assert info["action_mask"][face] == 0
    _, _, _, _, info = env.step(ACTION_OF_OFFSET[(0, -1, 0)])
    assert env.voxel == (2, 1, 2)
    assert env.task.step((2, 1, 2), face).collided is False
    assert info["action_mask"][face] == 1


def test_sensed_mask_is_exactly_the_rays_that_read_one_and_is_sound() -> None:
    env = QuadnavEnv()
    env.reset(seed=0)
    task = env.task
    for index in free_voxels(task)[::5]:
        _, info = start_at(env, index)
        mask = info["action_mask"]
        np.testing.assert_array_equal(env.action_masks(), mask.astype(bool))
        readings = env.task.sensor.read(index)
        for a, offset in enumerate(ACTIONS):
            rays = np.flatnonzero(np.all(RAY_DIRECTIONS == offset, axis=1))
            known_blocked = rays.size == 1 and readings[rays[0]] == 1
            assert mask[a] == (0 if known_blocked else 1)
            if mask[a] == 0:
                assert reference_step(env.task, index, a)[1]


def test_truncation_at_max_steps() -> None:
    env = QuadnavEnv(max_steps=5)
    env.reset(seed=0)
    flags = [env.step(NULL_ACTION)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]


def test_default_step_limit_is_the_papers_500() -> None:
    env = QuadnavEnv(collision="stay")
    env.reset(seed=0)
    truncated, steps = False, 0
    while not truncated:
        truncated = env.step(NULL_ACTION)[3]
        steps += 1
    assert steps == 500


def test_without_the_null_action_the_space_has_26_moves_in_order() -> None:
    env = QuadnavEnv(include_null_action=False)
    assert env.action_space == gymnasium.spaces.Discrete(26)
    env.reset(seed=0)
    moves = action_set(include_null=False)
    assert len(moves) == 26 and NULL_ACTION not in moves
    obs, *_ = env.step(21)  # the 22nd move, (+1, 0, 0) once 13 is removed
    assert tuple(ACTIONS[moves[21]]) == (1, 0, 0)
    assert obs[:3].tolist() == [3.0, 2.0, 2.0]
    with pytest.raises(EnvArgumentError, match=r"0\.\.25"):
        env.step(26)


def test_returned_observations_do_not_alias_the_env_state() -> None:
    env = QuadnavEnv()
    obs, info = env.reset(seed=0)
    obs[:] = -1
    info["action_mask"][:] = 7
    obs2, info2 = env.reset(seed=0)
    assert obs2[0] == 2.0 and set(info2["action_mask"].tolist()) <= {0, 1}


def test_bad_arguments_name_the_value() -> None:
    with pytest.raises(EnvArgumentError, match="observation"):
        QuadnavEnv(observation="pixels")
    with pytest.raises(EnvArgumentError, match="collision"):
        QuadnavEnv(collision="bounce")
    with pytest.raises(EnvArgumentError, match="size"):
        QuadnavEnv("random", size="huge")
    with pytest.raises(EnvArgumentError, match="max_steps"):
        QuadnavEnv(max_steps=0)
    with pytest.raises(EnvArgumentError, match="render_mode"):
        QuadnavEnv(render_mode="human")
    with pytest.raises(gymnasium.error.ResetNeeded):
        QuadnavEnv("random").step(0)
    with pytest.raises(EnvArgumentError, match="reset option"):
        QuadnavEnv().reset(options={"begin": (0, 0, 0)})
    for bad in ((0, 0), "abc", (1, "x", 2), (0, float("nan"), 1)):
        with pytest.raises(EnvArgumentError, match="3 finite numbers"):
            QuadnavEnv().reset(options={"start": bad})
    with pytest.raises(EnvArgumentError, match="unknown env argument"):
        QuadnavEnv(rhoo=3)
    env = QuadnavEnv()
    env.reset(seed=0)
    for bad in (3.7, "22", True, np.float64(2.0), None, np.array([1, 2])):
        with pytest.raises(EnvArgumentError, match="action must be an integer"):
            env.step(bad)
    assert env.step(np.int64(22))[0][:3].tolist() == [3.0, 2.0, 2.0]
    assert env.step(np.array(22))[0][:3].tolist() == [4.0, 2.0, 2.0]


def test_a_finished_episode_refuses_steps_until_reset() -> None:
    env = QuadnavEnv()
    env.reset(seed=0)
    assert env.step(26)[2]  # collides: the standard episode ends
    with pytest.raises(EnvArgumentError, match="reset"):
        env.step(22)
    obs, _ = env.reset()
    assert obs[:3].tolist() == [2.0, 2.0, 2.0]


def test_reset_options_choose_start_goal_and_world() -> None:
    env = QuadnavEnv()
    grid = env.task.grid
    start, goal = grid.index_to_point((4, 2, 2)), grid.index_to_point((3, 2, 2))
    obs, _ = env.reset(seed=0, options={"start": start, "goal": goal})
    assert obs[:3].tolist() == [4.0, 2.0, 2.0] and obs[17:].tolist() == [3.0, 2.0, 2.0]
    obs, _ = env.reset()  # options hold for one episode: the world's own start is back
    assert obs[:3].tolist() == [2.0, 2.0, 2.0] and obs[17:].tolist() == [16.0, 8.0, 6.0]
    tiny = World(bounds=(0, 5, 0, 4, 0, 2), blocks=(), start=(0.1, 0.1, 0.1),
                 goal=(4.9, 3.9, 1.9))
    obs, _ = env.reset(options={"world": tiny})
    assert obs[:3].tolist() == [0.0, 0.0, 0.0] and env.task.world is tiny
    other = World(bounds=(0, 2, 0, 1, 0, 1), blocks=(), start=(0.1, 0.1, 0.1),
                  goal=(1.9, 0.9, 0.9))
    with pytest.raises(EnvArgumentError, match="paper observation"):
        env.reset(options={"world": other})
    ego = QuadnavEnv(observation="egocentric")
    obs, _ = ego.reset(options={"world": other})
    assert ego.observation_space.contains(obs)


def test_world_from_a_file_and_from_a_world_object(tmp_path) -> None:
    world = World(bounds=(0, 2, 0, 1, 0, 1), blocks=(Block((0.75, 1.25, 0, 0.5, 0, 1)),),
                  start=(0.1, 0.9, 0.5), goal=(1.9, 0.1, 0.5))
    path = tmp_path / "tiny.json"
    world.to_file(path)
    for arg in (world, path, str(path)):
        env = QuadnavEnv(arg)
        obs, _ = env.reset(seed=0)
        assert env.observation_space.shape == (20,)
        assert env.observation_space.high[:3].tolist() == [7.0, 3.0, 3.0]
        assert env.task.grid.shape == (8, 4, 4) and obs[:3].tolist() == [0.0, 3.0, 2.0]


def rollout(env: gymnasium.Env, seed: int, steps: int) -> list[tuple]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    record: list[tuple] = [(obs.tobytes(),)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        record.append((obs.tobytes(), float(reward), terminated, truncated,
                       info["action_mask"].tobytes()))
        if terminated or truncated:
            obs, _ = env.reset()
            record.append((obs.tobytes(),))
    return record


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_two_envs_with_one_seed_give_identical_rollouts(env_id: str) -> None:
    # 150 steps: on the random ids (a fresh world per episode) they span several resets.
    first = rollout(gymnasium.make(env_id), seed=11, steps=150)
    second = rollout(gymnasium.make(env_id), seed=11, steps=150)
    assert first == second
    assert rollout(gymnasium.make(env_id), seed=12, steps=150) != first


def test_random_worlds_come_from_the_reset_seed() -> None:
    env = QuadnavEnv("random")
    env.reset(seed=5)
    world_5 = env.task.world
    env.reset()
    assert env.task.world != world_5  # a fresh world every episode
    env.reset(seed=5)
    assert env.task.world == world_5
    env.reset(seed=6)
    assert env.task.world != world_5
    assert paper_world().bounds == world_5.bounds


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), kind=st.sampled_from(["paper", "egocentric"]))
def test_random_world_observations_stay_in_the_space(seed: int, kind: str) -> None:
    env = QuadnavEnv("random", observation=kind, collision="stay", max_steps=60)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    truncated = terminated = False
    while not (truncated or terminated):
        assert env.observation_space.contains(obs)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        # ρ(Dc − Dn)/Dc lies in [−ρ√3, ρ]: Dc ≥ 1 and a move changes the distance by ≤ √3.
        assert -100.0 * np.sqrt(3.0) <= float(reward) <= 100.0
        assert info["action_mask"].dtype == np.int8
    assert env.observation_space.contains(obs)
