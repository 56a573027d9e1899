"""Training the generalist: the paper's warm-up idea at scale, DAgger-style.

The paper warmed its Q-network up with targets from A* on known maps and found it
"only possible ... with very limited number of maps" (paper §3.1). Here the
targets come from the full-map optimum of thousands of worlds: for the robot's
voxel ``s`` and each move ``a``, ``Q*(s, a) = −(c(a) + C(s'))`` with ``C`` the
optimal cost-to-go (:func:`quadnav.planners.cost_to_go`), shifted by ``C(s)`` so
the best move scores 0, and a large negative value for moves into obstacles
(:func:`quadnav.envs.belief.teacher_q`). The network never sees the map: it
regresses these targets from its belief-map observation.

The states come from the learner itself (DAgger, Ross et al. 2011): in round
``r`` each robot follows the teacher with probability ``β_r`` (1 at first, 0
after ``beta_rounds``), a random allowed move with probability ``epsilon``, and
the network's greedy masked move otherwise, so the data holds the states the
network's own mistakes lead to and the teacher's way back from them.

With ``fine_tune_rounds`` the teacher's rounds are followed by DQN fine-tuning on
the same batched env (:mod:`quadnav.agents.generalist.fine_tuning`); with
``init`` a run starts from trained weights (and may skip the teacher, ``rounds``
0), so the shipped agent can be fine-tuned as it is.

Resumable: the run is cut into segments of ``rounds_per_checkpoint`` rounds; a
segment starts from robots reset with a seed derived from ``(seed, segment)``,
so a checkpoint (network, optimiser, round) is all a run needs to continue, and a
resumed run ends with the same weights as an unbroken one.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from quadnav.agents.generalist import fine_tuning
from quadnav.agents.generalist.agent import choose
from quadnav.agents.generalist.fitting import EpisodeTally, explore, minibatch_passes
from quadnav.agents.generalist.network import GeneralistNet
from quadnav.agents.generalist.settings import WEIGHTS_FILE, GeneralistSettings, TrainingError
from quadnav.envs import belief
from quadnav.envs.belief import NUM_ACTIONS, OBS_SIZE
from quadnav.envs.multiworld import MultiWorldVectorEnv
from quadnav.envs.pool import WorldPool, generate_worlds
from quadnav.io import atomic_path, write_json

__all__ = ["WEIGHTS_FILE", "GeneralistSettings", "TrainingError", "build_pool", "load_weights",
           "train_generalist"]

CHECKPOINT_FILE = "checkpoint.pt"


def _beta(settings: GeneralistSettings, r: int) -> float:
    return max(0.0, 1.0 - r / settings.beta_rounds)


def build_pool(settings: GeneralistSettings) -> WorldPool:
    """The training pool: ``pool_size`` generated worlds with their teacher costs."""
    worlds = generate_worlds(settings.pool_size, seed=settings.seed,
                             families=settings.families or None, sizes=settings.sizes)
    return WorldPool.from_worlds(worlds, teacher=True)


def load_weights(path: str | Path) -> tuple[GeneralistNet, dict[str, Any]]:
    """A network and its training settings from a weights file (``weights_only=True``)."""
    doc = torch.load(Path(path), map_location="cpu", weights_only=True)
    if not isinstance(doc, dict) or "state_dict" not in doc:
        raise TrainingError(f"{path} is not a generalist weights file")
    settings = json.loads(doc["settings_json"])
    net = GeneralistNet(hidden=int(settings.get("hidden", 256)),
                        value_head="value.weight" in doc["state_dict"])
    net.load_state_dict(doc["state_dict"])
    return net, settings


def _initial_weights(settings: GeneralistSettings) -> dict[str, torch.Tensor]:
    """The network weights ``settings.init`` names (a run folder, a file, ``default``)."""
    from quadnav.agents.generalist import DEFAULT_WEIGHTS

    path = DEFAULT_WEIGHTS if settings.init == "default" else Path(settings.init)
    if path.is_dir():
        path = path / WEIGHTS_FILE
    if not path.is_file():
        raise TrainingError(f"init must be a generalist weights file, a run folder or "
                            f"'default', got {settings.init!r} (no file {path})")
    net, _ = load_weights(path)
    if net.hidden != settings.hidden:
        raise TrainingError(f"init {settings.init!r} has hidden={net.hidden}, the run "
                            f"hidden={settings.hidden}; pass --hidden {net.hidden}")
    return net.state_dict()


def _stage(settings: GeneralistSettings, r: int) -> str:
    """What round ``r`` does: ``teacher`` (DAgger), ``value`` (the value head) or ``td``."""
    if r < settings.rounds:
        return "teacher"
    return "value" if r < settings.rounds + settings.value_rounds else "td"


def _optimizer(net: GeneralistNet, settings: GeneralistSettings, stage: str
               ) -> torch.optim.Optimizer:
    if stage == "teacher":
        return torch.optim.Adam(net.parameters(), lr=settings.learning_rate)
    if stage == "value":
        assert net.value is not None
        return torch.optim.Adam(net.value.parameters(), lr=settings.learning_rate)
    return torch.optim.Adam(net.parameters(), lr=settings.fine_tune_learning_rate)


def _save_weights(path: Path, net: GeneralistNet, settings: GeneralistSettings,
                  extra: dict[str, Any]) -> None:
    doc = {"state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
           "settings_json": json.dumps({**settings.document(), **extra})}
    with atomic_path(path) as tmp:
        torch.save(doc, tmp)


def train_generalist(settings: GeneralistSettings, output_dir: str | Path, *,
                     progress: bool = False, pool: WorldPool | None = None,
                     stop_after_rounds: int | None = None,
                     log: Callable[[str], None] | None = None) -> Path:
    """Train (or resume) a generalist into ``output_dir``; returns the weights file.

    ``output_dir`` receives ``settings.json``, ``pool.npz`` (the training worlds),
    ``checkpoint.pt`` after every segment, ``progress.csv`` (one row per round),
    TensorBoard scalars under ``tb/`` and, at the end, ``generalist.pt``.
    ``stop_after_rounds`` stops early at a segment boundary (for tests of resume).
    """
    initial = _initial_weights(settings) if settings.init else None  # refuse before writing
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = settings.document()
    settings_path = out / "settings.json"
    if settings_path.exists():
        # Settings added since a run began take their defaults.
        previous = {**GeneralistSettings().document(), **json.loads(settings_path.read_text())}
        if previous != doc:
            raise TrainingError(f"{out} holds a run with other settings; choose another "
                                f"--output-dir or the same settings")
    else:
        write_json(settings_path, doc)
    torch.set_num_threads(settings.threads)
    # The env's kernels on one thread: on a busy machine numba's threads and torch's
    # spinning OpenMP threads starve each other (a round took 100x longer); stepping
    # the robots is a small share of a round anyway.
    import numba

    numba.set_num_threads(1)
    pool_path = out / "pool.npz"
    if pool is None:
        if pool_path.exists():
            pool = WorldPool.load(pool_path)
        else:
            pool = build_pool(settings)
            pool.save(pool_path)
    if not pool.has_teacher:
        raise TrainingError("the training pool needs teacher costs (teacher=True)")

    torch.manual_seed(settings.seed)
    net = GeneralistNet(settings.hidden, value_head=settings.fine_tune_rounds > 0)
    if initial is not None:
        net.load_state_dict(initial, strict=False)
    start_round = 0
    ckpt_path = out / CHECKPOINT_FILE
    ckpt = None
    if ckpt_path.exists():
        ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=True)
        net.load_state_dict(ckpt["net"])
        start_round = int(ckpt["round"])
    stage = _stage(settings, start_round)
    optimizer = _optimizer(net, settings, stage)
    if ckpt is not None and _stage(settings, start_round - 1) == stage:
        optimizer.load_state_dict(ckpt["optimizer"])

    from torch.utils.tensorboard import SummaryWriter

    writer = SummaryWriter(str(out / "tb"), purge_step=start_round)
    envs = MultiWorldVectorEnv(settings.num_envs, pool, collision="stay",
                               max_steps=settings.max_steps)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=settings.total_rounds, initial=start_round, unit="round",
                   desc="generalist")
    begin = time.perf_counter()
    progress_path = out / "progress.csv"
    if start_round == 0 or not progress_path.exists():
        progress_path.write_text("round,beta,loss,episodes,success,collisions_per_episode,"
                                 "samples_per_s,stage\n")
    else:
        # Drop rows past the checkpoint (written by a run killed mid-segment).
        lines = progress_path.read_text().splitlines()
        progress_path.write_text("\n".join(lines[: start_round + 1]) + "\n")
    done_rounds = start_round
    while done_rounds < settings.total_rounds:
        segment = done_rounds // settings.rounds_per_checkpoint
        seg_seed = int(np.random.SeedSequence([settings.seed, segment]).generate_state(1)[0])
        rng = np.random.default_rng(seg_seed)
        gen = torch.Generator().manual_seed(seg_seed)
        obs, info = envs.reset(seed=seg_seed)
        mask = info["action_mask"]
        seg_end = min((segment + 1) * settings.rounds_per_checkpoint, settings.total_rounds)
        for r in range(done_rounds, seg_end):
            if _stage(settings, r) != stage:
                stage = _stage(settings, r)
                optimizer = _optimizer(net, settings, stage)
            t0 = time.perf_counter()
            if stage == "teacher":
                beta = _beta(settings, r)
                obs, mask, stats = _collect(envs, net, settings, beta, rng, obs, mask)
                loss = _fit(net, optimizer, settings, stats.pop("data"), gen)
            else:
                beta = 0.0
                obs, mask, stats = fine_tuning.collect_transitions(envs, net, settings, rng,
                                                                   obs, mask)
                fit = fine_tuning.fit_value if stage == "value" else fine_tuning.fit_td
                loss = fit(net, optimizer, settings, stats.pop("data"), gen)
            rate = settings.num_envs * settings.rollout_steps / (time.perf_counter() - t0)
            episodes = stats["episodes"]
            success = stats["successes"] / episodes if episodes else 0.0
            coll = stats["collisions"] / episodes if episodes else 0.0
            with progress_path.open("a") as fh:
                fh.write(f"{r},{beta:.4f},{loss:.6f},{episodes},{success:.4f},"
                         f"{coll:.4f},{rate:.0f},{stage}\n")
            writer.add_scalar({"teacher": "losses/q_huber", "value": "losses/value_huber",
                               "td": "losses/td_huber"}[stage], loss, r)
            writer.add_scalar("charts/beta", beta, r)
            writer.add_scalar("charts/success_rate", success, r)
            writer.add_scalar("charts/collisions_per_episode", coll, r)
            writer.add_scalar("charts/samples_per_s", rate, r)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(loss=f"{loss:.3f}", success=f"{success:.2f}")
        done_rounds = seg_end
        with atomic_path(ckpt_path) as tmp:
            torch.save({"net": net.state_dict(), "optimizer": optimizer.state_dict(),
                        "round": done_rounds}, tmp)
        writer.flush()
        if log is not None:
            log(f"round {done_rounds}/{settings.total_rounds}: checkpoint written")
        if stop_after_rounds is not None and done_rounds >= stop_after_rounds:
            break
        if settings.minutes is not None and time.perf_counter() - begin > 60 * settings.minutes:
            break
    writer.close()
    if bar is not None:
        bar.close()
    weights = out / WEIGHTS_FILE
    if done_rounds >= settings.total_rounds or (settings.minutes is not None
                                          and stop_after_rounds is None):
        _save_weights(weights, net, settings, {"rounds_done": done_rounds})
    return weights


def _collect(envs: MultiWorldVectorEnv, net: GeneralistNet, settings: GeneralistSettings,
             beta: float, rng: np.random.Generator, obs: np.ndarray, mask: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """One round of ``rollout_steps`` steps of every robot: observations, masks, targets."""
    n, steps = settings.num_envs, settings.rollout_steps
    all_obs = np.empty((steps, n, OBS_SIZE), dtype=np.float32)
    all_mask = np.empty((steps, n, NUM_ACTIONS), dtype=bool)
    all_q = np.empty((steps, n, NUM_ACTIONS), dtype=np.float32)
    tally = EpisodeTally(n)
    for t in range(steps):
        q = all_q[t]
        belief.teacher_q(envs.pool.arrays, envs.state, settings.blocked_q, settings.floor_q, q)
        all_obs[t], all_mask[t] = obs, mask != 0
        with torch.no_grad():
            student = net(torch.from_numpy(obs)).numpy()
        actions = choose(student, obs, mask, settings.revisit_penalty)
        teacher = np.argmax(q, axis=1)
        u = rng.random(n)
        actions = np.where(u < beta, teacher, actions)
        explore(actions, mask, settings.epsilon, rng)
        obs, _, terminated, truncated, info = envs.step(actions)
        tally.step(terminated | truncated, info)
        mask = info["action_mask"]
    data = (all_obs.reshape(-1, OBS_SIZE), all_mask.reshape(-1, NUM_ACTIONS),
            all_q.reshape(-1, NUM_ACTIONS))
    return obs, mask, {"data": data, **tally.stats()}


def _fit(net: GeneralistNet, optimizer: torch.optim.Optimizer, settings: GeneralistSettings,
         data: Sequence[np.ndarray], gen: torch.Generator) -> float:
    """``epochs`` passes of Huber regression on the allowed moves' targets; mean loss."""
    obs, mask, target = (torch.from_numpy(a) for a in data)

    def loss(idx: torch.Tensor) -> torch.Tensor:
        m = mask[idx]
        return torch.nn.functional.smooth_l1_loss(net(obs[idx])[m], target[idx][m])

    return minibatch_passes(net, optimizer, settings, len(obs), gen, loss)
