"""Stable-Baselines3 settings that learn on quadnav's fixed-map ids, and one function to train them.

SB3's defaults reach the goal of ``quadnav/PaperMap-v0`` in none of the runs
measured (README): the paper observation holds raw voxel indices and ray counts
(0–20), the rewards reach ±100 per step, and PPO's 2,048-step rollout of one env
gives few updates. The settings here change that and nothing in the env:

* every observation is mapped affinely from the env's exact ``Box`` bounds to
  [-1, 1] (Gymnasium's ``RescaleObservation``: no running statistics, so a model
  acts the same on any machine) and every reward is multiplied by 0.01
  (``TransformReward``; the goal is worth 1, a collision -1);
* several copies of the env step together (SB3's ``make_vec_env``, one
  ``DummyVecEnv``), each seeded ``seed + i``.

:func:`make_baseline_env` builds that vector env for training and
:func:`greedy_episode` flies the deterministic policy through the same wrappers.
The figures the settings reach, per seed, are in the README ("Baselines that learn
on the paper map") and ``benchmarks/bench_sb3_papermap.py`` regenerates them.

SB3 and sb3-contrib are optional (``pip install 'quadnav[sb3]'``); this module
imports them only inside its functions.

>>> PPOSettings().sb3_kwargs()["n_steps"], PPOSettings().n_envs
(128, 8)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from quadnav.errors import QuadnavError

if TYPE_CHECKING:
    from collections.abc import Callable

    import gymnasium
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv

    EnvSource = str | Callable[[], gymnasium.Env[Any, Any]]
    """A registered env id, or a function that makes the env."""

__all__ = [
    "ALGORITHMS",
    "BaselineEpisode",
    "BaselineError",
    "DQNSettings",
    "MaskablePPOSettings",
    "PPOSettings",
    "default_settings",
    "greedy_episode",
    "make_baseline_env",
    "train_sb3_baseline",
    "wrap_env",
]

Algorithm = Literal["ppo", "dqn", "maskable-ppo"]
ALGORITHMS: tuple[Algorithm, ...] = ("ppo", "dqn", "maskable-ppo")
"""The algorithms :func:`train_sb3_baseline` knows (MaskablePPO is sb3-contrib's)."""

_EXTRA = "pip install 'quadnav[sb3]'"
_ENV_FIELDS = ("n_envs", "rescale_observation", "reward_scale")


class BaselineError(QuadnavError):
    """A baseline asked for something that cannot run (unknown algorithm, SB3 missing)."""


def _sb3_field(default: Any, doc: str) -> Any:
    return field(default=default, metadata={"help": doc})


@dataclass(frozen=True)
class _EnvSide:
    """What the env's side of every baseline shares (see the module docstring)."""

    n_envs: int = _sb3_field(8, "env copies stepped together; 8 measured better than SB3's 1")
    rescale_observation: bool = _sb3_field(
        True, "map observations from the Box bounds to [-1, 1] (raw indices reach 20)")
    reward_scale: float = _sb3_field(
        0.01, "reward multiplier: the env's ±100 becomes ±1, the scale SB3's defaults expect")

    def sb3_kwargs(self) -> dict[str, Any]:
        """The algorithm's constructor keywords (every field but the env side's)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name not in _ENV_FIELDS}


@dataclass(frozen=True)
class PPOSettings(_EnvSide):
    """PPO's settings that learn on ``quadnav/PaperMap-v0``.

    SB3's defaults except where a field says otherwise. Values from a sweep on
    seeds 0–2 (README, "Baselines that learn on the paper map"): 8 envs × 128
    steps (a 1,024-step rollout, twice as many updates as SB3's 2,048) at
    ``learning_rate`` 1e-3 first reached the goal at 20k–25k steps on all three
    seeds (seed 1 lost it at 25k–30k and had it again from 35k), where 8 × 256 at
    3e-4 needed 50k–70k and 16 × 128 at 3e-4 missed one seed at 60k.
    """

    n_steps: int = _sb3_field(128, "steps per env per rollout (SB3: 2048 with 1 env)")
    batch_size: int = _sb3_field(256, "minibatch size (SB3: 64)")
    n_epochs: int = _sb3_field(10, "passes over each rollout (SB3: 10)")
    learning_rate: float = _sb3_field(1e-3, "Adam step size (SB3: 3e-4)")
    gamma: float = _sb3_field(0.99, "discount (SB3: 0.99)")
    gae_lambda: float = _sb3_field(0.95, "GAE lambda (SB3: 0.95)")
    ent_coef: float = _sb3_field(
        0.01, "entropy bonus (SB3: 0.0); keeps the policy exploring until it finds the goal")

    @classmethod
    def sb3_defaults(cls) -> PPOSettings:
        """SB3's own defaults (1 raw env), the settings the issue found at 0 % success."""
        return cls(n_envs=1, rescale_observation=False, reward_scale=1.0, n_steps=2048,
                   batch_size=64, learning_rate=3e-4, ent_coef=0.0)


@dataclass(frozen=True)
class MaskablePPOSettings(PPOSettings):
    """sb3-contrib's MaskablePPO with :class:`PPOSettings`' values; the masks are the
    env's ``action_masks()`` (moves known to collide), what ``PaperMapPersistent-v0`` needs."""


@dataclass(frozen=True)
class DQNSettings(_EnvSide):
    """DQN's settings (SB3's defaults except where a field says otherwise).

    What makes DQN learn here is ``n_steps`` = 10 (n-step returns, SB3 >= 2.7):
    with 1-step targets (SB3's default, and every other value below unchanged)
    the greedy policy settled into a loop of moves that neither collides nor
    reaches the goal, up to 300k steps. The rest: the target follows every 2,000
    steps instead of 10,000, ε falls over 30 % of training instead of 10 %, one
    gradient step per 8-env step, two hidden layers of 256.
    """

    learning_rate: float = _sb3_field(5e-4, "Adam step size (SB3: 1e-4)")
    buffer_size: int = _sb3_field(100_000, "replay buffer, transitions (SB3: 1,000,000)")
    learning_starts: int = _sb3_field(5_000, "random transitions before learning (SB3: 100)")
    batch_size: int = _sb3_field(128, "minibatch size (SB3: 32)")
    gamma: float = _sb3_field(0.99, "discount (SB3: 0.99)")
    train_freq: int = _sb3_field(1, "vector-env steps between updates (SB3: 4)")
    gradient_steps: int = _sb3_field(1, "gradient steps per update (SB3: 1)")
    n_steps: int = _sb3_field(
        10, "n-step return of each target (SB3: 1); the reward of a path reaches its start")
    target_update_interval: int = _sb3_field(2_000, "env steps between target copies (SB3: 10,000)")
    exploration_fraction: float = _sb3_field(0.3, "share of training over which ε falls (SB3: 0.1)")
    exploration_final_eps: float = _sb3_field(0.05, "ε's floor (SB3: 0.05)")
    policy_kwargs: dict[str, Any] = field(
        default_factory=lambda: {"net_arch": [256, 256]},
        metadata={"help": "Q-network: two hidden layers of 256 (SB3: 64, 64)"})

    @classmethod
    def sb3_defaults(cls) -> DQNSettings:
        """SB3's own defaults (1 raw env), the settings the issue found at 0 % success."""
        return cls(n_envs=1, rescale_observation=False, reward_scale=1.0, learning_rate=1e-4,
                   buffer_size=1_000_000, learning_starts=100, batch_size=32, train_freq=4,
                   n_steps=1, target_update_interval=10_000, exploration_fraction=0.1,
                   policy_kwargs={"net_arch": [64, 64]})


Settings = PPOSettings | DQNSettings


def default_settings(algo: str) -> Settings:
    """The shipped settings of ``algo`` (one of :data:`ALGORITHMS`)."""
    if algo == "ppo":
        return PPOSettings()
    if algo == "maskable-ppo":
        return MaskablePPOSettings()
    if algo == "dqn":
        return DQNSettings()
    raise BaselineError(f"algo must be one of {list(ALGORITHMS)}, got {algo!r}")


def wrap_env(env: gymnasium.Env[Any, Any], settings: _EnvSide) -> gymnasium.Env[Any, Any]:
    """``env`` as the baselines see it: observations rescaled to [-1, 1] from the
    observation space's bounds, rewards scaled (as ``settings`` say)."""
    from gymnasium.wrappers import RescaleObservation, TransformReward

    if settings.rescale_observation:
        env = RescaleObservation(env, np.float32(-1.0), np.float32(1.0))
    if settings.reward_scale != 1.0:
        scale = settings.reward_scale
        env = TransformReward(env, lambda r: scale * float(r))
    return env


def make_baseline_env(env_id: EnvSource, settings: _EnvSide, seed: int) -> VecEnv:
    """``settings.n_envs`` wrapped copies of ``env_id`` (a registered id, or a function
    that makes the env) in SB3's ``DummyVecEnv``, seeded ``seed``, ``seed + 1``, ...; an
    env id of the ``quadnav`` namespace is registered first."""
    _require_sb3()
    from stable_baselines3.common.env_util import make_vec_env

    import quadnav.envs  # noqa: F401  (registers the ids)

    return make_vec_env(env_id, n_envs=settings.n_envs, seed=seed,
                        wrapper_class=lambda env: wrap_env(env, settings))


def train_sb3_baseline(
    env_id: EnvSource,
    algo: str,
    total_timesteps: int,
    seed: int,
    *,
    settings: Settings | None = None,
    callback: BaseCallback | None = None,
) -> BaseAlgorithm:
    """Train SB3's ``algo`` on ``env_id`` for ``total_timesteps`` env steps with ``seed``.

    Parameters
    ----------
    env_id
        A registered Gymnasium id, e.g. ``"quadnav/PaperMap-v0"``, or a function that
        makes the env (``lambda: QuadnavEnv(world)``).
    algo
        ``"ppo"``, ``"dqn"`` or ``"maskable-ppo"`` (sb3-contrib).
    total_timesteps
        Env steps over all env copies.
    seed
        Seeds the model (torch, numpy, the action space) and the envs; one seed
        gives the same model on one machine.
    settings
        The algorithm's settings; ``None`` is :func:`default_settings` (``algo``).
    callback
        An SB3 callback passed to ``learn`` (evaluation, a wall-clock stop).

    Returns
    -------
    The trained model on CPU; act through :func:`greedy_episode` or wrap
    observations as :func:`make_baseline_env` does.

    Raises
    ------
    BaselineError
        ``algo`` is unknown, ``total_timesteps`` is not positive, or SB3 (or
        sb3-contrib, for MaskablePPO) is not installed.
    """
    if settings is None:
        settings = default_settings(algo)
    if algo not in ALGORITHMS:
        raise BaselineError(f"algo must be one of {list(ALGORITHMS)}, got {algo!r}")
    if isinstance(total_timesteps, bool) or not (
            isinstance(total_timesteps, int) and total_timesteps > 0):
        raise BaselineError(f"total_timesteps must be a positive integer, got {total_timesteps!r}")
    cls = _algorithm_class(algo)
    venv = make_baseline_env(env_id, settings, seed)
    model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **settings.sb3_kwargs())
    model.learn(total_timesteps=total_timesteps, callback=callback)
    return model


@dataclass(frozen=True)
class BaselineEpisode:
    """One greedy episode of a trained baseline from the env's own start."""

    reached: bool
    """The goal was reached (the env's ``info["is_success"]``)."""
    steps: int
    """Moves made until the episode ended (at most the id's 500)."""
    collisions: int
    """Moves that collided (at most 1 when a collision ends the episode)."""


def greedy_episode(model: BaseAlgorithm, env_id: str, settings: Settings | None = None,
                   *, seed: int = 0) -> BaselineEpisode:
    """Fly ``model``'s deterministic policy once on ``env_id`` through ``settings``' wrappers.

    On the fixed-map ids start, goal and moves are deterministic, so one episode
    is the policy's whole record there; MaskablePPO acts on the env's masks.
    """
    import gymnasium

    import quadnav.envs  # noqa: F401  (registers the ids)

    if settings is None:
        settings = PPOSettings()
    env = wrap_env(gymnasium.make(env_id), settings)
    masked = _is_maskable(model)
    obs, _ = env.reset(seed=seed)
    steps = collisions = 0
    while True:
        kwargs = {"action_masks": env.unwrapped.action_masks()} if masked else {}  # type: ignore[attr-defined]
        action, _ = model.predict(obs, deterministic=True, **kwargs)
        obs, _, terminated, truncated, info = env.step(int(action))
        steps += 1
        collisions += int(info["collided"])
        if terminated or truncated:
            env.close()
            return BaselineEpisode(bool(info["is_success"]), steps, collisions)


def _is_maskable(model: BaseAlgorithm) -> bool:
    return type(model).__name__ == "MaskablePPO"


def _require_sb3() -> None:
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as error:
        raise BaselineError(f"the SB3 baselines need stable-baselines3: {_EXTRA}") from error


def _algorithm_class(algo: str) -> type[BaseAlgorithm]:
    _require_sb3()
    from stable_baselines3 import DQN, PPO

    if algo == "ppo":
        return PPO
    if algo == "dqn":
        return DQN
    try:
        from sb3_contrib import MaskablePPO
    except ImportError as error:
        raise BaselineError(f"MaskablePPO needs sb3-contrib: {_EXTRA}") from error
    cls: type[BaseAlgorithm] = MaskablePPO
    return cls
