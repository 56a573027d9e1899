"""The methods a benchmark compares, each a small adapter behind one interface.

A method is anything with a ``name``, a ``settings()`` string (recorded in each
row: the preset, the sensor...) and ``run(problem, seed) -> Episode``. Every
method gets the same :class:`Problem`: the world, its grid at the benchmark's
resolution and margin, the start and goal voxels, the full-map optimum and the
step budget; it returns what the robot did as an :class:`Episode`.

Built in (:data:`METHODS`; ``make_method("NAME[:OPTION]")``):

``astar``, ``dijkstra``
    Full knowledge of the map: the optimum, planned once. Every planner of
    :mod:`quadnav.planners.registry` that knows the map is a method by its name.
``dstar-lite``, ``dstar-lite-sphere``
    D* Lite with limited perception, sensing the learner's 14 rays (``OPTION``:
    the range R in voxels, default 20) or every voxel within R.
``paper-standard``, ``paper-persistent``
    The paper's protocol: the paper's learner trained on that world for its
    100-episode budget (seeded by the row's seed), then one greedy rollout.
    ``OPTION`` is the learner preset: by default ``original-code`` for the
    standard approach (the original's A* warm-up rows, without which it never
    reaches the goal; note that they come from an A* path on the full map) and
    ``paper`` for the persistent one. The rollout follows the approach's rule:
    standard ends at the first collision, persistent bans the action at that
    voxel and goes on; both stop when the policy loops (a null move or a
    revisited voxel: a deterministic policy would repeat it until the budget).
``sb3``
    A Stable-Baselines3 policy zip (``--agent PATH``, or ``sb3:PATH`` to run
    several side by side; DQN, PPO or sb3-contrib's
    MaskablePPO, told apart by the zip's policy class) rolled out
    deterministically in :class:`~quadnav.envs.QuadnavEnv` on that world with the
    observation it was trained on (``paper`` or ``egocentric``, read from its
    observation space) and ``collision="stay"``.
``sb3-ppo``, ``sb3-dqn``
    The paper's protocol with Stable-Baselines3: PPO or DQN with the settings of
    :mod:`quadnav.agents.baselines` trained on that world for ``OPTION`` env steps
    (default :data:`SB3_PER_WORLD_STEPS`, seeded by the row's seed), then one greedy
    rollout as for ``sb3``.
``generalist``
    The generalist agent of :mod:`quadnav.agents.generalist`
    (``load_generalist(PATH or --agent or "default")`` for ``generalist[:PATH]``),
    through :class:`AgentMethod`.

New agents plug in with :func:`register_method`; any object with
``run_episode(task, max_steps)`` returning an episode-like object
(``voxel_path``, ``steps``, ``collisions``, ``reached_goal``,
``decision_seconds``) becomes a method through :class:`AgentMethod`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadnav.bench.agents import AgentMethod, SB3Method, SB3PerWorldMethod, generalist_method
from quadnav.bench.problem import Episode, Method, Problem
from quadnav.bench.suites import BenchError
from quadnav.errors import NoPathError
from quadnav.grid import ACTIONS, action_set
from quadnav.planners import dstar_lite
from quadnav.planners.dstar_lite import warm_up as warm_up_dstar_lite
from quadnav.sensing import PAPER_RAY_RANGE

__all__ = [
    "DEFAULT_PRESETS",
    "METHODS",
    "SB3_PER_WORLD_STEPS",
    "AgentMethod",
    "DStarLiteMethod",
    "FullMapPlanner",
    "MethodFactory",
    "PaperLearnerMethod",
    "SB3Method",
    "SB3PerWorldMethod",
    "greedy_rollout",
    "make_method",
    "register_method",
]

Index = tuple[int, int, int]


def _stopped(problem: Problem) -> Episode:
    return Episode(np.array([problem.start], dtype=np.int64), 0, 0, False, 0.0, "no path")


# ---------------------------------------------------------------------- planners
@dataclass(frozen=True)
class FullMapPlanner:
    """A planner of :mod:`quadnav.planners.registry` that knows the whole map (A*,
    Dijkstra, ...): one search, then its path."""

    name: str

    def settings(self) -> str:
        return "full map"

    def run(self, problem: Problem, seed: int) -> Episode:
        from quadnav.planners.registry import PlanRequest, run_planner

        try:
            plan = run_planner(self.name, PlanRequest(problem.grid, problem.start, problem.goal))
        except NoPathError:
            return _stopped(problem)
        if plan.num_steps > problem.max_steps:
            return Episode(plan.voxel_path[:problem.max_steps + 1], problem.max_steps, 0, False,
                           plan.time_s, "budget")
        return Episode(plan.voxel_path, plan.num_steps, 0, True, plan.time_s)


@dataclass(frozen=True)
class DStarLiteMethod:
    """D* Lite navigating the unknown world with a limited sensor."""

    name: str
    sensor: str = "rays14"
    sensor_range: int = PAPER_RAY_RANGE

    def settings(self) -> str:
        return f"sensor={self.sensor} R={self.sensor_range}"

    def run(self, problem: Problem, seed: int) -> Episode:
        warm_up_dstar_lite()  # so that a worker's first row times planning, not kernel loading
        try:
            result = dstar_lite(problem.grid, problem.start, problem.goal, sensor=self.sensor,
                                sensor_range=self.sensor_range, max_steps=problem.max_steps)
        except NoPathError:
            # The robot proved the goal unreachable; the run's path is not returned.
            return _stopped(problem)
        return Episode(result.voxel_path, result.num_steps + result.collisions,
                       result.collisions, result.reached_goal, result.time_s,
                       "" if result.reached_goal else "budget")


# ---------------------------------------------------------------------- the paper's learner
def _includes_null(settings: Any) -> bool:
    navigation = getattr(settings, "navigation", settings)
    return bool(getattr(navigation, "include_null_action", True))


def greedy_rollout(learner: Any, max_steps: int) -> Episode:
    """One greedy rollout of a trained :class:`~quadnav.agents.QLearner` from the start.

    The path is :meth:`QLearner.greedy_path`'s (the learner owns the rule); the
    collisions along it are counted by replaying its choices: at each voxel the
    allowed actions ranked by value, every one ranked above the move taken hit
    an obstacle (the persistent approach banned it and tried the next; the
    standard approach stops at the first).
    """
    began = time.perf_counter()
    path = np.asarray(learner.greedy_path(max_steps), dtype=np.int64).reshape(-1, 3)
    deciding = time.perf_counter() - began
    task = learner.task
    grid = task.grid
    persistent = learner.settings.approach == "persistent"
    allowed = action_set(_includes_null(learner.settings))
    reached = tuple(int(v) for v in path[-1]) == tuple(task.goal)
    collisions = 0
    stopped_by_collision = False
    for i, here in enumerate(path[: len(path) if not reached else len(path) - 1]):
        q = learner.q_values(tuple(int(v) for v in here))
        ranked = allowed[np.lexsort((allowed, -q[allowed]))]  # argmax order, first on ties
        after = path[i + 1] if i + 1 < len(path) else None
        for action in ranked:
            target = here + ACTIONS[action]
            if grid.is_free(target):
                break  # the move taken (or, at the last voxel, the loop that ended it)
            collisions += 1
            if not persistent:
                stopped_by_collision = after is None
                break
        if collisions + i + 1 > max_steps:
            break
    steps = min(len(path) - 1 + collisions, max_steps)
    if reached:
        failure = ""
    elif stopped_by_collision:
        failure = "collision"
    elif steps >= max_steps:
        failure = "budget"
    else:
        failure = "loop"
    return Episode(path, steps, collisions, reached, deciding, failure)


DEFAULT_PRESETS = {"standard": "original-code", "persistent": "paper"}
"""The learner preset of each approach by default: those of the paper's results."""


@dataclass(frozen=True)
class PaperLearnerMethod:
    """The paper's learner: trained on the world for its episode budget, then one
    greedy rollout (the paper's protocol)."""

    name: str
    approach: str
    preset: str
    overrides: tuple[tuple[str, Any], ...] = ()
    """Learner settings changed on top of the preset, e.g. ``(("episodes", 20),)``."""

    def settings(self) -> str:
        return " ".join([f"preset={self.preset}", *(f"{k}={v}" for k, v in self.overrides)])

    def run(self, problem: Problem, seed: int) -> Episode:
        import torch

        from quadnav.agents import LearnerSettings, QLearner

        settings = LearnerSettings.preset(self.preset, **{
            "approach": self.approach, "resolution": problem.grid.resolution,
            "margin": problem.grid.margin, **dict(self.overrides)})
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # one row, one core: jobs and engine do not change results
        try:
            began = time.perf_counter()
            learner = QLearner(settings.make_task(problem.world), settings, seed=seed)
            learner.train()
            trained = time.perf_counter() - began
            episode = greedy_rollout(learner, problem.max_steps)
        finally:
            torch.set_num_threads(threads)
        return Episode(episode.voxel_path, episode.steps, episode.collisions,
                       episode.reached_goal, episode.decision_seconds, episode.failure,
                       trained)


# ---------------------------------------------------------------------- trained agents
MethodFactory = Callable[[str | None, str | None], Method]
"""``factory(option, agent_path) -> Method``: ``option`` is the text after ``NAME:``."""


def _no_option(name: str, option: str | None) -> None:
    if option is not None:
        raise BenchError(f"method {name!r} takes no option, got {name}:{option}")


def _planner(name: str) -> MethodFactory:
    def make(option: str | None, agent: str | None) -> Method:
        _no_option(name, option)
        return FullMapPlanner(name)
    return make


def _full_map_planners() -> list[str]:
    """Names of the registered planners that know the whole map."""
    from quadnav.planners.registry import PLANNERS

    return [p.name for p in PLANNERS.values() if p.knows_map]


def _dstar(sensor: str) -> MethodFactory:
    name = "dstar-lite" if sensor == "rays14" else f"dstar-lite-{sensor}"

    def make(option: str | None, agent: str | None) -> Method:
        if option is None:
            return DStarLiteMethod(name, sensor)
        if not option.isdigit() or not 1 <= int(option) <= 255:
            raise BenchError(f"method {name!r}: the option is the sensor range in voxels "
                             f"(1..255), got {option!r}")
        return DStarLiteMethod(f"{name}:{option}", sensor, int(option))
    return make


def _learner(approach: str) -> MethodFactory:
    def make(option: str | None, agent: str | None) -> Method:
        from quadnav.agents import PRESETS

        name = f"paper-{approach}"
        preset = DEFAULT_PRESETS[approach] if option is None else option
        if preset not in PRESETS:
            raise BenchError(f"method {name!r}: unknown learner preset {preset!r}; "
                             f"expected one of {list(PRESETS)}")
        return PaperLearnerMethod(name if option is None else f"{name}:{option}", approach,
                                  preset)
    return make


def _generalist(option: str | None, agent: str | None) -> Method:
    # generalist:PATH names its own weights, so that several can run side by side.
    method = generalist_method(option or agent)
    if option is not None:
        method.name = f"generalist:{option}"
    return method


def _sb3(option: str | None, agent: str | None) -> Method:
    path = option or agent
    if path is None:
        raise BenchError("method 'sb3' needs a model zip: --agent PATH or sb3:PATH")
    return SB3Method(path, name="sb3" if option is None else f"sb3:{option}")


SB3_PER_WORLD_STEPS = {"ppo": 60_000, "dqn": 120_000}
"""Default env steps of ``sb3-ppo`` / ``sb3-dqn`` on each world: where every seed's greedy
policy reached the paper map's goal (PPO) or two of three did (DQN), README."""


def _sb3_per_world(algo: str) -> MethodFactory:
    name = f"sb3-{algo}"

    def make(option: str | None, agent: str | None) -> Method:
        if option is None:
            return SB3PerWorldMethod(algo, SB3_PER_WORLD_STEPS[algo], name)
        if not option.isdigit() or int(option) < 1:
            raise BenchError(f"method {name!r}: the option is the env steps of training on "
                             f"each world (a positive integer), got {option!r}")
        return SB3PerWorldMethod(algo, int(option), f"{name}:{option}")
    return make


METHODS: dict[str, MethodFactory] = {
    **{name: _planner(name) for name in _full_map_planners()},
    "dstar-lite": _dstar("rays14"),
    "dstar-lite-sphere": _dstar("sphere"),
    "paper-standard": _learner("standard"),
    "paper-persistent": _learner("persistent"),
    "sb3": _sb3,
    "sb3-ppo": _sb3_per_world("ppo"),
    "sb3-dqn": _sb3_per_world("dqn"),
    "generalist": _generalist,
}
"""Method factories by name (see the module docstring)."""


def register_method(name: str, factory: MethodFactory, *, replace: bool = False) -> None:
    """Add a method: ``factory(option, agent_path)`` builds it for ``NAME[:OPTION]``."""
    if not name or ":" in name or "," in name:
        raise BenchError(f"a method name must be non-empty without ':' or ',', got {name!r}")
    if name in METHODS and not replace:
        raise BenchError(f"method {name!r} is already registered")
    METHODS[name] = factory


def make_method(spec: str, agent: str | None = None) -> Method:
    """The method ``NAME`` or ``NAME:OPTION`` names (``agent``: the ``--agent`` path)."""
    name, _, option = spec.strip().partition(":")
    if name not in METHODS and name in _full_map_planners():  # registered after this import
        METHODS[name] = _planner(name)
    if name not in METHODS:
        raise BenchError(f"unknown method {name!r}; expected one of {sorted(METHODS)}")
    return METHODS[name](option or None, agent)
