"""Trained agents as benchmark methods: Stable-Baselines3 policies and any object with
``run_episode(task, max_steps)`` (the generalist of :mod:`quadnav.agents.generalist`)."""

from __future__ import annotations

import importlib
import json
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadnav.bench.problem import Episode, Problem
from quadnav.bench.suites import BenchError
from quadnav.grid import ACTIONS

__all__ = ["AgentMethod", "SB3Method", "SB3PerWorldMethod", "generalist_method",
           "greedy_sb3_belief_episode", "greedy_sb3_episode"]


def _sb3_class(path: Path) -> Any:
    """The SB3 algorithm class of a saved model, from its policy class's module."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
        module = str(data["policy_class"]["__module__"])
    except (OSError, KeyError, TypeError, ValueError, zipfile.BadZipFile):
        raise BenchError(f"--agent {str(path)!r} is not a Stable-Baselines3 model zip") from None
    if "maskable" in module:
        try:
            from sb3_contrib import MaskablePPO
        except ImportError:
            raise BenchError(f"--agent {str(path)!r} is a MaskablePPO model: "
                             "pip install sb3-contrib") from None
        return MaskablePPO
    import stable_baselines3

    if ".dqn." in module:
        return stable_baselines3.DQN
    if ".common." in module:
        return stable_baselines3.PPO
    raise BenchError(f"--agent {str(path)!r}: unsupported policy module {module!r}; "
                     "expected DQN, PPO or MaskablePPO")


@dataclass
class SB3Method:
    """A Stable-Baselines3 policy rolled out in :class:`~quadnav.envs.QuadnavEnv` with the
    observation it was trained on, or in :class:`~quadnav.envs.multiworld.MultiWorldEnv` on the
    row's world for a policy trained on the belief observation (``quadnav/MultiWorld-v0``,
    ``benchmarks/bench_baselines.py``)."""

    path: str
    name: str = "sb3"
    _model: Any = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not Path(self.path).is_file():
            raise BenchError(f"method {self.name!r}: --agent file not found: {self.path!r}")
        _sb3_class(Path(self.path))  # fail at once on a file that is not a model

    def __getstate__(self) -> dict[str, Any]:
        return {"path": self.path, "name": self.name, "_model": None}

    def settings(self) -> str:
        return f"agent={Path(self.path).name}"

    def _load(self) -> Any:
        if self._model is None:
            self._model = _sb3_class(Path(self.path)).load(self.path, device="cpu")
        return self._model

    def run(self, problem: Problem, seed: int) -> Episode:
        import torch

        from quadnav.envs import QuadnavEnv
        from quadnav.envs.belief import OBS_SIZE

        model = self._load()
        space = model.observation_space
        threads = torch.get_num_threads()
        # One row, one core: two rows side by side (--jobs 2) with two torch threads each
        # took 6-13 ms a decision on 2 cores, waiting on each other's threads.
        torch.set_num_threads(1)
        try:
            if tuple(space.shape) == (OBS_SIZE,):  # trained on MultiWorld: belief observation
                return greedy_sb3_belief_episode(model, problem, seed)
            observation = "egocentric" if float(np.min(space.low)) < 0 else "paper"
            env = QuadnavEnv(problem.world, observation=observation, collision="stay",
                             include_null_action=int(model.action_space.n) == len(ACTIONS),
                             max_steps=problem.max_steps, resolution=problem.grid.resolution,
                             margin=problem.grid.margin)
            return greedy_sb3_episode(model, env, seed)
        finally:
            torch.set_num_threads(threads)


def _greedy_steps(model: Any, env: Any, obs: Any, masks: Callable[[], np.ndarray],
                  after_step: Callable[[dict[str, Any]], None] | None = None
                  ) -> tuple[int, int, bool, float]:
    """Deterministic moves of the SB3 ``model`` in ``env`` from ``obs`` (MaskablePPO acting
    on ``masks()``) until the episode ends: steps, collisions, goal reached, decision s."""
    masked = hasattr(model, "action_masks") or "Maskable" in type(model).__name__
    steps = collisions = 0
    deciding = 0.0
    reached = False
    while True:
        tic = time.perf_counter()
        kwargs = {"action_masks": masks()} if masked else {}
        action, _ = model.predict(obs, deterministic=True, **kwargs)
        deciding += time.perf_counter() - tic
        obs, _, terminated, truncated, info = env.step(int(action))
        steps += 1
        collisions += int(info["collided"])
        reached = bool(info["is_success"])
        if after_step is not None:
            after_step(info)
        if terminated or truncated:
            return steps, collisions, reached, deciding


def greedy_sb3_episode(model: Any, env: Any, seed: int, train_seconds: float = 0.0) -> Episode:
    """One deterministic episode of the SB3 ``model`` in ``env`` (a
    :class:`~quadnav.envs.QuadnavEnv`, possibly wrapped), MaskablePPO acting on the env's
    masks, until the episode terminates or truncates."""
    obs, _ = env.reset(seed=seed)
    steps, collisions, reached, deciding = _greedy_steps(model, env, obs,
                                                         env.unwrapped.action_masks)
    path = env.unwrapped.path
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(path[1:] != path[:-1], axis=1)  # collisions and null moves stay put
    return Episode(path[keep], steps, collisions, reached, deciding,
                   "" if reached else "budget", train_seconds)


def greedy_sb3_belief_episode(model: Any, problem: Problem, seed: int) -> Episode:
    """One deterministic episode of an SB3 ``model`` trained on the belief observation, in
    a :class:`~quadnav.envs.multiworld.MultiWorldEnv` over the problem's grid, start and
    goal alone (collisions keep the robot in place; MaskablePPO acting on its masks)."""
    from quadnav.envs.multiworld import MultiWorldEnv
    from quadnav.envs.pool import WorldPool

    grid = problem.grid
    pool = WorldPool.from_grids([grid.occupied], [problem.start], [problem.goal],
                                resolution=grid.resolution, margin=grid.margin)
    env = MultiWorldEnv(pool, collision="stay", max_steps=problem.max_steps)
    obs, _ = env.reset(seed=seed, options={"world": 0})
    path = [env.voxel]

    def moved(info: dict[str, Any]) -> None:
        if not info["collided"]:
            path.append(env.voxel)

    steps, collisions, reached, deciding = _greedy_steps(model, env, obs, env.action_masks,
                                                         moved)
    return Episode(np.array(path, dtype=np.int64), steps, collisions, reached, deciding,
                   "" if reached else "budget")


@dataclass(frozen=True)
class SB3PerWorldMethod:
    """A Stable-Baselines3 algorithm trained on each world, the paper's protocol: the
    settings of :mod:`quadnav.agents.baselines` (the ones that learn on the paper map),
    ``timesteps`` env steps in :class:`~quadnav.envs.QuadnavEnv` on that world (the
    paper's observation; a collision ends the episode), then one greedy rollout in
    which a collision leaves the robot in place (as for ``sb3``)."""

    algo: str
    timesteps: int
    name: str

    def settings(self) -> str:
        return f"algo={self.algo} timesteps={self.timesteps}"

    def run(self, problem: Problem, seed: int) -> Episode:
        import torch

        from quadnav.agents.baselines import default_settings, train_sb3_baseline, wrap_env
        from quadnav.envs import QuadnavEnv

        def make(collision: str = "end") -> Any:
            return QuadnavEnv(problem.world, observation="paper", collision=collision,
                              max_steps=problem.max_steps, resolution=problem.grid.resolution,
                              margin=problem.grid.margin)

        settings = default_settings(self.algo)
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # one row, one core: jobs and engine do not change results
        try:
            began = time.perf_counter()
            model = train_sb3_baseline(make, self.algo, self.timesteps, seed, settings=settings)
            trained = time.perf_counter() - began
            return greedy_sb3_episode(model, wrap_env(make("stay"), settings), seed, trained)
        finally:
            torch.set_num_threads(threads)

@dataclass
class AgentMethod:
    """Any agent with ``run_episode(task, max_steps) -> episode`` as a method.

    ``agent`` is the object itself, or ``loader`` builds it on first use (in
    the worker that runs the row, so that it need not be pickled).
    """

    name: str
    agent: Any = None
    loader: Callable[[], Any] | None = None
    description: str = ""

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if self.loader is not None:
            state["agent"] = None
        return state

    def settings(self) -> str:
        return self.description

    def run(self, problem: Problem, seed: int) -> Episode:
        if self.agent is None:
            if self.loader is None:
                raise BenchError(f"method {self.name!r} has neither an agent nor a loader")
            self.agent = self.loader()
        return Episode.from_agent(self.agent.run_episode(problem.task, problem.max_steps))


def generalist_method(agent: str | None = None) -> AgentMethod:
    """The generalist of issue 10 (``load_generalist(agent or "default")``) as a method."""
    try:
        module = importlib.import_module("quadnav.agents.generalist")
    except ImportError:
        module = None
    if not hasattr(module, "load_generalist"):
        raise BenchError("method 'generalist' needs quadnav.agents.generalist.load_generalist "
                         "(issue 10), which this quadnav does not have")
    source = agent or "default"
    if source != "default" and not Path(source).exists():
        raise BenchError(f"method 'generalist': --agent file not found: {source!r}")
    loader = _GeneralistLoader(source)
    # Loaded once here so that bad weights fail before any row; workers load their own.
    return AgentMethod("generalist", agent=loader(), loader=loader,
                       description=f"agent={Path(source).name}")


@dataclass(frozen=True)
class _GeneralistLoader:
    source: str

    def __call__(self) -> Any:
        return importlib.import_module("quadnav.agents.generalist").load_generalist(self.source)
