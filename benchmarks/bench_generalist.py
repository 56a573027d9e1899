"""The generalist's env and agent: steps/s against Gymnasium's own vector env, decision
times, and zero-shot success against D* Lite (rays14) on unseen worlds of every family.

    .venv/bin/python benchmarks/bench_generalist.py env          # steps/s, 1,000+ worlds
    .venv/bin/python benchmarks/bench_generalist.py decisions    # single and batched
    .venv/bin/python benchmarks/bench_generalist.py eval --agent default --count 20
    .venv/bin/python benchmarks/bench_generalist.py paired-time default OTHER.pt
    .venv/bin/python benchmarks/bench_generalist.py paired-time default settle-all

``eval`` uses world seeds from 10**6 on (training pools use seeds below), the paper's
resolution and margin, and the bench's budget: max(500, 10 × the optimal steps).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from quadnav.envs.belief import NUM_ACTIONS
from quadnav.envs.multiworld import MultiWorldEnv, MultiWorldVectorEnv
from quadnav.envs.pool import DEFAULT_SIZES, WorldPool, generate_worlds


def bench_env(worlds: int, num_envs: int, steps: int) -> None:
    import gymnasium

    t = time.perf_counter()
    pool = WorldPool.from_worlds(generate_worlds(worlds, seed=0))
    print(f"pool: {len(pool)} worlds (all families x {len(DEFAULT_SIZES)} sizes), "
          f"{pool.arrays.occupied.size / 1e6:.1f}M voxels, "
          f"built in {time.perf_counter() - t:.1f} s")
    rng = np.random.default_rng(0)
    for collision in ("stay", "end"):
        envs = MultiWorldVectorEnv(num_envs, pool, collision=collision)
        envs.reset(seed=0)
        envs.step(np.zeros(num_envs, dtype=np.int64))
        actions = rng.integers(26, size=(steps, num_envs))
        rates = []
        for _ in range(3):  # passes: this VM's speed drifts from one second to the next
            t = time.perf_counter()
            for a in actions:
                envs.step(a)
            rates.append(steps * num_envs / (time.perf_counter() - t))
        rate = max(rates)
        print(f"MultiWorldVectorEnv, {num_envs} robots, collision={collision}, random moves: "
              f"{rate / 1e6:.2f}M steps/s (best of 3 passes of {steps} steps: "
              f"{', '.join(f'{r / 1e6:.2f}' for r in rates)})")
    # The peer: Gymnasium's own vector env over the same single env and pool.
    peer_envs = 16
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: MultiWorldEnv(pool, collision="stay") for _ in range(peer_envs)],
        autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP)
    sync.reset(seed=0)
    actions = rng.integers(26, size=(200, peer_envs))
    t = time.perf_counter()
    for a in actions:
        sync.step(a)
    peer = 200 * peer_envs / (time.perf_counter() - t)
    print(f"gymnasium SyncVectorEnv of MultiWorldEnv, {peer_envs} envs: {peer / 1e3:.0f}k steps/s"
          f" (batched / peer: {rate / peer:.0f}x for collision=end)")


def bench_decisions(agent_path: str, blas_threads: int) -> None:
    # The batched loops alternate numpy's BLAS (the network) with numba's parallel
    # kernels (env, plan, gain); BLAS threads spinning after each product take the
    # cores from numba's, so by default the loops run with one BLAS thread, as
    # GeneralistAgent.evaluate does (``--blas-threads 0``: the library's own count).
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=blas_threads or None, user_api="blas"):
        _bench_decisions(agent_path)


def _bench_decisions(agent_path: str) -> None:
    from quadnav.agents.generalist import load_generalist
    from quadnav.navigation import NavigationTask
    from quadnav.worlds import paper_world

    agent = load_generalist(agent_path)
    task = NavigationTask.from_world(paper_world())
    episodes = [agent.run_episode(task, 500) for _ in range(20)]
    per = sum(e.decision_seconds for e in episodes) / sum(e.steps for e in episodes)
    print(f"single decision (sense, belief, network, argmax): {per * 1e3:.3f} ms")
    pool = WorldPool.from_worlds(generate_worlds(64, seed=10**6))
    for n in (1024, 4096):
        envs = MultiWorldVectorEnv(n, pool, collision="stay")
        obs, info = envs.reset(seed=0)
        obs, _, _, _, info = envs.step(agent.act(obs, info["action_mask"]))  # loads kernels
        t = time.perf_counter()
        for _ in range(20):
            a = agent.act(obs, info["action_mask"])
            obs, _, _, _, info = envs.step(a)
        rate = 20 * n / (time.perf_counter() - t)
        print(f"batched decisions + env steps, {n} robots: {rate / 1e3:.0f}k decisions/s")
        t = time.perf_counter()
        for _ in range(20):
            agent.act(obs, info["action_mask"])
        rate = 20 * n / (time.perf_counter() - t)
        print(f"batched decisions alone (network and masked argmax), {n} robots: "
              f"{rate / 1e3:.0f}k decisions/s")
    # The full rule (belief plan and known-free moves), per world size: its plan reruns
    # a Dijkstra over the robot's belief map, whose cost grows with the world.
    from quadnav.agents.generalist.planning import BeliefPlan, belief_cost_to_go
    from quadnav.envs.multiworld import _Robots

    for size in ("paper", "medium", "12x10x6", "large"):
        pool = WorldPool.from_worlds(generate_worlds(16, seed=10**6, sizes=(size,)))
        n = 256
        passes = []
        for _ in range(3):  # the same episodes thrice: this VM's speed drifts
            robots = _Robots(pool, n, "stay", 500, 20, 100.0)
            rng = np.random.default_rng(0)
            for e in range(n):
                robots.reset(e, rng, {"world": e % len(pool)})
            plan = BeliefPlan(n, 20)
            t = time.perf_counter()
            robots.step(agent.decide(robots, plan))  # the first plans
            first = time.perf_counter() - t
            decide = 0.0
            for _ in range(30):  # the first repairs touch the searches' memory: counted
                t = time.perf_counter()
                moves = agent.decide(robots, plan)
                decide += time.perf_counter() - t
                robots.step(moves)
            passes.append((decide, first))
        decide, first = min(passes)
        # The peer: the plan's earlier way, a full Dijkstra over each robot's belief map
        # (it reran on most steps), timed on the same rows.
        shapes = pool.arrays.shape
        t = time.perf_counter()
        for e in range(n):
            shape = tuple(int(c) for c in shapes[robots.state.world[e]])
            belief_cost_to_go(robots.state.belief[e, : int(np.prod(shape))], shape,
                              tuple(int(c) for c in robots.state.goal[e]))
        dijkstra = (time.perf_counter() - t) / n
        per = decide / (30 * n)
        rates = ", ".join(f"{30 * n / d / 1e3:.1f}" for d, _ in passes)
        print(f"batched full-rule decisions (belief plan), {n} robots on {size} worlds: "
              f"{1e-3 / per:.1f}k decisions/s over the 30 steps after the first, best of "
              f"3 passes ({rates}) (the first: {first / n * 1e3:.2f} ms a robot); one full "
              f"Dijkstra over a "
              f"robot's belief map on one core: {dijkstra * 1e3:.3f} ms = {dijkstra / per:.1f}x "
              f"a whole batched decision's share of the 2 cores")


def _task(world: Any) -> tuple[Any, Any]:
    """A world's grid, start and goal as the agents' task, and its A* optimum."""
    from quadnav.grid import VoxelGrid
    from quadnav.planners import astar

    grid = VoxelGrid.from_world(world)
    start = grid.check_free_point(world.start, "start")
    goal = grid.check_free_point(world.goal, "goal")
    task = type("T", (), {"grid": grid, "start": start, "goal": goal})()
    return task, astar(grid, start, goal)


def bench_eval(agent_path: str, count: int, sizes: list[str], families: list[str] | None,
               dstar: bool) -> None:
    from quadnav import worldgen
    from quadnav.agents.generalist import load_generalist
    from quadnav.bench.problem import step_budget
    from quadnav.planners import dstar_lite

    agent = load_generalist(agent_path)
    print("| family | size | worlds | generalist strict success | cost ratio | collisions/ep |"
          " D* Lite strict success | D* Lite cost ratio | D* Lite collisions/ep |")
    print("|---|---|---|---|---|---|---|---|---|")
    for family in families or sorted(worldgen.FAMILIES):
        for size in sizes:
            rows = []
            for k in range(count):
                task, opt = _task(worldgen.generate_world(family, size, 10**6 + k))
                budget = step_budget(opt.num_steps)
                ep = agent.run_episode(task, budget)
                row = [ep.reached_goal and ep.collisions == 0, ep.cost / opt.cost if
                       ep.reached_goal else np.nan, ep.collisions]
                if dstar:
                    d = dstar_lite(task.grid, task.start, task.goal, sensor="rays14",
                                   max_steps=budget)
                    row += [d.reached_goal and d.collisions == 0,
                            d.cost_ratio if d.reached_goal else np.nan, d.collisions]
                rows.append(row)
            a = np.array(rows, dtype=float)
            cells = [f"{100 * a[:, 0].mean():.0f} %", f"{np.nanmean(a[:, 1]):.3f}",
                     f"{a[:, 2].mean():.2f}"]
            if dstar:
                cells += [f"{100 * a[:, 3].mean():.0f} %", f"{np.nanmean(a[:, 4]):.3f}",
                          f"{a[:, 5].mean():.2f}"]
            print(f"| {family} | {size} | {count} | " + " | ".join(cells) + " |", flush=True)


SETTLE_ALL = "settle-all"
"""The second agent of ``paired-time`` that is the first one deciding as before the
compiled pass: its plan settles all 27 targets every step, then the rule runs."""


def _settling_all(agent: Any) -> Any:
    """``agent`` (a loaded GeneralistAgent) deciding as it did before the compiled pass:
    the plan's update settling every target, then the rule after it in one call (the
    same moves, which the bench checks)."""
    import copy

    from quadnav.agents.generalist import agent as module

    peer = copy.copy(agent)

    def decide_lone(robots: Any, plan: Any) -> np.ndarray:
        st = robots.state
        shapes = np.ascontiguousarray(robots.pool.arrays.shape, dtype=np.int64)
        rule = peer._rule_settings()
        delta = plan.update_checked(st, shapes, np.ones(1, dtype=bool), rule.certify,
                                    rule.rho, rule.radius)
        if rule.certify and plan.certain[0] >= 0:
            return np.asarray(plan.certain.copy())
        weight = 1.0
        if rule.onset:
            weight = min(1.0, float(plan.surprise()[0]) / rule.onset)
        out = np.empty(1, dtype=np.int64)
        module._lone_choice(peer.q_values(robots.obs), robots.obs, robots.mask,
                            rule.visit_weight, delta, rule.mu, rule.free_moves,
                            rule.edge_inference, st.belief, st.world, st.pos, st.goal, shapes,
                            int(plan.ray_range), rule.nu, weight, rule.loop_visits,
                            np.empty((1, NUM_ACTIONS)), np.empty((1, NUM_ACTIONS), dtype=bool),
                            out)
        return out

    peer._decide_lone = decide_lone
    peer._spare_plans = []
    return peer


def bench_paired_time(agents: list[str], sizes: list[str]) -> None:
    """Median per-step decision times of two weights files on the zero-shot suites
    (``FAMILY:SIZE:N:1000``, the README's counts), each world's episode by each in
    turn, the order alternating: one process, so that the VM's drift between bench
    processes does not fall on one of them. The second may be :data:`SETTLE_ALL`,
    the first deciding as before its compiled pass."""
    import math
    import statistics

    from quadnav import worldgen
    from quadnav.agents.generalist import load_generalist
    from quadnav.bench.problem import step_budget
    from quadnav.worldgen.families import world_suite

    loaded = [load_generalist(agents[0])]
    loaded.append(_settling_all(loaded[0]) if agents[1] == SETTLE_ALL
                  else load_generalist(agents[1]))
    for agent in loaded:
        agent.warm_up()
    counts = {"paper": 20, "medium": 20, "12x10x6": 10, "large": 5}
    print(f"| size | worlds | median ms a step: {agents[0]} | {agents[1]} | "
          "worlds with the same path | time ratio there (geometric mean) |")
    print("|---|---|---|---|---|---|")
    for size in sizes:
        per_step: list[list[float]] = [[], []]
        same: list[float] = []
        for family in sorted(worldgen.FAMILIES):
            count = 200 if (family, size) == ("random", "paper") else counts[size]
            for k, world in enumerate(world_suite(count, family=family, size=size, seed=1000)):
                task, optimum = _task(world)
                budget = step_budget(optimum.num_steps)
                runs: dict[int, tuple[float, list[tuple[int, int, int]]]] = {}
                for i in ((0, 1) if k % 2 == 0 else (1, 0)):
                    ep = loaded[i].run_episode(task, budget)
                    runs[i] = (ep.decision_seconds / max(1, ep.steps) * 1e3,
                               [tuple(v) for v in np.asarray(ep.voxel_path).tolist()])
                for i in (0, 1):
                    per_step[i].append(runs[i][0])
                if runs[0][1] == runs[1][1]:
                    same.append(math.log(runs[0][0] / runs[1][0]))
        ratio = f"{math.exp(statistics.mean(same)):.3f}" if same else "—"
        print(f"| {size} | {len(per_step[0])} | {statistics.median(per_step[0]):.3f} | "
              f"{statistics.median(per_step[1]):.3f} | {len(same)} | {ratio} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    sub = parser.add_subparsers(dest="what", required=True)
    env = sub.add_parser("env")
    env.add_argument("--worlds", type=int, default=1000)
    env.add_argument("--num-envs", type=int, default=1024)
    env.add_argument("--steps", type=int, default=100)
    dec = sub.add_parser("decisions")
    dec.add_argument("--agent", default="default")
    dec.add_argument("--blas-threads", type=int, default=1,
                     help="numpy BLAS threads in the loops (0: no limit)")
    ev = sub.add_parser("eval")
    ev.add_argument("--agent", default="default")
    ev.add_argument("--count", type=int, default=20)
    ev.add_argument("--sizes", nargs="+", default=["paper", "medium", "large"])
    ev.add_argument("--families", nargs="+", default=None)
    ev.add_argument("--no-dstar", action="store_true")
    paired = sub.add_parser("paired-time")
    paired.add_argument("agents", nargs=2, metavar="AGENT",
                        help="two weights: default, a file or a run folder; the second "
                             f"may be {SETTLE_ALL} (the first, every target settled)")
    paired.add_argument("--sizes", nargs="+", default=["paper", "medium", "12x10x6", "large"],
                        choices=["paper", "medium", "12x10x6", "large"])
    args = parser.parse_args()
    if getattr(args, "blas_threads", 0) < 0:
        parser.error(f"--blas-threads must be 0 (no limit) or more, got {args.blas_threads}")
    if args.what == "env":
        bench_env(args.worlds, args.num_envs, args.steps)
    elif args.what == "decisions":
        bench_decisions(args.agent, args.blas_threads)
    elif args.what == "paired-time":
        from quadnav.errors import QuadnavError

        try:
            bench_paired_time(args.agents, args.sizes)
        except QuadnavError as error:  # a missing or bad weights file: one line, exit 2
            parser.error(str(error))
    else:
        bench_eval(args.agent, args.count, args.sizes, args.families, not args.no_dstar)


if __name__ == "__main__":
    main()
