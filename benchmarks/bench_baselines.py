"""SB3 baselines on the generalist's env, for a fixed wall time each, evaluated zero-shot.

    .venv/bin/python benchmarks/bench_baselines.py --minutes 5 --out runs/baselines

Each of DQN, PPO and MaskablePPO trains on ``SB3VecEnv(MultiWorldVectorEnv(...))``
over the same training pool as the generalist (``generate_worlds(1000, seed=0)``,
collision ends the episode, 500 steps) for ``--minutes`` of wall time, then flies
one greedy masked episode on each unseen evaluation world (seeds from 10**6 on),
collisions leaving the robot in place, as the generalist is evaluated. The settings
below are the ones that learn here (SB3's defaults reach 0 % on PaperMap-v0).

With ``--out DIR`` each trained model is saved as ``DIR/METHOD.zip`` (``-scaled`` and
``-fixes`` added for ``--reward-scale`` and ``--paper-map-fixes``), for the bench:
``quadnav bench --methods sb3:DIR/dqn.zip,sb3:DIR/ppo.zip ...`` rolls them out with the
belief observation they were trained on.

``--generalist DIR …`` evaluates generalist weights (a run folder, a weights file or
``default``) on the same worlds, with the full decision rule and the same budget,
e.g. a ``quadnav generalist train --minutes 4`` run for the same wall time.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from quadnav.agents.generalist.agent import evaluate_policy
from quadnav.envs.multiworld import MultiWorldVectorEnv
from quadnav.envs.pool import WorldPool, generate_worlds
from quadnav.envs.sb3 import SB3VecEnv
from quadnav.io import atomic_path, write_json

SETTINGS: dict[str, dict[str, Any]] = {
    # 64 robots x 128 steps per update; entropy bonus keeps it exploring.
    "ppo": {"n_steps": 128, "batch_size": 2048, "n_epochs": 4, "learning_rate": 3e-4,
            "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.01,
            "policy_kwargs": {"net_arch": [256, 256]}},
    "maskable-ppo": {"n_steps": 128, "batch_size": 2048, "n_epochs": 4, "learning_rate": 3e-4,
                     "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.01,
                     "policy_kwargs": {"net_arch": [256, 256]}},
    # A large replay buffer, a slow target and one gradient step per 64 transitions.
    "dqn": {"buffer_size": 200_000, "learning_starts": 10_000, "batch_size": 256,
            "learning_rate": 1e-4, "gamma": 0.99, "train_freq": 1, "gradient_steps": 1,
            "target_update_interval": 500, "exploration_fraction": 0.3,
            "exploration_final_eps": 0.05, "policy_kwargs": {"net_arch": [256, 256]}},
}
PAPER_MAP_FIXES: dict[str, dict[str, Any]] = {"dqn": {"n_steps": 10}}
"""With ``--paper-map-fixes``: what made DQN learn on PaperMap-v0 (n-step returns,
quadnav.agents.baselines), on top of the rewards scaled by ``--reward-scale``."""


def _scaled(venv: Any, scale: float) -> Any:
    """``venv`` with its rewards multiplied by ``scale`` (the ±100 terminal rewards
    otherwise dominate the value losses)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ScaledRewards(VecEnvWrapper):
        def reset(self) -> Any:
            return self.venv.reset()

        def step_wait(self) -> Any:
            obs, rewards, dones, infos = self.venv.step_wait()
            return obs, rewards * scale, dones, infos

    return ScaledRewards(venv)
NUM_ENVS = {"ppo": 64, "maskable-ppo": 64, "dqn": 64}


class _WallClock:
    """An SB3 callback that stops training after ``seconds``."""

    def __new__(cls, seconds: float) -> Any:
        from stable_baselines3.common.callbacks import BaseCallback

        class Stop(BaseCallback):
            def _on_training_start(self) -> None:
                self.begin = time.perf_counter()

            def _on_step(self) -> bool:
                return time.perf_counter() - self.begin < seconds

        return Stop()


def train_and_evaluate(method: str, pool: WorldPool, eval_pool: WorldPool, minutes: float,
                       seed: int, reward_scale: float = 1.0,
                       paper_map_fixes: bool = False, save: Path | None = None
                       ) -> dict[str, Any]:
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import DQN, PPO

    cls = {"ppo": PPO, "maskable-ppo": MaskablePPO, "dqn": DQN}[method]
    venv = SB3VecEnv(MultiWorldVectorEnv(NUM_ENVS[method], pool, collision="end"))
    venv.seed(seed)
    if reward_scale != 1.0:
        venv = _scaled(venv, reward_scale)
    settings = {**SETTINGS[method], **(PAPER_MAP_FIXES.get(method, {}) if paper_map_fixes
                                       else {})}
    model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **settings)
    begin = time.perf_counter()
    model.learn(total_timesteps=10**9, callback=_WallClock(60 * minutes))
    wall = time.perf_counter() - begin
    if save is not None:
        with atomic_path(save) as partial:  # a killed run leaves no half-written zip
            model.save(partial)

    def act(obs: np.ndarray, mask: np.ndarray) -> np.ndarray:
        if method == "maskable-ppo":
            actions, _ = model.predict(obs, deterministic=True, action_masks=mask != 0)
            return np.asarray(actions)
        import torch

        with torch.no_grad():
            t = torch.from_numpy(obs)
            if method == "dqn":
                q = model.q_net(t).numpy()
            else:
                dist = model.policy.get_distribution(t)
                q = dist.distribution.logits.numpy()
        q[mask == 0] = -np.inf
        return np.argmax(q, axis=1)

    result = evaluate_policy(act, eval_pool, max_steps=500)
    return {"method": method, "reward_scale": reward_scale, "paper_map_fixes": paper_map_fixes,
            "train_wall_s": round(wall, 1),
            "timesteps": int(model.num_timesteps), "strict_success": result.strict_success,
            "success": float(result.reached.mean()),
            "collisions_per_episode": float(result.collisions.mean())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--minutes", type=float, default=5.0)
    parser.add_argument("--methods", nargs="*", default=["dqn", "ppo", "maskable-ppo"],
                        choices=["dqn", "ppo", "maskable-ppo"])
    parser.add_argument("--eval-count", type=int, default=140)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None)
    parser.add_argument("--reward-scale", type=float, default=1.0,
                        help="multiply the env's rewards (0.01: the PaperMap baselines' scale)")
    parser.add_argument("--paper-map-fixes", action="store_true",
                        help="DQN with 10-step returns, as the PaperMap baseline")
    parser.add_argument("--generalist", nargs="+", default=[], metavar="WEIGHTS",
                        help="also evaluate these generalist weights (run folder, file or "
                             "default) on the same worlds")
    args = parser.parse_args()
    if not args.minutes > 0:
        parser.error(f"--minutes must be > 0, got {args.minutes}")
    if args.eval_count < 1:
        parser.error(f"--eval-count must be at least 1, got {args.eval_count}")
    if not args.methods and not args.generalist:
        parser.error("nothing to run: give --methods, --generalist or both")
    agents = []
    for weights in args.generalist:
        from quadnav.agents.generalist import load_generalist
        from quadnav.errors import QuadnavError

        try:
            agents.append((weights, load_generalist(weights)))
        except QuadnavError as error:
            parser.error(str(error))
    pool = WorldPool.from_worlds(generate_worlds(1000, seed=0))
    eval_pool = WorldPool.from_worlds(generate_worlds(args.eval_count, seed=10**6))
    rows = []
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    suffix = ("-scaled" if args.reward_scale != 1.0 else "") + (
        "-fixes" if args.paper_map_fixes else "")
    for method in args.methods:
        save = None if out is None else out / f"{method}{suffix}.zip"
        row = train_and_evaluate(method, pool, eval_pool, args.minutes, args.seed,
                                 args.reward_scale, args.paper_map_fixes, save)
        print(json.dumps(row), flush=True)
        rows.append(row)
    for weights, agent in agents:
        result = agent.evaluate(eval_pool, max_steps=500)
        row = {"method": "generalist", "weights": weights,
               "strict_success": result.strict_success,
               "success": float(result.reached.mean()),
               "collisions_per_episode": float(result.collisions.mean())}
        print(json.dumps(row), flush=True)
        rows.append(row)
    if out is not None:
        write_json(out / "baselines.json", rows)


if __name__ == "__main__":
    main()
