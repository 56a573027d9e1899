"""The generalist's second training stage: DQN fine-tuning on the batched env.

The teacher's targets (:mod:`quadnav.agents.generalist.training`) are the full-map
optimum: they assume the robot knows where the openings are. Fine-tuning replaces
them by the returns the robot actually gets from its belief alone, the paper's
Q-learning at scale (docs/design.md, "The generalist"):

- **rewards** in the teacher's units: ``r = −c(a)`` for a move of length ``c(a)``
  (voxels), ``−c(a) − collision_cost`` for a move into an obstacle (the robot
  stays); the episode ends at the goal; a step-limit truncation bootstraps;
- **a dueling Q-function** ``Q(s, a) = V(s) + A(s, a) − max A(s, ·)``
  (:meth:`~quadnav.agents.generalist.network.GeneralistNet.dueling`): the network's
  move values ``A`` keep their role in decisions, a value head ``V`` is added;
- **value rounds** first: ``value_rounds`` rounds fit only ``V`` to the teacher's
  ``−C(s)`` at the robot's own states (``C`` the full-map cost-to-go), so the TD
  targets start from sensible values instead of zero;
- **Double DQN** (van Hasselt et al. 2016) then: ``y = r + γ·Q⁻(s′, argmax A(s′, ·))``
  over the allowed moves, ``Q⁻`` a frozen copy of the network taken at the start of
  each round, Huber loss on the moves taken, ``epochs`` passes over the round's
  transitions, plus ``teacher_weight`` times the teacher's own loss on the move values
  (as DQfD, Hester et al. 2018, keeps its demonstrations' loss): pure TD
  (``teacher_weight`` 0) forgets the teacher within a few rounds, its success falling
  from 85 % to 5 % (measured, see the README);
- **behaviour** as in the teacher's stage after its ``β`` has fallen to 0: the
  network's greedy masked move with the revisit penalty, a random allowed move with
  probability ``epsilon``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from quadnav.agents.generalist.agent import choose
from quadnav.agents.generalist.fitting import EpisodeTally, explore, minibatch_passes
from quadnav.agents.generalist.network import GeneralistNet
from quadnav.agents.generalist.settings import GeneralistSettings
from quadnav.envs import belief
from quadnav.envs.belief import MOVES, NUM_ACTIONS, OBS_SIZE
from quadnav.envs.multiworld import MultiWorldVectorEnv

__all__ = ["collect_transitions", "fit_td", "fit_value", "teacher_values"]

_MOVE_COST = np.linalg.norm(MOVES, axis=1)


def teacher_values(envs: MultiWorldVectorEnv) -> np.ndarray:
    """``−C(s)`` at every robot's voxel: the full-map optimum's value (``(n,)`` float32)."""
    a, st = envs.pool.arrays, envs.state
    shape = a.shape[st.world]
    flat = (st.pos[:, 0] * shape[:, 1] + st.pos[:, 1]) * shape[:, 2] + st.pos[:, 2]
    out: np.ndarray = -a.cost_to_go[a.offset[st.world] + flat].astype(np.float32)
    return out


def collect_transitions(envs: MultiWorldVectorEnv, net: GeneralistNet,
                        settings: GeneralistSettings, rng: np.random.Generator,
                        obs: np.ndarray, mask: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """One round of ``rollout_steps`` steps of every robot by the ε-greedy behaviour:
    the transitions ``(s, allowed, a, r, s′, allowed′, bootstrap, −C(s), teacher Q(s, ·))``."""
    n, steps = settings.num_envs, settings.rollout_steps
    all_obs = np.empty((steps, n, OBS_SIZE), dtype=np.float32)
    next_obs = np.empty((steps, n, OBS_SIZE), dtype=np.float32)
    all_mask = np.empty((steps, n, NUM_ACTIONS), dtype=bool)
    next_mask = np.empty((steps, n, NUM_ACTIONS), dtype=bool)
    actions = np.empty((steps, n), dtype=np.int64)
    rewards = np.empty((steps, n), dtype=np.float32)
    bootstrap = np.empty((steps, n), dtype=np.float32)
    values = np.empty((steps, n), dtype=np.float32)
    teacher = np.empty((steps, n, NUM_ACTIONS), dtype=np.float32)
    tally = EpisodeTally(n)
    for t in range(steps):
        values[t] = teacher_values(envs)
        belief.teacher_q(envs.pool.arrays, envs.state, settings.blocked_q, settings.floor_q,
                         teacher[t])
        all_obs[t], all_mask[t] = obs, mask != 0
        with torch.no_grad():
            student = net(torch.from_numpy(obs)).numpy()
        a = choose(student, obs, mask, settings.revisit_penalty)
        explore(a, mask, settings.epsilon, rng)
        obs, _, terminated, truncated, info = envs.step(a)
        collided = info["collided"]
        actions[t] = a
        rewards[t] = -(_MOVE_COST[a] + settings.collision_cost * collided)
        bootstrap[t] = ~terminated
        next_obs[t] = obs
        next_mask[t] = info["action_mask"] != 0
        done = terminated | truncated
        tally.step(done, info)
        if done.any():
            # Same-step autoreset: the state reached is the final observation; its mask
            # is unknown, so a truncated robot's target reads V(s′) (= Q of its best move).
            next_obs[t, done] = info["final_obs"][done]
            next_mask[t, done] = False
        mask = info["action_mask"]
    data = (all_obs.reshape(-1, OBS_SIZE), all_mask.reshape(-1, NUM_ACTIONS),
            actions.reshape(-1), rewards.reshape(-1), next_obs.reshape(-1, OBS_SIZE),
            next_mask.reshape(-1, NUM_ACTIONS), bootstrap.reshape(-1), values.reshape(-1),
            teacher.reshape(-1, NUM_ACTIONS))
    return obs, mask, {"data": data, **tally.stats()}


def fit_value(net: GeneralistNet, optimizer: torch.optim.Optimizer,
              settings: GeneralistSettings, data: tuple[np.ndarray, ...],
              gen: torch.Generator) -> float:
    """``epochs`` passes of Huber regression of the value head on ``−C(s)``; mean loss.
    The optimiser holds only the value head's parameters."""
    obs, allowed, values = (torch.from_numpy(data[i]) for i in (0, 1, 7))  # s, allowed, −C
    return minibatch_passes(net, optimizer, settings, len(obs), gen,
                   lambda idx: torch.nn.functional.smooth_l1_loss(
                       net.dueling(obs[idx], allowed[idx])[1], values[idx]))


def fit_td(net: GeneralistNet, optimizer: torch.optim.Optimizer,
           settings: GeneralistSettings, data: tuple[np.ndarray, ...],
           gen: torch.Generator) -> float:
    """``epochs`` passes of Double-DQN regression on the round's transitions, targets
    from a copy of ``net`` frozen now, plus ``teacher_weight`` times the teacher's loss
    on the allowed moves' values; mean loss."""
    obs, allowed, act, rew, nxt, nxt_allowed, boot, _, teacher = (
        torch.from_numpy(a) for a in data)
    target_net = copy.deepcopy(net).eval()
    # A state without a known mask (the last of an episode) allows every move.
    nxt_allowed = torch.where(nxt_allowed.any(dim=1, keepdim=True), nxt_allowed,
                              torch.ones_like(nxt_allowed))
    with torch.no_grad():
        y = torch.empty(len(obs))
        for lo in range(0, len(obs), 8192):
            sl = slice(lo, lo + 8192)
            adv = net(nxt[sl]).masked_fill(~nxt_allowed[sl], float("-inf"))
            best = adv.argmax(dim=1, keepdim=True)
            q_next, _ = target_net.dueling(nxt[sl], nxt_allowed[sl])
            y[sl] = rew[sl] + settings.gamma * boot[sl] * q_next.gather(1, best)[:, 0]

    def loss(idx: torch.Tensor) -> torch.Tensor:
        m = allowed[idx]
        h = net.hidden_layer(obs[idx])
        adv = net.trunk[3](h)
        q, _ = net.dueling_from(h, adv, m)
        td = torch.nn.functional.smooth_l1_loss(q.gather(1, act[idx, None])[:, 0], y[idx])
        if not settings.teacher_weight:
            return td
        return td + settings.teacher_weight * torch.nn.functional.smooth_l1_loss(
            adv[m], teacher[idx][m])

    return minibatch_passes(net, optimizer, settings, len(obs), gen, loss)
