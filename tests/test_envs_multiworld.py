"""The multi-world env: batched equals single step for step, the paper's rule, autoreset
to fresh worlds, no true-map leak into the observation, Gymnasium and SB3 compliance."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils import seeding
from gymnasium.utils.env_checker import check_env

import quadnav.envs  # noqa: F401  (registers the ids)
from quadnav.envs.belief import FREE, MOVES, OBS_SIZE, OCCUPIED
from quadnav.envs.multiworld import MultiWorldEnv, MultiWorldVectorEnv
from quadnav.envs.pool import WorldPool, generate_worlds
from quadnav.envs.tables import EnvArgumentError
from quadnav.grid import VoxelGrid
from quadnav.worlds import paper_world


@pytest.fixture(scope="module")
def pool() -> WorldPool:
    return WorldPool.from_worlds([paper_world(), *generate_worlds(7, seed=11)])


def _masked_random(rng: np.random.Generator, mask: np.ndarray) -> np.ndarray:
    """One allowed move per row of ``mask`` (any move when none is allowed)."""
    scores = rng.random(mask.shape) + mask
    return np.argmax(scores, axis=-1).astype(np.int64)


def test_vector_env_equals_single_envs_step_for_step(pool: WorldPool) -> None:
    n, seed = 4, 3
    envs = MultiWorldVectorEnv(n, pool, max_steps=20)
    singles = [MultiWorldEnv(pool, max_steps=20) for _ in range(n)]
    obs, info = envs.reset(seed=seed)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=seed + i)
        np.testing.assert_array_equal(obs[i], o)
        np.testing.assert_array_equal(info["action_mask"][i], inf["action_mask"])
    rng = np.random.default_rng(0)
    episodes = 0
    for _ in range(300):
        actions = _masked_random(rng, envs.action_masks())
        obs, reward, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, inf = env.step(int(actions[i]))
            assert (r, te, tr) == (reward[i], terminated[i], truncated[i])
            if te or tr:
                episodes += 1
                np.testing.assert_array_equal(info["final_obs"][i], o)
                o, inf = env.reset()
            np.testing.assert_array_equal(obs[i], o)
            np.testing.assert_array_equal(info["action_mask"][i], inf["action_mask"])
            assert info["world"][i] == inf["world"]
    assert episodes >= 8


def test_parallel_chunks_equal_the_serial_kernel_and_returned_arrays_stay_the_callers(
        pool: WorldPool, monkeypatch: pytest.MonkeyPatch) -> None:
    import quadnav.envs.multiworld as multiworld

    n, seed = 96, 5
    parallel = MultiWorldVectorEnv(n, pool, max_steps=15)
    obs_p, _ = parallel.reset(seed=seed)
    monkeypatch.setattr(multiworld, "_PARALLEL_FROM", 10**9)
    serial = MultiWorldVectorEnv(n, pool, max_steps=15)
    obs_s, _ = serial.reset(seed=seed)
    held, held_copy = obs_p, obs_p.copy()
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(40):
        actions = _masked_random(rng, parallel.action_masks())
        monkeypatch.setattr(multiworld, "_PARALLEL_FROM", 64)
        obs_p, reward_p, te_p, tr_p, info_p = parallel.step(actions)
        monkeypatch.setattr(multiworld, "_PARALLEL_FROM", 10**9)
        obs_s, reward_s, te_s, tr_s, info_s = serial.step(actions)
        np.testing.assert_array_equal(obs_p, obs_s)
        np.testing.assert_array_equal(reward_p, reward_s)
        np.testing.assert_array_equal(te_p | tr_p, te_s | tr_s)
        done = te_p | tr_p
        if done.any():
            ends += int(done.sum())
            np.testing.assert_array_equal(info_p["final_obs"], info_s["final_obs"])
            assert not info_p["final_obs"][~done].any()
    assert ends >= n  # max_steps=15 truncates every robot at least twice
    # The first observation, held by the caller, was not written by any later step.
    np.testing.assert_array_equal(held, held_copy)
    parallel.reset(seed=seed + 1)
    np.testing.assert_array_equal(held, held_copy)


def test_an_observation_array_is_reused_only_once_the_caller_lets_go_of_it(
        pool: WorldPool) -> None:
    envs = MultiWorldVectorEnv(6, pool, collision="stay")
    rng = np.random.default_rng(3)
    obs, _ = envs.reset(seed=0)
    ids = []
    for _ in range(4):  # the caller keeps only the latest array: two buffers take turns
        obs, *_ = envs.step(_masked_random(rng, envs.action_masks()))
        ids.append(id(obs))
    assert ids[0] == ids[2] and ids[1] == ids[3] and ids[0] != ids[1]
    held, view = obs, obs[2]  # kept whole, or as a view of one row
    held_copy, view_copy = held.copy(), view.copy()
    del obs
    obs, *_ = envs.step(_masked_random(rng, envs.action_masks()))
    del held
    for _ in range(4):
        obs, *_ = envs.step(_masked_random(rng, envs.action_masks()))
        assert not np.shares_memory(obs, view)
    np.testing.assert_array_equal(view, view_copy)
    assert view_copy.shape == held_copy[2].shape


_RECORDED_STEPS = "076c6e79be1b5fec72dc739ddf55bfc1774ab0602faaea027c67a3606cb65490"
"""SHA-256 of the steps below, recorded when the kernels were rewritten for speed (the
rule of one move, counted ray marches, one call per run of robots): the bytes of
observations, rewards, flags, masks, worlds and final observations from before."""


def test_the_kernels_give_the_recorded_steps_byte_for_byte() -> None:
    # The other tests compare the env with itself (batched and single, parallel and
    # serial run the same kernels); this one holds every byte of 160 steps of 100
    # robots in both collision modes, autoresets included, to what they were. A change
    # meant to alter the observation must record the new hash here.
    import hashlib

    pool = WorldPool.from_worlds(generate_worlds(20, seed=3))
    digest = hashlib.sha256()
    for collision in ("stay", "end"):
        envs = MultiWorldVectorEnv(100, pool, collision=collision, max_steps=30)
        obs, _ = envs.reset(seed=0)
        digest.update(obs.tobytes())
        rng = np.random.default_rng(0)
        for _ in range(80):
            obs, reward, terminated, truncated, info = envs.step(rng.integers(26, size=100))
            for array in (obs, reward, terminated, truncated, info["action_mask"],
                          info["world"]):
                digest.update(np.ascontiguousarray(array).tobytes())
            if "final_obs" in info:
                digest.update(info["final_obs"].tobytes())
    assert digest.hexdigest() == _RECORDED_STEPS


def test_a_final_obs_array_the_caller_keeps_is_never_written_again(pool: WorldPool) -> None:
    envs = MultiWorldVectorEnv(12, pool, collision="end", max_steps=6)
    envs.reset(seed=1)
    rng = np.random.default_rng(2)
    kept, ids, ends = None, set(), 0
    for t in range(60):
        _, _, terminated, truncated, info = envs.step(_masked_random(rng, envs.action_masks()))
        done = terminated | truncated
        if done.any():
            ends += 1
            final = info["final_obs"]
            ids.add(id(final))
            assert not final[~done].any() and final[done].any()
            if kept is None and t > 10:
                kept, kept_copy = final, final.copy()
    assert ends > 20 and kept is not None
    np.testing.assert_array_equal(kept, kept_copy)
    assert len(ids) <= 4  # the arrays the caller let go of were reused


def test_moves_and_rewards_are_the_paper_rule() -> None:
    world = paper_world()
    env = MultiWorldEnv(WorldPool.from_worlds([world]), collision="stay")
    env.reset(seed=0)
    grid = VoxelGrid.from_world(world)
    goal = np.array(VoxelGrid.from_world(world).check_free_point(world.goal, "goal"))
    rng = np.random.default_rng(1)
    here = np.array(env.voxel)
    collisions = 0
    for _ in range(200):
        a = int(rng.integers(len(MOVES)))
        _, reward, terminated, _, info = env.step(a)
        target = here + MOVES[a]
        if not grid.is_free(target):
            assert info["collided"] and reward == -100.0 and env.voxel == tuple(here)
            collisions += 1
        elif tuple(target) == tuple(goal):
            assert terminated and reward == 100.0
            break
        else:
            dc, dn = np.linalg.norm(here - goal), np.linalg.norm(target - goal)
            assert reward == pytest.approx(100.0 * (dc - dn) / dc, abs=1e-12)
            here = target
            assert env.voxel == tuple(here)
    assert collisions > 0


def test_autoreset_draws_the_next_world_from_each_robots_generator(pool: WorldPool) -> None:
    envs = MultiWorldVectorEnv(2, pool, max_steps=3)
    envs.reset(seed=5)
    expected = [seeding.np_random(5 + i)[0] for i in range(2)]
    worlds = [[int(g.integers(len(pool)))] for g in expected]
    seen: list[list[int]] = [[int(w)] for w in envs.state.world]
    assert [s[0] for s in seen] == [w[0] for w in worlds]
    for _ in range(30):
        _, _, terminated, truncated, info = envs.step(np.zeros(2, dtype=np.int64))
        for i in np.flatnonzero(terminated | truncated):
            seen[i].append(int(info["world"][i]))
            worlds[i].append(int(expected[i].integers(len(pool))))
    assert seen == worlds
    assert len(set(seen[0])) > 2


def _belief_known(env: MultiWorldEnv) -> np.ndarray:
    row = env._robots.state.belief[0]
    occ = env.pool.occupancy(0)
    return (row[: occ.size] & 3).reshape(occ.shape) != 0


def test_no_true_map_leaks_into_the_observation() -> None:
    occ = np.zeros((24, 20, 8), dtype=bool)
    occ[8:10, 4:16, 0:6] = True
    start, goal = (2, 10, 2), (21, 10, 2)
    env = MultiWorldEnv(WorldPool.from_grids([occ], [start], [goal]), collision="stay")
    actions = [int(np.flatnonzero((MOVES == m).all(axis=1))[0])
               for m in [(1, 0, 0)] * 4 + [(0, 1, 0)] * 3 + [(0, 0, 1)] * 2]
    observations = [env.reset(seed=0)[0]]
    observations += [env.step(a)[0] for a in actions]
    unseen = ~_belief_known(env)
    assert unseen.sum() > 100
    # Fill every voxel the rays never crossed with obstacles (a different world).
    changed = occ | unseen
    changed[start], changed[goal] = False, False
    other = MultiWorldEnv(WorldPool.from_grids([changed], [start], [goal]), collision="stay")
    replay = [other.reset(seed=0)[0]] + [other.step(a)[0] for a in actions]
    for a, b in zip(observations, replay, strict=True):
        np.testing.assert_array_equal(a, b)
    # The control: changing one voxel the rays did see changes the observation.
    known_free = np.argwhere(_belief_known(env) & ~occ)
    seen_voxel = tuple(known_free[np.argmin(np.abs(known_free - np.array(start)).sum(axis=1)
                                            + 100 * (known_free == start).all(axis=1))])
    flipped = occ.copy()
    flipped[seen_voxel] = True
    control = MultiWorldEnv(WorldPool.from_grids([flipped], [start], [goal]), collision="stay")
    replay = [control.reset(seed=0)[0]] + [control.step(a)[0] for a in actions]
    assert any(not np.array_equal(a, b) for a, b in zip(observations, replay, strict=True))


def test_belief_marks_what_the_rays_cross() -> None:
    env = MultiWorldEnv(WorldPool.from_worlds([paper_world()]))
    env.reset(seed=0)
    row = env._robots.state.belief[0]
    occ = env.pool.occupancy(0)
    kind = (row[: occ.size] & 3).reshape(occ.shape)
    assert (kind[occ] != FREE).all() and (kind[~occ] != OCCUPIED).all()
    assert (kind == OCCUPIED).sum() > 0 and (kind == FREE).sum() > 20


def test_reset_options_choose_world_start_and_goal(pool: WorldPool) -> None:
    env = MultiWorldEnv(pool)
    env.reset(seed=0, options={"world": 0, "start": (3, 2, 2), "goal": (16, 8, 6)})
    assert env.world_index == 0 and env.voxel == (3, 2, 2)
    with pytest.raises(EnvArgumentError, match="start"):
        env.reset(options={"world": 0, "start": (-1, 0, 0)})
    with pytest.raises(EnvArgumentError, match="options"):
        env.reset(options={"speed": 1})
    # A file name or a float is not a pool index: one line that says how to run it.
    for bad in ("maze.json", 2.5, True, []):
        with pytest.raises(EnvArgumentError, match=r"pool index .* WorldPool.from_worlds"):
            env.reset(options={"world": bad})


def test_registered_ids_pass_check_env_and_make_vec() -> None:
    for env_id in ("quadnav/MultiWorld-v0", "quadnav/MultiWorldPersistent-v0"):
        env = gymnasium.make(env_id, pool_size=3)
        check_env(env.unwrapped, skip_render_check=True)
        assert env.spec is not None and env.spec.max_episode_steps == 500
        envs = gymnasium.make_vec(env_id, num_envs=3, pool_size=3)
        assert isinstance(envs, MultiWorldVectorEnv)
        obs, info = envs.reset(seed=0)
        assert obs.shape == (3, OBS_SIZE) and info["_action_mask"].all()


def test_sb3_adapter_trains_maskable_ppo_and_dqn(pool: WorldPool) -> None:
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import DQN

    from quadnav.envs.sb3 import SB3VecEnv

    venv = SB3VecEnv(MultiWorldVectorEnv(4, pool, max_steps=20))
    venv.seed(0)
    MaskablePPO("MlpPolicy", venv, n_steps=16, batch_size=32, seed=0, device="cpu").learn(64)
    DQN("MlpPolicy", venv, learning_starts=8, seed=0, device="cpu").learn(64)
    venv.reset()
    dones = np.zeros(4, dtype=bool)
    for _ in range(25):
        venv.step_async(np.zeros(4, dtype=np.int64))
        _, _, dones, infos = venv.step_wait()
        if dones.any():
            break
    assert dones.any() and "terminal_observation" in infos[int(np.flatnonzero(dones)[0])]


@pytest.mark.parametrize("num_envs", [3, 80])  # the serial and the parallel kernel
def test_an_action_out_of_range_is_refused_before_any_robot_moves(pool: WorldPool,
                                                                  num_envs: int) -> None:
    envs = MultiWorldVectorEnv(num_envs, pool)
    envs.reset(seed=0)
    before = (envs.voxels, envs.state.steps.copy(), envs.state.belief.copy())
    actions = np.zeros(num_envs, dtype=np.int64)
    actions[-1] = 26
    with pytest.raises(EnvArgumentError, match=f"0..25, got 26 for robot {num_envs - 1}"):
        envs.step(actions)
    np.testing.assert_array_equal(envs.voxels, before[0])
    np.testing.assert_array_equal(envs.state.steps, before[1])
    np.testing.assert_array_equal(envs.state.belief, before[2])
    actions[-1] = -1
    with pytest.raises(EnvArgumentError, match="got -1"):
        envs.step(actions)
    envs.step(np.zeros(num_envs, dtype=np.int64))  # still usable
    assert (envs.state.steps == 1).all()


def test_the_state_keeps_the_readings_the_observation_shows() -> None:
    # BatchState.rays (what the belief plan repairs from) holds the same 14 readings
    # as the observation's ray clearances, after resets and after steps.
    from quadnav.envs.multiworld import _Robots

    pool = WorldPool.from_worlds(generate_worlds(8, seed=3, sizes=("paper",)))
    robots = _Robots(pool, 8, "stay", 50, 20, 100.0)
    rng = np.random.default_rng(0)
    for e in range(8):
        robots.reset(e, rng, {"world": e})
    for _ in range(20):
        rays = robots.state.rays
        shown = np.where(rays == 0, 1.0, rays / 21.0).astype(np.float32)
        np.testing.assert_array_equal(shown, robots.obs[:, 490:504])
        assert (rays > 0).any()
        robots.step(rng.integers(26, size=8))
