"""Robots in many different worlds, stepped in one numba call, with belief-map observations.

:class:`MultiWorldVectorEnv` holds ``num_envs`` robots, each in a world drawn from
a :class:`~quadnav.envs.pool.WorldPool` (thousands of worlds of every family and
size); a robot whose episode ends is put at once into a freshly drawn world
(same-step autoreset). :class:`MultiWorldEnv` is one such robot as a plain
``gymnasium.Env`` with the same observation, rules and random draws: robot ``i``
of a vector env reset with ``seed`` is the single env reset with ``seed + i``.

The observation (:mod:`quadnav.envs.belief`) is what the robot's 14 rays have
shown it: a 7 × 7 × 5 egocentric window of its belief map and visit counts, the
rays, the goal's direction and distance. It never contains the true map.
"""

from __future__ import annotations

import os
import sys
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadnav.envs import belief
from quadnav.envs.belief import NUM_ACTIONS, OBS_SIZE, BatchState
from quadnav.envs.pool import WorldPool, generate_worlds
from quadnav.envs.tables import EnvArgumentError
from quadnav.navigation import PAPER_RHO
from quadnav.sensing import PAPER_RAY_RANGE

__all__ = ["COLLISIONS", "MultiWorldEnv", "MultiWorldVectorEnv", "PoolArg", "make_pool"]

COLLISIONS: tuple[str, ...] = ("end", "stay")
"""What a collision does: end the episode, or keep the robot in place."""
PoolArg = WorldPool | str | os.PathLike[str] | None
"""A :class:`WorldPool`, the path of a saved pool (``.npz``), or None for a generated one."""


_PARALLEL_FROM = 64
"""Robots from which a step runs on all cores."""


def make_pool(pool: PoolArg, pool_size: int, pool_seed: int) -> WorldPool:
    """The pool named by ``pool``: itself, loaded from a file, or ``pool_size`` generated
    worlds (all families and sizes) from ``pool_seed``."""
    if isinstance(pool, WorldPool):
        return pool
    if pool is not None:
        return WorldPool.load(pool)
    if not (isinstance(pool_size, int) and pool_size >= 1):
        raise EnvArgumentError(f"pool_size must be an integer >= 1, got {pool_size!r}")
    return WorldPool.from_worlds(generate_worlds(pool_size, seed=pool_seed))


def _observation_space() -> spaces.Box:
    low = np.full(OBS_SIZE, -1.0, dtype=np.float32)
    high = np.ones(OBS_SIZE, dtype=np.float32)
    return spaces.Box(low=low, high=high, dtype=np.float32)


class _Robots:
    """The state of ``n`` robots over one pool, and the kernel calls on it."""

    def __init__(self, pool: WorldPool, n: int, collision: str, max_steps: int,
                 ray_range: int, rho: float) -> None:
        if collision not in COLLISIONS:
            raise EnvArgumentError(
                f"collision must be one of {list(COLLISIONS)}, got {collision!r}")
        if isinstance(max_steps, bool) or not (isinstance(max_steps, int) and max_steps >= 1):
            raise EnvArgumentError(f"max_steps must be an integer >= 1, got {max_steps!r}")
        if not (isinstance(ray_range, int) and 1 <= ray_range <= 255):
            raise EnvArgumentError(f"ray_range must be an integer in 1..255, got {ray_range!r}")
        self.pool = pool
        self.n = n
        self.stay = collision == "stay"
        self.max_steps, self.ray_range, self.rho = max_steps, ray_range, float(rho)
        self.state = BatchState(
            world=np.zeros(n, np.int64), pos=np.zeros((n, 3), np.int64),
            goal=np.zeros((n, 3), np.int64), steps=np.zeros(n, np.int64),
            belief=np.zeros((n, pool.max_voxels), np.uint8),
            blocks=np.zeros((n, 3 * pool.max_blocks), np.uint8),
            rays=np.zeros((n, 14), np.int64),
        )
        self.obs = np.zeros((n, OBS_SIZE), np.float32)
        self.mask = np.ones((n, NUM_ACTIONS), np.int8)
        self.reward = np.zeros(n, np.float64)
        self.collided = np.zeros(n, bool)
        self.reached = np.zeros(n, bool)
        self.truncated = np.zeros(n, bool)

    def reset(self, e: int, rng: np.random.Generator, options: dict[str, Any] | None) -> None:
        """Draw robot ``e``'s world from ``rng`` (or take ``options``) and reset it."""
        a = self.pool.arrays
        opts = dict(options or {})
        unknown = set(opts) - {"world", "start", "goal"}
        if unknown:
            raise EnvArgumentError(
                f"reset options must be among ['goal', 'start', 'world'], got {sorted(unknown)}"
            )
        w = (int(rng.integers(len(self.pool))) if opts.get("world") is None
             else self._world_index(opts["world"], e))
        start = self._voxel(opts.get("start"), a.start[w], w, e, "start")
        goal = self._voxel(opts.get("goal"), a.goal[w], w, e, "goal")
        belief.reset_one(a, self.state, e, w, start, goal, self.ray_range, self.obs[e],
                         self.mask[e])

    def _world_index(self, given: Any, e: int) -> int:
        # A pool index, or one per robot (robot e takes entry e modulo their number).
        last = len(self.pool) - 1
        index = np.asarray(given)
        if index.size == 0 or index.dtype.kind not in "iu":
            raise EnvArgumentError(
                f"world must be a pool index in 0..{last} (or one per robot), got {given!r}; "
                "to run other worlds, build the pool from them: "
                "WorldPool.from_worlds([World.from_file(...), ...])")
        w = int(index.reshape(-1)[e % index.size])
        if not 0 <= w <= last:
            raise EnvArgumentError(f"world must be in 0..{last}, got {w}")
        return w

    def _voxel(self, given: Any, default: np.ndarray, w: int, e: int, what: str) -> np.ndarray:
        if given is None:
            return default
        v = np.asarray(given, dtype=np.int64)
        v = v.reshape(-1, 3)[e % len(v.reshape(-1, 3))] if v.size % 3 == 0 and v.size else v
        occ = self.pool.occupancy(w)
        if v.shape != (3,) or np.any(v < 0) or np.any(v >= occ.shape) or occ[tuple(v)]:
            raise EnvArgumentError(
                f"{what} must be a free voxel (i, j, k) of the grid {list(occ.shape)}, "
                f"got {np.asarray(given).tolist()}"
            )
        return v

    def step(self, actions: np.ndarray) -> None:
        a = np.asarray(actions)
        if a.shape != (self.n,) or a.dtype.kind not in "iu":
            raise EnvArgumentError(
                f"actions must be {self.n} integers, got shape {a.shape} of {a.dtype}")
        moves = a.astype(np.int64, copy=False)
        args = (self.pool.arrays, self.state, moves, self.rho, self.ray_range, self.stay,
                self.max_steps, self.obs, self.mask, self.reward, self.collided, self.reached,
                self.truncated)
        # The kernels check the actions before they step anything.
        if self.n >= _PARALLEL_FROM:
            bad = belief.step_batch(*args, belief.batch_chunks(self.n))
        else:
            bad = belief.step_batch_serial(*args)
        if bad >= 0:
            raise EnvArgumentError(
                f"actions must lie in 0..{NUM_ACTIONS - 1}, got {int(a[bad])} for robot {bad}")

    def terminated(self) -> np.ndarray:
        return self.reached | self.collided if not self.stay else self.reached.copy()


class MultiWorldEnv(gymnasium.Env[np.ndarray, np.int64]):
    """One robot in a world drawn from a pool at every reset; belief-map observation.

    Description
        The paper's move rule and 14-ray sensor (range 20) in a world drawn from
        ``pool`` with ``self.np_random``; the robot remembers what its rays have
        seen (see :mod:`quadnav.envs.belief`).

    Action Space
        ``Discrete(26)``: the moves of :data:`quadnav.envs.belief.MOVES` (no null move).

    Observation Space
        ``Box(-1, 1, (953,), float32)``: the belief window, visit counts, rays, goal
        features and the coarse window. ``info["action_mask"]`` (int8) is 0 for moves
        the belief knows are blocked; :meth:`action_masks` gives it as bool for
        MaskablePPO.

    Rewards
        The paper's: ``ρ·(Dc − Dn)/Dc`` per move, +100 on the goal, −100 on a collision.

    Episode End
        Termination on the goal, or a collision with ``collision="end"``; with
        ``"stay"`` the robot stays and the bumped voxel enters its belief.
        Truncation after ``max_steps``.

    Arguments
        ``pool`` (a :class:`WorldPool`, a saved pool, or None: ``pool_size``
        generated worlds from ``pool_seed``), ``collision``, ``max_steps``,
        ``ray_range``, ``rho``. Reset options: ``world`` (pool index), ``start``,
        ``goal`` (voxel indices).

    >>> from quadnav.worlds import paper_world
    >>> env = MultiWorldEnv(WorldPool.from_worlds([paper_world()]))
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.voxel, int(info["action_mask"].sum()) < 26
    ((953,), (2, 2, 2), True)
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, pool: PoolArg = None, *, pool_size: int = 1000, pool_seed: int = 0,
                 collision: str = "end", max_steps: int = 500,
                 ray_range: int = PAPER_RAY_RANGE, rho: float = PAPER_RHO) -> None:
        self.pool = make_pool(pool, pool_size, pool_seed)
        self._robots = _Robots(self.pool, 1, collision, max_steps, ray_range, rho)
        self.observation_space = _observation_space()
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        self._ready = False

    @property
    def voxel(self) -> tuple[int, int, int]:
        """The robot's voxel index."""
        p = self._robots.state.pos[0]
        return (int(p[0]), int(p[1]), int(p[2]))

    @property
    def world_index(self) -> int:
        """The pool index of the current episode's world."""
        return int(self._robots.state.world[0])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._robots.reset(0, self.np_random, options)
        self._ready = True
        return self._robots.obs[0].copy(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if not self._ready:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        r = self._robots
        r.step(np.array([int(action)], dtype=np.int64))
        terminated = bool(r.terminated()[0])
        truncated = bool(r.truncated[0])
        self._ready = not (terminated or truncated)
        return r.obs[0].copy(), float(r.reward[0]), terminated, truncated, self._info()

    def action_masks(self) -> np.ndarray:
        """Bool mask of the moves not known to be blocked (sb3-contrib's MaskablePPO)."""
        return self._robots.mask[0].astype(bool)

    def _info(self) -> dict[str, Any]:
        r = self._robots
        return {"action_mask": r.mask[0].copy(), "collided": bool(r.collided[0]),
                "is_success": bool(r.reached[0]), "world": self.world_index}


class _Recycled:
    """Arrays handed to the caller, taken back once the caller has let go of them.

    The caller may still hold the array handed out last; the one before it is taken
    back when no reference or view of it is left but this object's, with what was
    noted beside it when it was handed out.
    """

    def __init__(self) -> None:
        self._last: tuple[np.ndarray, Any] | None = None
        self._spare: tuple[np.ndarray, Any] | None = None

    def take(self) -> tuple[np.ndarray | None, Any]:
        """The array handed out before the last and its note, or ``(None, None)``."""
        spare, self._spare, self._last = self._spare, self._last, None
        if spare is None:
            return None, None
        array, note = spare
        del spare
        # Two references are left when the caller let go: ``array`` and the argument.
        return (array, note) if sys.getrefcount(array) == 2 else (None, None)

    def hand_out(self, array: np.ndarray, note: Any) -> None:
        """Record ``array`` (and ``note``) as handed out now."""
        self._last = (array, note)


class MultiWorldVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` robots over a pool of worlds, stepped by one parallel numba call.

    Each robot behaves as :class:`MultiWorldEnv` (robot ``i`` as the single env
    seeded ``seed + i``). Autoreset is same-step: a robot that terminated or
    truncated is put into a fresh world at once; its last observation is in
    ``info["final_obs"]`` (rows flagged by ``info["_final_obs"]``, zeros elsewhere).
    Every info key comes with its ``_key`` mask, as in Gymnasium's own vector envs.
    The observation array of each ``reset`` and ``step``, and ``info["final_obs"]``,
    are never written again while the caller holds them, or a view of them (what a
    copy would give, without the copy); an array the caller has let go of is reused.

    >>> from quadnav.worldgen import world_suite
    >>> from quadnav.worlds import paper_world
    >>> envs = MultiWorldVectorEnv(4, WorldPool.from_worlds([paper_world(), *world_suite(2)]))
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, envs.action_masks().shape
    ((4, 953), (4, 26))
    """

    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP,
    }

    def __init__(self, num_envs: int = 1, pool: PoolArg = None, *, pool_size: int = 1000,
                 pool_seed: int = 0, collision: str = "end", max_steps: int = 500,
                 ray_range: int = PAPER_RAY_RANGE, rho: float = PAPER_RHO,
                 max_episode_steps: int | None = None) -> None:
        # gymnasium.make_vec passes the id's step limit as max_episode_steps.
        max_steps = max_steps if max_episode_steps is None else max_episode_steps
        if isinstance(num_envs, bool) or not (isinstance(num_envs, int) and num_envs >= 1):
            raise EnvArgumentError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.pool = make_pool(pool, pool_size, pool_seed)
        self.num_envs = num_envs
        self._robots = _Robots(self.pool, num_envs, collision, max_steps, ray_range, rho)
        self.single_observation_space = _observation_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.single_action_space = spaces.Discrete(NUM_ACTIONS)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._all = np.ones(num_envs, dtype=bool)
        self._obs_arrays, self._final_arrays = _Recycled(), _Recycled()

    @property
    def state(self) -> BatchState:
        """The robots' worlds, voxels, goals, step counts and belief rows (read-only use)."""
        return self._robots.state

    @property
    def voxels(self) -> np.ndarray:
        """Each robot's voxel index, ``(num_envs, 3)`` int64 (a copy)."""
        return self._robots.state.pos.copy()

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        seeds = seed if isinstance(seed, list) else [
            None if seed is None else seed + i for i in range(self.num_envs)]
        if len(seeds) != self.num_envs:
            raise EnvArgumentError(f"reset needs {self.num_envs} seeds, got {len(seeds)}")
        super().reset(seed=seeds[0])
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        r = self._robots
        r.obs = self._fresh_obs()  # every row is written below; see step
        for e in range(self.num_envs):
            r.reset(e, self._rngs[e], options)
        none = np.zeros(self.num_envs, dtype=bool)
        return r.obs, self._info(none, none, None)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        r = self._robots
        # The kernel writes every robot's row into an array no caller holds, which is
        # returned as it is: the caller owns it, no later step or reset writes into it
        # while it is held (the same guarantee as a copy, without copying 3.8 KB a
        # robot every step).
        r.obs = self._fresh_obs()
        r.step(np.asarray(actions))
        terminated, truncated = r.terminated(), r.truncated.copy()
        done = np.flatnonzero(terminated | truncated)
        final_obs = None
        if done.size:
            final_obs = self._final_obs(done)
            size = len(self.pool)
            worlds = np.array([self._rngs[e].integers(size) for e in done], dtype=np.int64)
            belief.reset_batch(self.pool.arrays, r.state, done.astype(np.int64), worlds,
                               r.ray_range, r.obs, r.mask)
        return (r.obs, r.reward.copy(), terminated, truncated,
                self._info(r.collided.copy(), r.reached.copy(), final_obs,
                           terminated | truncated))

    def _fresh_obs(self) -> np.ndarray:
        """An observation array that no caller holds (:class:`_Recycled`). A new array of
        4,096 robots' rows is 15.6 MB of fresh pages, whose first writes cost the step
        about 10 % of its time."""
        out, _ = self._obs_arrays.take()
        if out is None:
            out = np.empty_like(self._robots.obs)
        self._obs_arrays.hand_out(out, None)
        return out

    def _final_obs(self, done: np.ndarray) -> np.ndarray:
        """``info["final_obs"]``: the rows ``done`` of this step's observations, zeros
        elsewhere, in an array that no caller holds (:class:`_Recycled`; then only its
        old rows are zeroed)."""
        out, rows = self._final_arrays.take()
        if out is None:
            out = np.zeros_like(self._robots.obs)
        else:
            out[rows] = 0
        out[done] = self._robots.obs[done]
        self._final_arrays.hand_out(out, done)
        return out

    def action_masks(self) -> np.ndarray:
        """``(num_envs, 26)`` bool: moves not known to be blocked (for MaskablePPO)."""
        return self._robots.mask.astype(bool)

    def _info(self, collided: np.ndarray, reached: np.ndarray, final_obs: np.ndarray | None,
              done: np.ndarray | None = None) -> dict[str, Any]:
        info: dict[str, Any] = {
            "action_mask": self._robots.mask.copy(), "_action_mask": self._all,
            "collided": collided, "_collided": self._all,
            "is_success": reached, "_is_success": self._all,
            "world": self._robots.state.world.copy(), "_world": self._all,
        }
        if final_obs is not None and done is not None:
            info["final_obs"] = final_obs  # zero rows where not done
            info["_final_obs"] = done
            info["final_info"] = {"is_success": reached & done, "_is_success": done,
                                  "collided": collided & done, "_collided": done}
            info["_final_info"] = done
        return info
